//! Family counts `N_ijk` and CPT estimation (paper D, Section III-B: parameters of the
//! network learned from the training data once the structure is fixed).
//!
//! Counting is one mixed-radix pass per parent column over all rows (column-major data, so
//! each pass is a tight loop), then one pass to tally `(row, state)` cells.

use crate::task::bn::{BnError, DiscreteData, Network};

use crate::task::bn::invalid_option;

/// Largest dense CPT (rows × states) that [`family_counts`] / [`fit_cpts`] will build.
pub const MAX_CPT_CELLS: usize = 1 << 26;

/// Largest number of parent configurations indexed densely while counting for a score;
/// beyond it the index is compressed to the configurations actually observed.
pub(crate) const DENSE_CONFIG_LIMIT: usize = 1 << 20;

/// Mixed-radix parent-configuration index of every row, last parent fastest (the
/// [`Network`] CPT layout). Returns the number of distinct index values.
///
/// With `compress_above = Some(limit)`, whenever the product of parent cardinalities would
/// exceed `limit` the indices are renumbered to observed configurations only (at most one
/// per row), so memory stays bounded; the BIC likelihood term only needs observed cells.
/// With `None` the index is always the exact CPT row.
pub(crate) fn config_index(
    data: &DiscreteData,
    parents: &[usize],
    compress_above: Option<usize>,
    index: &mut Vec<usize>,
) -> usize {
    index.clear();
    index.resize(data.rows(), 0);
    let mut configs = 1usize;
    for &p in parents {
        let card = data.cardinality(p);
        if compress_above.is_some_and(|limit| configs.saturating_mul(card) > limit) {
            configs = renumber(index, configs);
        }
        for (i, &s) in index.iter_mut().zip(data.column(p)) {
            *i = *i * card + s as usize;
        }
        configs *= card;
    }
    configs
}

/// Renumber index values (all below `configs`) to `0..distinct` in order of first appearance.
fn renumber(index: &mut [usize], configs: usize) -> usize {
    let mut id = vec![usize::MAX; configs];
    let mut next = 0;
    for i in index.iter_mut() {
        if id[*i] == usize::MAX {
            id[*i] = next;
            next += 1;
        }
        *i = id[*i];
    }
    next
}

/// Tally `counts[row * card(v) + state]` from a row → configuration index.
pub(crate) fn tally(
    data: &DiscreteData,
    v: usize,
    index: &[usize],
    configs: usize,
    counts: &mut Vec<u32>,
) {
    let card = data.cardinality(v);
    counts.clear();
    counts.resize(configs * card, 0);
    for (&row, &s) in index.iter().zip(data.column(v)) {
        counts[row * card + s as usize] += 1;
    }
}

/// Number of CPT rows `q_i` of `v` with `parents`, or an error when the dense table
/// would be larger than [`MAX_CPT_CELLS`].
fn dense_rows(data: &DiscreteData, v: usize, parents: &[usize]) -> Result<usize, BnError> {
    let mut rows = 1usize;
    for &p in parents {
        rows = rows.saturating_mul(data.cardinality(p));
    }
    let cells = rows.saturating_mul(data.cardinality(v));
    if cells > MAX_CPT_CELLS {
        return Err(BnError::Shape {
            variable: data.variables()[v].name.clone(),
            what: "CPT (too many parent configurations to tabulate)",
            expected: MAX_CPT_CELLS,
            got: cells,
        });
    }
    Ok(rows)
}

/// Check that `v` and its parents are columns of `data`, distinct and not `v` itself.
fn check_family(data: &DiscreteData, v: usize, parents: &[usize]) -> Result<(), BnError> {
    let n = data.width();
    let name = |x: usize| {
        data.variables()
            .get(x)
            .map_or_else(|| format!("#{x}"), |var| var.name.clone())
    };
    if v >= n {
        return Err(BnError::UnknownVariable(name(v)));
    }
    for (k, &p) in parents.iter().enumerate() {
        if p >= n || p == v {
            return Err(BnError::Shape {
                variable: name(v),
                what: "parent index (out of range or self)",
                expected: n,
                got: p,
            });
        }
        if parents[..k].contains(&p) {
            return Err(BnError::Duplicate(format!(
                "parent '{}' of '{}'",
                name(p),
                name(v)
            )));
        }
    }
    Ok(())
}

/// Family counts `N_ijk` of variable `v` with `parents`, laid out like the [`Network`] CPT:
/// `counts[j * card(v) + k]`, row `j` in mixed radix over `parents` as listed, last parent
/// fastest.
pub fn family_counts(
    data: &DiscreteData,
    v: usize,
    parents: &[usize],
) -> Result<Vec<u32>, BnError> {
    check_family(data, v, parents)?;
    let rows = dense_rows(data, v, parents)?;
    let mut index = Vec::new();
    let configs = config_index(data, parents, None, &mut index);
    debug_assert_eq!(configs, rows);
    let mut counts = Vec::new();
    tally(data, v, &index, configs, &mut counts);
    Ok(counts)
}

