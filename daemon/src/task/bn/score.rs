//! The Bayesian information criterion (paper D, Section III-B, its reference 24; Schwarz
//! 1978) and the data log-likelihood of a network.
//!
//! Local score of a family, natural log, same convention as pgmpy's `BicScore`:
//! `BIC(v | pa) = Σ_jk N_ijk ln(N_ijk / N_ij) − ½ ln(N) (r_i − 1) q_i`, where `q_i` is the
//! full product of parent cardinalities (observed or not). The network score is the sum
//! over families, i.e. the MLE log-likelihood minus `½ ln N` times the free parameters.

use std::collections::HashMap;

use crate::task::bn::{BnError, DiscreteData, Network};

use crate::task::bn::params::{DENSE_CONFIG_LIMIT, config_index, tally};

/// BIC local scores with a cache keyed by (variable, sorted parent set) — stored as one
/// vector `[v, p_1 < p_2 < ...]` so lookups need no allocation — and reusable counting
/// buffers. The score of a family does not depend on the order of its parents.
#[derive(Debug)]
pub struct BicScorer<'a> {
    data: &'a DiscreteData,
    half_ln_n: f64,
    /// `n ln n` for `n = 0..=rows`, so the likelihood term needs no logarithm per cell.
    n_ln_n: Vec<f64>,
    cache: HashMap<Vec<usize>, f64>,
    index: Vec<usize>,
    counts: Vec<u32>,
    key: Vec<usize>,
}

impl<'a> BicScorer<'a> {
    /// A scorer over `data` (empty cache).
    pub fn new(data: &'a DiscreteData) -> Self {
        let rows = data.rows();
        let n_ln_n = (0..=rows)
            .map(|n| {
                if n == 0 {
                    0.0
                } else {
                    n as f64 * (n as f64).ln()
                }
            })
            .collect();
        let half_ln_n = if rows == 0 {
            0.0
        } else {
            0.5 * (rows as f64).ln()
        };
        Self {
            data,
            half_ln_n,
            n_ln_n,
            cache: HashMap::new(),
            index: Vec::new(),
            counts: Vec::new(),
            key: Vec::new(),
        }
    }

    /// The dataset scored.
    pub fn data(&self) -> &'a DiscreteData {
        self.data
    }

    /// Number of cached family scores.
    pub fn cached(&self) -> usize {
        self.cache.len()
    }

    /// BIC local score of `v` with `parents` (indices must be valid columns, distinct and
    /// not `v`; callers inside this crate guarantee that).
    pub fn local(&mut self, v: usize, parents: &[usize]) -> f64 {
        self.key.clear();
        self.key.push(v);
        self.key.extend_from_slice(parents);
        self.key[1..].sort_unstable();
        if let Some(&s) = self.cache.get(self.key.as_slice()) {
            return s;
        }
        let s = self.compute(v);
        self.cache.insert(self.key.clone(), s);
        s
    }

    /// Count and score the family `(v, self.key[1..])` without the cache.
    fn compute(&mut self, v: usize) -> f64 {
        let data = self.data;
        let parents = &self.key[1..];
        let configs = config_index(data, parents, Some(DENSE_CONFIG_LIMIT), &mut self.index);
        tally(data, v, &self.index, configs, &mut self.counts);
        let card = data.cardinality(v);
        let mut ll = 0.0;
        for row in self.counts.chunks_exact(card) {
            let mut total = 0usize;
            for &c in row {
                ll += self.n_ln_n[c as usize];
                total += c as usize;
            }
            ll -= self.n_ln_n[total];
        }
        let q: f64 = self.key[1..]
            .iter()
            .map(|&p| data.cardinality(p) as f64)
            .product();
        ll - self.half_ln_n * (card as f64 - 1.0) * q
    }

    /// BIC of a whole DAG given by parent sets (sum of local scores).
    pub fn total(&mut self, parents: &[Vec<usize>]) -> f64 {
        parents
            .iter()
            .enumerate()
            .map(|(v, ps)| self.local(v, ps))
            .sum()
    }
}

/// Check that `parents` is a DAG over the columns of `data`.
pub(crate) fn check_dag(data: &DiscreteData, parents: &[Vec<usize>]) -> Result<(), BnError> {
    let n = data.width();
    if parents.len() != n {
        return Err(BnError::Shape {
            variable: "<dataset>".into(),
            what: "parent-set list",
            expected: n,
            got: parents.len(),
        });
    }
    for (v, ps) in parents.iter().enumerate() {
        let name = &data.variables()[v].name;
        for (k, &p) in ps.iter().enumerate() {
            if p >= n || p == v {
                return Err(BnError::Shape {
                    variable: name.clone(),
                    what: "parent index (out of range or self)",
                    expected: n,
                    got: p,
                });
            }
            if ps[..k].contains(&p) {
                return Err(BnError::Duplicate(format!("parent of '{name}'")));
            }
        }
    }
    crate::task::bn::network::topological_order(parents)
        .map(|_| ())
        .map_err(|v| BnError::Cycle(data.variables()[v].name.clone()))
}

/// BIC local score of variable `v` with `parents` (formula in the module documentation).
pub fn bic_local(data: &DiscreteData, v: usize, parents: &[usize]) -> Result<f64, BnError> {
    if v >= data.width() {
        return Err(BnError::UnknownVariable(format!("#{v}")));
    }
    let mut family = vec![Vec::new(); data.width()];
    family[v] = parents.to_vec();
    check_dag(data, &family)?;
    Ok(BicScorer::new(data).local(v, parents))
}

/// BIC of the DAG `parents` on `data`: the sum of the local scores.
pub fn bic(data: &DiscreteData, parents: &[Vec<usize>]) -> Result<f64, BnError> {
    check_dag(data, parents)?;
    Ok(BicScorer::new(data).total(parents))
}

/// Log-likelihood `Σ_rows ln p(row)` of `data` under `net`, computed row by row from the
/// CPTs (paper D, Eq. 3). `-inf` when some row has probability zero. The data's variables
/// must have the network's cardinalities, in the same order.
pub fn log_likelihood(net: &Network, data: &DiscreteData) -> Result<f64, BnError> {
    if data.width() != net.len() {
        return Err(BnError::Shape {
            variable: "<dataset>".into(),
            what: "variable list (vs network)",
            expected: net.len(),
            got: data.width(),
        });
    }
    for v in 0..net.len() {
        if data.cardinality(v) != net.cardinality(v) {
            return Err(BnError::Shape {
                variable: net.variables()[v].name.clone(),
                what: "state list (data vs network)",
                expected: net.cardinality(v),
                got: data.cardinality(v),
            });
        }
    }
    let mut assignment = vec![0usize; net.len()];
    let mut total = 0.0;
    for r in 0..data.rows() {
        for (v, a) in assignment.iter_mut().enumerate() {
            *a = data.column(v)[r] as usize;
        }
        total += (0..net.len())
            .map(|v| net.conditional(v, &assignment).ln())
            .sum::<f64>();
    }
    Ok(total)
}

#[cfg(test)]
mod tests;
