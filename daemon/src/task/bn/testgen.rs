//! Random DAGs, networks and datasets for the tests of this crate.

use crate::task::bn::{DiscreteData, Network, Variable};
use rand::Rng;
use rand::rngs::SmallRng;

/// A random DAG on `n` nodes: a random order, each earlier node a parent with
/// probability `p`, at most `max_parents` parents.
pub(crate) fn random_dag(
    n: usize,
    p: f64,
    max_parents: usize,
    rng: &mut SmallRng,
) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        order.swap(i, rng.random_range(0..=i));
    }
    let mut parents = vec![Vec::new(); n];
    for (k, &v) in order.iter().enumerate() {
        for &u in &order[..k] {
            if parents[v].len() < max_parents && rng.random::<f64>() < p {
                parents[v].push(u);
            }
        }
    }
    parents
}

/// Variables `x0, x1, ...` with 2–4 states each.
pub(crate) fn random_variables(n: usize, rng: &mut SmallRng) -> Vec<Variable> {
    (0..n)
        .map(|i| {
            let card = rng.random_range(2..=4);
            let states: Vec<String> = (0..card).map(|s| format!("s{s}")).collect();
            let refs: Vec<&str> = states.iter().map(String::as_str).collect();
            Variable::new(format!("x{i}"), &refs)
        })
        .collect()
}

/// A network on `parents` with random, fairly peaked CPT rows.
pub(crate) fn random_network(
    variables: Vec<Variable>,
    parents: Vec<Vec<usize>>,
    rng: &mut SmallRng,
) -> Network {
    let cpts = parents
        .iter()
        .enumerate()
        .map(|(v, ps)| {
            let card = variables[v].cardinality();
            let rows: usize = ps.iter().map(|&p| variables[p].cardinality()).product();
            let mut cpt = Vec::with_capacity(rows * card);
            for _ in 0..rows {
                let w: Vec<f64> = (0..card)
                    .map(|_| rng.random::<f64>().powi(3) + 0.01)
                    .collect();
                let sum: f64 = w.iter().sum();
                cpt.extend(w.iter().map(|x| x / sum));
            }
            cpt
        })
        .collect();
    Network::new(variables, parents, cpts)
        .expect("random CPT rows are normalised and the graph is a DAG")
}

/// A random network on a random DAG, and `rows` forward samples from it.
pub(crate) fn random_problem(n: usize, rows: usize, rng: &mut SmallRng) -> (Network, DiscreteData) {
    let parents = random_dag(n, 0.4, 3, rng);
    let vars = random_variables(n, rng);
    let net = random_network(vars, parents, rng);
    let data = crate::task::bn::sample::sample(&net, rows, rng);
    (net, data)
}