/// Fit every CPT of the DAG `parents` to `data` and build the [`Network`].
///
/// Smoothing is BDeu-style with equivalent sample size `alpha` (Heckerman, Geiger &
/// Chickering 1995): each cell gets the pseudo-count `alpha / (q_i r_i)`, so
/// `θ_ijk = (N_ijk + α/(q_i r_i)) / (N_ij + α/q_i)`. This spreads a fixed total prior
/// weight over the table, so large families are not swamped by their pseudo-counts (unlike
/// a per-cell Laplace count). `alpha = 0` is the maximum-likelihood estimate; rows never
/// seen in the data (`N_ij = 0`) are then set to the uniform distribution.
pub fn fit_cpts(
    data: &DiscreteData,
    parents: &[Vec<usize>],
    alpha: f64,
) -> Result<Network, BnError> {
    if !(alpha.is_finite() && alpha >= 0.0) {
        return Err(invalid_option(
            "alpha",
            format!("must be finite and >= 0, got {alpha}"),
        ));
    }
    if parents.len() != data.width() {
        return Err(BnError::Shape {
            variable: "<dataset>".into(),
            what: "parent-set list",
            expected: data.width(),
            got: parents.len(),
        });
    }
    let mut cpts = Vec::with_capacity(parents.len());
    for (v, ps) in parents.iter().enumerate() {
        let counts = family_counts(data, v, ps)?;
        let card = data.cardinality(v);
        let rows = counts.len() / card;
        let cell_prior = alpha / (rows * card) as f64;
        let mut cpt = Vec::with_capacity(counts.len());
        for row in counts.chunks_exact(card) {
            let total: f64 =
                row.iter().map(|&c| f64::from(c)).sum::<f64>() + cell_prior * card as f64;
            if total > 0.0 {
                cpt.extend(row.iter().map(|&c| (f64::from(c) + cell_prior) / total));
            } else {
                cpt.extend(std::iter::repeat_n(1.0 / card as f64, card));
            }
        }
        cpts.push(cpt);
    }
    Network::new(data.variables().to_vec(), parents.to_vec(), cpts)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::task::bn::Variable;

    fn small() -> DiscreteData {
        // a: 2 states, b: 3 states, c: 2 states.
        let vars = vec![
            Variable::new("a", &["0", "1"]),
            Variable::new("b", &["x", "y", "z"]),
            Variable::new("c", &["u", "v"]),
        ];
        let a = vec![0, 1, 1, 0, 1, 1];
        let b = vec![2, 0, 1, 2, 2, 0];
        let c = vec![1, 1, 0, 0, 1, 1];
        DiscreteData::new(vars, vec![a, b, c]).expect("valid by construction")
    }

    #[test]
    fn counts_follow_cpt_layout_last_parent_fastest() {
        let d = small();
        let counts = family_counts(&d, 2, &[0, 1]).expect("valid family");
        assert_eq!(counts.len(), 2 * 3 * 2);
        // Brute force: row = a * 3 + b.
        let mut expect = vec![0u32; 12];
        for r in 0..d.rows() {
            let row = d.column(0)[r] as usize * 3 + d.column(1)[r] as usize;
            expect[row * 2 + d.column(2)[r] as usize] += 1;
        }
        assert_eq!(counts, expect);
        // Parent order matters for the layout: (b, a) gives row = b * 2 + a.
        let swapped = family_counts(&d, 2, &[1, 0]).expect("valid family");
        for a in 0..2 {
            for b in 0..3 {
                for k in 0..2 {
                    assert_eq!(swapped[(b * 2 + a) * 2 + k], counts[(a * 3 + b) * 2 + k]);
                }
            }
        }
    }

    #[test]
    fn compressed_index_partitions_rows_like_the_dense_one() {
        let d = small();
        let mut dense = Vec::new();
        let q = config_index(&d, &[0, 1, 2], None, &mut dense);
        assert_eq!(q, 12);
        let mut sparse = Vec::new();
        // A limit of 2 forces renumbering before the second and third parent.
        let m = config_index(&d, &[0, 1, 2], Some(2), &mut sparse);
        let distinct: std::collections::HashSet<_> = dense.iter().collect();
        assert!(m >= distinct.len() && m <= 2 * d.rows());
        assert!(sparse.iter().all(|&i| i < m));
        for i in 0..d.rows() {
            for j in 0..d.rows() {
                assert_eq!(
                    dense[i] == dense[j],
                    sparse[i] == sparse[j],
                    "rows {i}, {j}"
                );
            }
        }
    }

    #[test]
    fn mle_and_bdeu_estimates() {
        let d = small();
        let parents = vec![vec![], vec![0], vec![0, 1]];
        let mle = fit_cpts(&d, &parents, 0.0).expect("valid");
        // p(a=1) = 4/6.
        assert!((mle.cpt(0)[1] - 4.0 / 6.0).abs() < 1e-12);
        // a=0 rows: b = 2, 2 → p(b=z | a=0) = 1.
        assert!((mle.cpt(1)[2] - 1.0).abs() < 1e-12);
        // (a=0, b=x) never seen → uniform.
        assert_eq!(&mle.cpt(2)[0..2], &[0.5, 0.5]);
        let alpha = 3.0;
        let bdeu = fit_cpts(&d, &parents, alpha).expect("valid");
        // b | a: q = 2, r = 3, cell prior 0.5; a=0 has N = 2 with b=z twice.
        assert!((bdeu.cpt(1)[2] - (2.0 + 0.5) / (2.0 + 1.5)).abs() < 1e-12);
        assert!((bdeu.cpt(1)[0] - 0.5 / 3.5).abs() < 1e-12);
        assert!(fit_cpts(&d, &parents, -1.0).is_err());
        assert!(fit_cpts(&d, &[vec![], vec![1], vec![]], 0.0).is_err());
    }
}
