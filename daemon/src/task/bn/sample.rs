//! Forward (ancestral) sampling of a network (Henrion 1988, probabilistic logic sampling):
//! variables are drawn in topological order, each from its CPT row selected by the parents
//! already drawn.

use crate::task::bn::{DiscreteData, Network};
use rand::Rng;

/// Draw `rows` independent samples from the joint distribution of `net`.
pub fn sample<R: Rng + ?Sized>(net: &Network, rows: usize, rng: &mut R) -> DiscreteData {
    let order = net
        .topological_order()
        .expect("a validated Network is acyclic");
    let n = net.len();
    let mut columns = vec![Vec::with_capacity(rows); n];
    let mut assignment = vec![0usize; n];
    for _ in 0..rows {
        for &v in &order {
            let card = net.cardinality(v);
            let row = net.parent_row(v, &assignment);
            let probs = &net.cpt(v)[row * card..(row + 1) * card];
            let state = draw(probs, rng.random::<f64>());
            assignment[v] = state;
            columns[v].push(state as u32);
        }
    }
    DiscreteData::new(net.variables().to_vec(), columns)
        .expect("sampled states are below each variable's cardinality")
}

/// Inverse-CDF draw from `probs` with `u` uniform in [0, 1). Rounding can leave the
/// cumulative sum just below `u`; then the last state with positive probability is taken,
/// so a zero-probability state is never drawn.
fn draw(probs: &[f64], u: f64) -> usize {
    let mut acc = 0.0;
    for (k, &p) in probs.iter().enumerate() {
        acc += p;
        if u < acc && p > 0.0 {
            return k;
        }
    }
    probs.iter().rposition(|&p| p > 0.0).unwrap_or(0)
}

#[cfg(test)]
mod tests;
