//! Moralisation and greedy triangulation of a DAG, yielding the maximal cliques of the
//! triangulated moral graph (the nodes of the junction tree; Lauritzen & Spiegelhalter 1988).
//!
//! The elimination heuristic is min-fill (Kjærulff 1990): eliminate the vertex whose
//! elimination adds the fewest fill-in edges, ties broken by the smallest weight (product of
//! the cardinalities of the vertex and its remaining neighbours, i.e. the table size of the
//! clique it creates), and then by the lowest index so the result is deterministic.

/// The moral graph of a DAG given by parent sets: the skeleton plus an edge between every
/// pair of parents of a common child. Returned as a symmetric adjacency matrix.
pub fn moralise(parents: &[Vec<usize>]) -> Vec<Vec<bool>> {
    let n = parents.len();
    let mut adj = vec![vec![false; n]; n];
    for (child, ps) in parents.iter().enumerate() {
        for (i, &p) in ps.iter().enumerate() {
            adj[p][child] = true;
            adj[child][p] = true;
            // "Marry" the parents: a CPT's family must fit in one clique.
            for &q in &ps[i + 1..] {
                adj[p][q] = true;
                adj[q][p] = true;
            }
        }
    }
    adj
}

/// Triangulate the undirected graph `adj` by greedy elimination (min-fill, then min-weight)
/// and return the maximal cliques, each sorted ascending, in the order they were found.
///
/// `cardinalities[v]` is the number of states of vertex `v` (used for the weight tie-break).
/// Every vertex appears in at least one clique (an isolated vertex forms its own clique).
pub fn maximal_cliques(adj: &[Vec<bool>], cardinalities: &[usize]) -> Vec<Vec<usize>> {
    let n = adj.len();
    let mut adj: Vec<Vec<bool>> = adj.to_vec();
    let mut eliminated = vec![false; n];
    let mut cliques: Vec<Vec<usize>> = Vec::new();
    let mut neighbours: Vec<usize> = Vec::with_capacity(n);
    for _ in 0..n {
        let mut best: Option<(usize, f64, usize)> = None;
        for v in (0..n).filter(|&v| !eliminated[v]) {
            remaining_neighbours(&adj, &eliminated, v, &mut neighbours);
            let fill = fill_in(&adj, &neighbours);
            // Weight in f64: a product of many cardinalities may overflow usize, and only the
            // order matters here.
            let weight = neighbours
                .iter()
                .fold(cardinalities[v] as f64, |w, &u| w * cardinalities[u] as f64);
            let better = match best {
                None => true,
                Some((bf, bw, _)) => fill < bf || (fill == bf && weight < bw),
            };
            if better {
                best = Some((fill, weight, v));
            }
        }
        let (_, _, v) = best.expect("the loop runs once per vertex, so one is always left");
        remaining_neighbours(&adj, &eliminated, v, &mut neighbours);
        for (i, &a) in neighbours.iter().enumerate() {
            for &b in &neighbours[i + 1..] {
                adj[a][b] = true;
                adj[b][a] = true;
            }
        }
        eliminated[v] = true;
        let mut clique = neighbours.clone();
        clique.push(v);
        clique.sort_unstable();
        // An elimination clique can only be contained in an earlier one (later cliques lack
        // the already eliminated vertices), so checking earlier cliques keeps exactly the
        // maximal ones.
        if !cliques.iter().any(|c| is_subset(&clique, c)) {
            cliques.push(clique);
        }
    }
    cliques
}

/// Neighbours of `v` not yet eliminated, ascending.
fn remaining_neighbours(adj: &[Vec<bool>], eliminated: &[bool], v: usize, out: &mut Vec<usize>) {
    out.clear();
    out.extend((0..adj.len()).filter(|&u| u != v && adj[v][u] && !eliminated[u]));
}

/// Number of missing edges among `vertices` (the fill-in their elimination would add).
fn fill_in(adj: &[Vec<bool>], vertices: &[usize]) -> usize {
    let mut count = 0;
    for (i, &a) in vertices.iter().enumerate() {
        count += vertices[i + 1..].iter().filter(|&&b| !adj[a][b]).count();
    }
    count
}

/// Whether sorted `a` is a subset of sorted `b`.
pub(crate) fn is_subset(a: &[usize], b: &[usize]) -> bool {
    let mut j = 0;
    for &x in a {
        while j < b.len() && b[j] < x {
            j += 1;
        }
        if j == b.len() || b[j] != x {
            return false;
        }
        j += 1;
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moralise_marries_parents_of_a_v_structure() {
        // 0 -> 2 <- 1: the moral graph gains the edge 0 - 1.
        let adj = moralise(&[vec![], vec![], vec![0, 1]]);
        assert!(adj[0][1] && adj[1][0]);
        assert!(adj[0][2] && adj[2][1]);
    }

    #[test]
    fn four_cycle_gets_one_chord_and_two_triangles() {
        // Undirected cycle 0-1-2-3-0 (moral graph of 0->1, 0->3, 1->2, 3->2 plus marriage 1-3).
        let mut adj = vec![vec![false; 4]; 4];
        for (a, b) in [(0, 1), (1, 2), (2, 3), (3, 0)] {
            adj[a][b] = true;
            adj[b][a] = true;
        }
        let cliques = maximal_cliques(&adj, &[2, 2, 2, 2]);
        assert_eq!(cliques.len(), 2);
        assert!(cliques.iter().all(|c| c.len() == 3));
        let shared: Vec<usize> = (0..4)
            .filter(|v| cliques[0].contains(v) && cliques[1].contains(v))
            .collect();
        assert_eq!(shared.len(), 2, "the two triangles share the chord");
    }

    #[test]
    fn weight_breaks_fill_ties() {
        // Path 0 - 1 - 2 with card(0) = 10: eliminating 2 (weight 2·3) ties on fill with 0
        // (weight 10·3); the lighter end goes first, so clique {1,2} is found first.
        let adj = moralise(&[vec![], vec![0], vec![1]]);
        let cliques = maximal_cliques(&adj, &[10, 3, 2]);
        assert_eq!(cliques, vec![vec![1, 2], vec![0, 1]]);
    }

    #[test]
    fn isolated_vertices_form_cliques() {
        let adj = moralise(&[vec![], vec![], vec![1]]);
        let mut cliques = maximal_cliques(&adj, &[2, 2, 2]);
        cliques.sort();
        assert_eq!(cliques, vec![vec![0], vec![1, 2]]);
    }

    #[test]
    fn subset_check() {
        assert!(is_subset(&[1, 3], &[0, 1, 2, 3]));
        assert!(!is_subset(&[1, 4], &[0, 1, 2, 3]));
        assert!(is_subset(&[], &[0]));
    }
}
