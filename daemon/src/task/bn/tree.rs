//! Connecting maximal cliques into a junction tree and ordering message passes.
//!
//! A maximum-weight spanning tree of the clique graph, weighted by separator size
//! |C_i ∩ C_j|, has the running-intersection property when the cliques come from a
//! triangulated graph (Jensen & Jensen 1994, "Optimal junction trees"). Zero-weight edges are
//! allowed, so the cliques of a disconnected network (a forest) still become one tree, joined
//! by empty separators.

/// An edge of the junction tree between cliques `a` and `b`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TreeEdge {
    /// One endpoint (clique index).
    pub a: usize,
    /// The other endpoint (clique index).
    pub b: usize,
    /// Variables shared by both cliques, ascending (may be empty).
    pub separator: Vec<usize>,
}

/// Kruskal's maximum spanning tree on separator sizes over all clique pairs (cliques sorted
/// ascending). Ties keep the pair order (i, j) lexicographic, so the tree is deterministic.
pub fn spanning_tree(cliques: &[Vec<usize>]) -> Vec<TreeEdge> {
    let k = cliques.len();
    let mut candidates: Vec<TreeEdge> = Vec::with_capacity(k * k.saturating_sub(1) / 2);
    for i in 0..k {
        for j in i + 1..k {
            candidates.push(TreeEdge {
                a: i,
                b: j,
                separator: intersection(&cliques[i], &cliques[j]),
            });
        }
    }
    // Stable sort: equal sizes keep (i, j) order.
    candidates.sort_by_key(|e| std::cmp::Reverse(e.separator.len()));
    let mut root: Vec<usize> = (0..k).collect();
    let mut tree = Vec::with_capacity(k.saturating_sub(1));
    for edge in candidates {
        let (ra, rb) = (find(&mut root, edge.a), find(&mut root, edge.b));
        if ra != rb {
            root[ra] = rb;
            tree.push(edge);
            if tree.len() + 1 == k {
                break;
            }
        }
    }
    tree
}

/// One message pass of the collect phase: clique `child` sends to `parent` over `edge`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Pass {
    /// Index into the tree's edge list.
    pub edge: usize,
    /// Sending clique in the collect phase (receiving one in the distribute phase).
    pub child: usize,
    /// Receiving clique in the collect phase (sending one in the distribute phase).
    pub parent: usize,
}

/// Collect schedule towards `root`: every non-root clique once, each after all cliques below
/// it, so that a clique sends only when it has heard from its whole subtree. Reversed, it is
/// the distribute schedule.
pub fn collect_schedule(cliques: usize, edges: &[TreeEdge], root: usize) -> Vec<Pass> {
    let mut incident: Vec<Vec<(usize, usize)>> = vec![Vec::new(); cliques];
    for (e, edge) in edges.iter().enumerate() {
        incident[edge.a].push((e, edge.b));
        incident[edge.b].push((e, edge.a));
    }
    // Breadth-first from the root; reversed BFS order lists children before parents.
    let mut seen = vec![false; cliques];
    let mut order: Vec<Pass> = Vec::with_capacity(cliques.saturating_sub(1));
    let mut queue = vec![root];
    seen[root] = true;
    let mut head = 0;
    while head < queue.len() {
        let c = queue[head];
        head += 1;
        for &(e, other) in &incident[c] {
            if !seen[other] {
                seen[other] = true;
                queue.push(other);
                order.push(Pass {
                    edge: e,
                    child: other,
                    parent: c,
                });
            }
        }
    }
    order.reverse();
    order
}

fn find(root: &mut [usize], mut x: usize) -> usize {
    while root[x] != x {
        root[x] = root[root[x]];
        x = root[x];
    }
    x
}

/// Intersection of two ascending lists.
fn intersection(a: &[usize], b: &[usize]) -> Vec<usize> {
    a.iter()
        .copied()
        .filter(|x| b.binary_search(x).is_ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::bn::triangulate::is_subset;

    /// Running intersection: for every pair of cliques, their intersection is contained in
    /// every clique on the tree path between them.
    fn has_running_intersection(cliques: &[Vec<usize>], edges: &[TreeEdge]) -> bool {
        for i in 0..cliques.len() {
            // Parent pointers from a BFS rooted at i give the path from any j back to i.
            let schedule = collect_schedule(cliques.len(), edges, i);
            let mut parent = vec![usize::MAX; cliques.len()];
            for p in &schedule {
                parent[p.child] = p.parent;
            }
            for j in 0..cliques.len() {
                let shared = intersection(&cliques[i], &cliques[j]);
                let mut c = j;
                while c != i {
                    if !is_subset(&shared, &cliques[c]) {
                        return false;
                    }
                    c = parent[c];
                }
            }
        }
        true
    }

    #[test]
    fn chain_of_cliques_is_joined_by_their_overlaps() {
        let cliques = vec![vec![0, 1], vec![2, 3], vec![1, 2]];
        let edges = spanning_tree(&cliques);
        assert_eq!(edges.len(), 2);
        assert!(edges.iter().all(|e| e.separator.len() == 1));
        assert!(has_running_intersection(&cliques, &edges));
    }

    #[test]
    fn forest_becomes_one_tree_with_empty_separator() {
        let cliques = vec![vec![0, 1], vec![2, 3], vec![1, 4]];
        let edges = spanning_tree(&cliques);
        assert_eq!(edges.len(), 2);
        assert_eq!(edges.iter().filter(|e| e.separator.is_empty()).count(), 1);
        assert!(has_running_intersection(&cliques, &edges));
        let schedule = collect_schedule(3, &edges, 1);
        assert_eq!(schedule.len(), 2);
        assert_eq!(schedule.last().map(|p| p.parent), Some(1));
    }

    #[test]
    fn max_spanning_prefers_larger_separators() {
        // {0,1,2} - {1,2,3} share two variables; {2,4} shares one with each.
        let cliques = vec![vec![0, 1, 2], vec![2, 4], vec![1, 2, 3]];
        let edges = spanning_tree(&cliques);
        assert!(edges.iter().any(|e| e.separator == vec![1, 2]));
        assert!(has_running_intersection(&cliques, &edges));
    }

    #[test]
    fn schedule_sends_children_before_parents() {
        // Star around clique 0 plus a grandchild 3 below 1.
        let cliques = vec![vec![0, 1, 2], vec![1, 5], vec![2, 6], vec![5, 7]];
        let edges = spanning_tree(&cliques);
        let schedule = collect_schedule(4, &edges, 0);
        let pos = |c: usize| schedule.iter().position(|p| p.child == c);
        assert!(pos(3) < pos(1), "grandchild sends before its parent");
        assert!(schedule.iter().all(|p| p.child != 0));
    }
}
