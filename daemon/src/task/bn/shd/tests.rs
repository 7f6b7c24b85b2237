use super::*;
use crate::task::bn::testgen::random_dag;
use rand::SeedableRng;
use rand::rngs::SmallRng;

/// Sorted v-structures (a, v, b), a < b, of a DAG.
fn v_structures(parents: &[Vec<usize>]) -> Vec<(usize, usize, usize)> {
    let adj = |a: usize, b: usize| parents[a].contains(&b) || parents[b].contains(&a);
    let mut out = Vec::new();
    for (v, ps) in parents.iter().enumerate() {
        for &a in ps {
            for &b in ps {
                if a < b && !adj(a, b) {
                    out.push((a, v, b));
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// The CPDAG by definition: an edge is directed iff every DAG with the same skeleton and
/// v-structures orients it the same way (Verma & Pearl's characterisation).
fn brute_force_cpdag(parents: &[Vec<usize>]) -> Pdag {
    let n = parents.len();
    let edges: Vec<(usize, usize)> = parents
        .iter()
        .enumerate()
        .flat_map(|(v, ps)| ps.iter().map(move |&p| (p, v)))
        .collect();
    let target = v_structures(parents);
    let mut seen_forward = vec![false; edges.len()];
    let mut seen_backward = vec![false; edges.len()];
    for bits in 0u32..(1 << edges.len()) {
        let mut g = vec![Vec::new(); n];
        for (k, &(p, v)) in edges.iter().enumerate() {
            if bits >> k & 1 == 0 {
                g[v].push(p);
            } else {
                g[p].push(v);
            }
        }
        if crate::task::bn::network::topological_order(&g).is_err() || v_structures(&g) != target {
            continue;
        }
        for k in 0..edges.len() {
            if bits >> k & 1 == 0 {
                seen_forward[k] = true;
            } else {
                seen_backward[k] = true;
            }
        }
    }
    let mut arrow = vec![false; n * n];
    for (k, &(p, v)) in edges.iter().enumerate() {
        arrow[p * n + v] = seen_forward[k];
        arrow[v * n + p] = seen_backward[k];
    }
    Pdag { n, arrow }
}

#[test]
fn cpdag_matches_the_equivalence_class_by_enumeration() {
    let mut rng = SmallRng::seed_from_u64(13);
    let mut undirected_seen = 0;
    for trial in 0..150 {
        let n = 3 + trial % 4;
        let g = random_dag(n, 0.5, 3, &mut rng);
        let fast = cpdag(&g).expect("a DAG");
        assert_eq!(fast, brute_force_cpdag(&g), "trial {trial}: {g:?}");
        undirected_seen += (0..n)
            .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
            .filter(|&(i, j)| fast.is_undirected(i, j))
            .count();
    }
    assert!(
        undirected_seen > 0,
        "the random graphs should include reversible edges"
    );
}

#[test]
fn asia_cpdag_has_three_reversible_edges() {
    let net = crate::task::bn::bif::parse_bif(include_str!("../bif/asia.bif"), "asia.bif")
        .expect("valid file");
    let g = cpdag(net.parent_sets()).expect("a DAG");
    let name = |s: &str| net.index_of(s).expect("declared");
    for (a, b) in [("asia", "tub"), ("smoke", "lung"), ("smoke", "bronc")] {
        assert!(g.is_undirected(name(a), name(b)), "{a} — {b}");
    }
    for (a, b) in [
        ("tub", "either"),
        ("lung", "either"),
        ("either", "xray"),
        ("either", "dysp"),
        ("bronc", "dysp"),
    ] {
        assert!(g.is_directed(name(a), name(b)), "{a} → {b}");
    }
}

#[test]
fn shd_counts_pairs_that_differ() {
    // Chain 0 → 1 → 2 against reversed chain 2 → 1 → 0: equivalent, DAG SHD 2.
    let chain = vec![vec![], vec![0], vec![1]];
    let reversed = vec![vec![1], vec![2], vec![]];
    assert_eq!(shd_dag(&chain, &reversed).expect("DAGs"), 2);
    assert_eq!(shd_cpdag(&chain, &reversed).expect("DAGs"), 0);
    // Collider 0 → 1 ← 2: one arc reversed vs the chain, but both edges' marks differ in
    // the CPDAG (directed vs undirected).
    let collider = vec![vec![], vec![0, 2], vec![]];
    assert_eq!(shd_dag(&chain, &collider).expect("DAGs"), 1);
    assert_eq!(shd_cpdag(&chain, &collider).expect("DAGs"), 2);
    // A missing and an extra edge.
    let other = vec![vec![], vec![], vec![0]];
    assert_eq!(shd_dag(&chain, &other).expect("DAGs"), 3);
    assert_eq!(shd_dag(&chain, &chain).expect("DAGs"), 0);
    assert!(matches!(
        shd_dag(&chain, &[vec![1], vec![0], vec![]]),
        Err(BnError::Cycle(_))
    ));
    assert!(shd_cpdag(&chain, &[vec![], vec![]]).is_err());
}
