//! Junction-tree answers equal brute-force enumeration on many random small networks.

use crate::task::bn::{Network, Variable};
use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};

use super::JunctionTree;
use super::tests::{assert_matches_brute, brute};

/// A random DAG over `n` variables (random labelling, up to 3 parents each), cardinalities
/// 2–4 and Dirichlet(1) CPT rows. With `zeros`, about a quarter of the CPT entries are zero
/// (each row keeps one positive entry), which makes some evidence impossible.
fn random_network(rng: &mut SmallRng, n: usize, zeros: bool) -> Network {
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(rng);
    let cards: Vec<usize> = (0..n).map(|_| rng.random_range(2..=4)).collect();
    let mut parents = vec![Vec::new(); n];
    for i in 0..n {
        let v = order[i];
        let mut earlier: Vec<usize> = order[..i].to_vec();
        earlier.shuffle(rng);
        for &p in earlier.iter().take(3) {
            if rng.random_bool(0.5) {
                parents[v].push(p);
            }
        }
    }
    let cpts = (0..n)
        .map(|v| {
            let rows: usize = parents[v].iter().map(|&p| cards[p]).product();
            let mut cpt = Vec::with_capacity(rows * cards[v]);
            for _ in 0..rows {
                // Exponential draws normalised = Dirichlet(1, ..., 1).
                let mut row: Vec<f64> = (0..cards[v])
                    .map(|_| -(1.0 - rng.random::<f64>()).ln())
                    .collect();
                if zeros {
                    let keep = rng.random_range(0..cards[v]);
                    for (k, x) in row.iter_mut().enumerate() {
                        if k != keep && rng.random_bool(0.25) {
                            *x = 0.0;
                        }
                    }
                }
                let sum: f64 = row.iter().sum();
                cpt.extend(row.iter().map(|x| x / sum));
            }
            cpt
        })
        .collect();
    let vars = (0..n)
        .map(|v| {
            let states: Vec<String> = (0..cards[v]).map(|s| format!("s{s}")).collect();
            let refs: Vec<&str> = states.iter().map(String::as_str).collect();
            Variable::new(format!("x{v}"), &refs)
        })
        .collect();
    Network::new(vars, parents, cpts).expect("generated CPTs are normalised and acyclic")
}

/// Random evidence on `size` distinct variables, with random states.
fn random_evidence(rng: &mut SmallRng, net: &Network, size: usize) -> Vec<(usize, usize)> {
    let mut vars: Vec<usize> = (0..net.len()).collect();
    vars.shuffle(rng);
    vars.truncate(size);
    vars.iter()
        .map(|&v| (v, rng.random_range(0..net.cardinality(v))))
        .collect()
}

fn evidence_sizes(n: usize) -> [usize; 5] {
    [0, 1, n / 2, n.saturating_sub(1), n]
}

#[test]
fn random_networks_match_brute_force() {
    let mut rng = SmallRng::seed_from_u64(0x5eed_0001);
    for trial in 0..300 {
        let n = 1 + trial % 8;
        let net = random_network(&mut rng, n, false);
        let mut jt = JunctionTree::new(&net).expect("small networks compile");
        for size in evidence_sizes(n) {
            let e = random_evidence(&mut rng, &net, size);
            assert_matches_brute(&mut jt, &net, &e, 1e-12);
        }
    }
}

#[test]
fn random_networks_with_zero_entries_match_brute_force() {
    let mut rng = SmallRng::seed_from_u64(0x5eed_0002);
    let mut impossible = 0;
    for trial in 0..300 {
        let n = 1 + trial % 8;
        let net = random_network(&mut rng, n, true);
        let mut jt = JunctionTree::new(&net).expect("small networks compile");
        for size in evidence_sizes(n) {
            let e = random_evidence(&mut rng, &net, size);
            if brute(&net, &e).p_e == 0.0 {
                impossible += 1;
            }
            assert_matches_brute(&mut jt, &net, &e, 1e-12);
        }
    }
    // Otherwise the ImpossibleEvidence branch would go untested.
    assert!(
        impossible > 20,
        "only {impossible} impossible evidence sets drawn"
    );
}

#[test]
fn random_junction_trees_are_valid() {
    // Every family lies in a clique, cliques are maximal, and shared variables satisfy the
    // running-intersection property (each variable's cliques form a connected subtree).
    let mut rng = SmallRng::seed_from_u64(0x5eed_0003);
    for trial in 0..200 {
        let net = random_network(&mut rng, 1 + trial % 12, false);
        let jt = JunctionTree::new(&net).expect("compiles");
        let k = jt.clique_count();
        let cliques: Vec<&[usize]> = (0..k).map(|c| jt.clique_variables(c)).collect();
        for v in 0..net.len() {
            let mut fam = net.parents(v).to_vec();
            fam.push(v);
            assert!(cliques.iter().any(|c| fam.iter().all(|x| c.contains(x))));
            // Cliques holding v, and tree edges whose separator holds v: a connected
            // subgraph of a tree has exactly one edge fewer than nodes.
            let nodes = cliques.iter().filter(|c| c.contains(&v)).count();
            let edges = jt
                .edges
                .iter()
                .filter(|e| cliques[e.a].contains(&v) && cliques[e.b].contains(&v))
                .count();
            assert_eq!(edges + 1, nodes, "variable {v}'s cliques are not connected");
        }
        for (i, a) in cliques.iter().enumerate() {
            for (j, b) in cliques.iter().enumerate() {
                assert!(
                    i == j || !a.iter().all(|x| b.contains(x)),
                    "clique {i} ⊆ {j}"
                );
            }
        }
        assert_eq!(jt.edges.len() + 1, k, "one tree over all cliques");
    }
}
