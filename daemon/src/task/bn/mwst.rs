//! Maximum weight spanning tree as the initial DAG of the structure search (paper D,
//! Section III-B, following Leray & François 2004): the Chow–Liu tree (Chow & Liu 1968),
//! with pairwise empirical mutual information as edge weights, built by Prim's algorithm
//! and oriented away from a chosen root.

use crate::task::bn::{BnError, DiscreteData};

use crate::task::bn::invalid_option;

/// Weights at or below this count as "not positive" when dropping edges: empirical mutual
/// information is ≥ 0 in exact arithmetic, but rounding can leave ±1e-17 for independent
/// columns.
pub const NONPOSITIVE_TOLERANCE: f64 = 1e-12;

/// Empirical mutual information `I(X;Y) = Σ p(x,y) ln(p(x,y) / (p(x) p(y)))` (nats) of
/// every pair of columns; the diagonal holds the entropies `I(X;X) = H(X)`.
pub fn mutual_information_matrix(data: &DiscreteData) -> Vec<Vec<f64>> {
    let n = data.width();
    let rows = data.rows();
    let mut mi = vec![vec![0.0; n]; n];
    if rows == 0 {
        return mi;
    }
    let total = rows as f64;
    let marginals: Vec<Vec<f64>> = (0..n)
        .map(|v| {
            let mut c = vec![0.0; data.cardinality(v)];
            for &s in data.column(v) {
                c[s as usize] += 1.0;
            }
            c
        })
        .collect();
    let mut joint = Vec::new();
    for a in 0..n {
        for b in a..n {
            let (ca, cb) = (data.cardinality(a), data.cardinality(b));
            joint.clear();
            joint.resize(ca * cb, 0.0f64);
            for (&x, &y) in data.column(a).iter().zip(data.column(b)) {
                joint[x as usize * cb + y as usize] += 1.0;
            }
            let mut sum = 0.0;
            for x in 0..ca {
                for y in 0..cb {
                    let nxy = joint[x * cb + y];
                    if nxy > 0.0 {
                        sum += nxy * (nxy * total / (marginals[a][x] * marginals[b][y])).ln();
                    }
                }
            }
            mi[a][b] = sum / total;
            mi[b][a] = sum / total;
        }
    }
    mi
}

/// Maximum weight spanning tree of the complete graph with symmetric `weights`, oriented
/// away from `root`; returns parent sets (each node at most one parent).
///
/// Ties (including all-zero weights) are broken towards the lower node index, so the result
/// is always a spanning tree. With `drop_nonpositive`, edges of weight ≤
/// [`NONPOSITIVE_TOLERANCE`] are never used and the result is a maximum spanning forest:
/// the component of `root` is oriented from `root`, every other component from its lowest
/// index.
pub fn maximum_spanning_tree(
    weights: &[Vec<f64>],
    root: usize,
    drop_nonpositive: bool,
) -> Result<Vec<Vec<usize>>, BnError> {
    let n = weights.len();
    if root >= n {
        return Err(invalid_option(
            "root",
            format!("{root} is not one of the {n} variables"),
        ));
    }
    if let Some(row) = weights.iter().position(|r| r.len() != n) {
        return Err(BnError::Shape {
            variable: format!("<weight row {row}>"),
            what: "weight matrix row",
            expected: n,
            got: weights[row].len(),
        });
    }
    if weights.iter().flatten().any(|w| w.is_nan()) {
        return Err(invalid_option("weights", "contain NaN".into()));
    }
    let mut parents = vec![Vec::new(); n];
    let mut in_tree = vec![false; n];
    // Best connection of each outside node to the tree: (weight, tree node).
    let mut best: Vec<Option<(f64, usize)>> = vec![None; n];
    let mut next = Some(root);
    while let Some(u) = next {
        in_tree[u] = true;
        for v in 0..n {
            let w = weights[u][v];
            if in_tree[v] || (drop_nonpositive && w <= NONPOSITIVE_TOLERANCE) {
                continue;
            }
            if best[v].is_none_or(|(bw, _)| w > bw) {
                best[v] = Some((w, u));
            }
        }
        // Strictly-greater comparison keeps the lowest index among ties.
        let mut pick: Option<(f64, usize)> = None;
        for v in (0..n).filter(|&v| !in_tree[v]) {
            if let Some((w, _)) = best[v]
                && pick.is_none_or(|(pw, _)| w > pw)
            {
                pick = Some((w, v));
            }
        }
        next = match pick {
            Some((_, v)) => {
                let (_, from) = best[v].expect("picked nodes have a connection");
                parents[v].push(from);
                Some(v)
            }
            // No usable edge left: start the next component at its lowest index.
            None => (0..n).find(|&v| !in_tree[v]),
        };
    }
    Ok(parents)
}

/// Chow–Liu tree of `data` rooted at `root` (see [`maximum_spanning_tree`] for ties and
/// `drop_nonpositive`); the initial DAG of paper D's structure search.
pub fn chow_liu(
    data: &DiscreteData,
    root: usize,
    drop_nonpositive: bool,
) -> Result<Vec<Vec<usize>>, BnError> {
    if data.width() == 0 {
        return Err(BnError::Empty("no variables".into()));
    }
    maximum_spanning_tree(&mutual_information_matrix(data), root, drop_nonpositive)
}

#[cfg(test)]
mod tests;
