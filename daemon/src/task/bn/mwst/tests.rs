use super::*;
use crate::task::bn::Variable;
use crate::task::bn::testgen::{random_network, random_variables};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn tree_weight(parents: &[Vec<usize>], w: &[Vec<f64>]) -> f64 {
    parents
        .iter()
        .enumerate()
        .flat_map(|(v, ps)| ps.iter().map(move |&p| w[v][p]))
        .sum()
}

/// Every node reaches `root` by following parents, and only `root` has none.
fn assert_rooted_tree(parents: &[Vec<usize>], root: usize) {
    assert!(parents[root].is_empty());
    for v in 0..parents.len() {
        assert!(
            v == root || parents[v].len() == 1,
            "node {v}: {:?}",
            parents[v]
        );
        let mut u = v;
        for _ in 0..parents.len() {
            if u == root {
                break;
            }
            u = parents[u][0];
        }
        assert_eq!(u, root, "node {v} does not reach the root");
    }
}

/// Maximum spanning tree weight by enumerating all Prüfer sequences.
fn brute_force_max(w: &[Vec<f64>]) -> f64 {
    let n = w.len();
    let mut best = f64::NEG_INFINITY;
    let total = n.pow(n as u32 - 2);
    for code in 0..total {
        let mut seq: Vec<usize> = (0..n - 2).map(|k| (code / n.pow(k as u32)) % n).collect();
        let mut degree = vec![1usize; n];
        for &s in &seq {
            degree[s] += 1;
        }
        let mut weight = 0.0;
        for s in seq.drain(..) {
            let leaf = (0..n)
                .find(|&v| degree[v] == 1)
                .expect("a Prüfer step always has a leaf");
            weight += w[leaf][s];
            degree[leaf] = 0;
            degree[s] -= 1;
        }
        let last: Vec<usize> = (0..n).filter(|&v| degree[v] == 1).collect();
        weight += w[last[0]][last[1]];
        best = best.max(weight);
    }
    best
}

fn random_weights(n: usize, rng: &mut SmallRng) -> Vec<Vec<f64>> {
    let mut w = vec![vec![0.0; n]; n];
    for (a, b) in (0..n).flat_map(|a| (a + 1..n).map(move |b| (a, b))) {
        let x = rng.random::<f64>();
        w[a][b] = x;
        w[b][a] = x;
    }
    w
}

#[test]
fn prim_finds_the_maximum_tree_found_by_enumeration() {
    let mut rng = SmallRng::seed_from_u64(2);
    for trial in 0..40 {
        let n = 3 + trial % 4;
        let w = random_weights(n, &mut rng);
        let root = trial % n;
        let tree = maximum_spanning_tree(&w, root, false).expect("valid input");
        assert_rooted_tree(&tree, root);
        let best = brute_force_max(&w);
        assert!(
            (tree_weight(&tree, &w) - best).abs() < 1e-12,
            "trial {trial}"
        );
    }
}

#[test]
fn zero_weights_give_a_tree_or_an_empty_forest() {
    let w = vec![vec![0.0; 5]; 5];
    assert_rooted_tree(&maximum_spanning_tree(&w, 2, false).expect("valid"), 2);
    let forest = maximum_spanning_tree(&w, 2, true).expect("valid");
    assert!(forest.iter().all(Vec::is_empty));
}

#[test]
fn dropping_nonpositive_edges_gives_the_maximum_forest() {
    // Components {0, 2, 4} and {1, 3}; no weight across them.
    let mut rng = SmallRng::seed_from_u64(4);
    let full = random_weights(5, &mut rng);
    let mut w = vec![vec![0.0; 5]; 5];
    for (a, b) in [(0, 2), (0, 4), (2, 4), (1, 3)] {
        w[a][b] = full[a][b];
        w[b][a] = full[a][b];
    }
    let forest = maximum_spanning_tree(&w, 4, true).expect("valid");
    assert_eq!(forest.iter().map(Vec::len).sum::<usize>(), 3);
    assert!(forest[4].is_empty() && forest[1].is_empty(), "{forest:?}");
    assert_eq!(forest[3], vec![1]);
    let sub = vec![
        vec![0.0, w[0][2], w[0][4]],
        vec![w[2][0], 0.0, w[2][4]],
        vec![w[4][0], w[4][2], 0.0],
    ];
    assert!((tree_weight(&forest, &w) - brute_force_max(&sub) - w[1][3]).abs() < 1e-12);
    // Without dropping, a zero-weight edge joins the components into one tree.
    assert_rooted_tree(&maximum_spanning_tree(&w, 4, false).expect("valid"), 4);
}

#[test]
fn mutual_information_basics() {
    let vars = vec![
        Variable::new("x", &["a", "b"]),
        Variable::new("y", &["a", "b"]),
        Variable::new("z", &["a", "b"]),
    ];
    let data = DiscreteData::new(
        vars,
        vec![vec![0, 0, 1, 1], vec![0, 1, 0, 1], vec![0, 0, 1, 1]],
    )
    .expect("valid");
    let mi = mutual_information_matrix(&data);
    assert!(
        mi[0][1].abs() < 1e-15,
        "independent by construction: {}",
        mi[0][1]
    );
    assert!(
        (mi[0][2] - 2f64.ln()).abs() < 1e-12,
        "z = x: I = H(x) = ln 2"
    );
    assert!((mi[1][1] - 2f64.ln()).abs() < 1e-12);
    assert_eq!(
        chow_liu(&data, 0, true).expect("valid"),
        vec![vec![], vec![], vec![0]]
    );
    assert!(chow_liu(&data, 3, false).is_err());
}

#[test]
fn chow_liu_recovers_a_tree_skeleton() {
    let mut rng = SmallRng::seed_from_u64(8);
    // Chain-and-branch tree: 0 → 1 → 2, 1 → 3, 0 → 4.
    let truth = vec![vec![], vec![0], vec![1], vec![1], vec![0]];
    let net = random_network(random_variables(5, &mut rng), truth.clone(), &mut rng);
    let data = crate::task::bn::sample::sample(&net, 20_000, &mut rng);
    let tree = chow_liu(&data, 0, false).expect("valid");
    // Rooted at the true root, the orientation matches too.
    assert_eq!(tree, truth);
}
