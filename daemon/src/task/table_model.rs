//! A Bayesian network learned from a user's own table (`glance bn learn`): categorical
//! columns as they are, numeric columns with many distinct values discretised by a
//! Gaussian mixture as in paper D (Sec. III-B, Eq. 4); structure by a Chow–Liu tree and
//! hill climbing on BIC, CPTs with Dirichlet smoothing; queries by junction tree.

use std::path::Path;

use rand::SeedableRng;
use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::bn::{
    BnError, DiscreteData, HillClimbOptions, JunctionTree, Network, Table, Variable, bic, fit_cpts,
    learn_dag,
};
use super::select::{FeatureError, GmmDiscretiser, GmmParams};

/// Version of the table-model file.
pub const TABLE_MODEL_VERSION: u32 = 1;

/// Errors learning, loading or querying a table model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TableModelError {
    /// Reading the table or learning the network failed.
    #[error(transparent)]
    Bn(#[from] BnError),
    /// Discretising a numeric column failed.
    #[error("column '{column}': {source}")]
    Discretise {
        /// The column.
        column: String,
        /// What failed.
        source: FeatureError,
    },
    /// The model file cannot be read or written.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A malformed `--evidence` item.
    #[error("evidence '{0}': expected NAME=VALUE")]
    Evidence(String),
}

/// How a network variable is read from a table cell or an evidence value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum ColumnCoding {
    /// The cell text is the state.
    Categorical,
    /// A number, mapped to the mixture component of highest posterior.
    Continuous(Box<GmmDiscretiser>),
}

/// Settings of [`TableModel::learn`].
#[derive(Debug, Clone, PartialEq)]
pub struct TableLearnParams {
    /// A numeric column with more distinct values than this is continuous.
    pub max_levels: usize,
    /// Mixture components of a continuous column.
    pub states: usize,
    /// If set (and a target is given), choose each continuous column's number of states
    /// from these by 3-fold cross-validated log-likelihood of the target (paper D,
    /// Sec. V-3).
    pub tune_states: Option<Vec<usize>>,
    /// Largest parent set.
    pub max_parents: Option<usize>,
    /// Dirichlet equivalent sample size.
    pub alpha: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for TableLearnParams {
    fn default() -> Self {
        Self {
            max_levels: 10,
            states: 5,
            tune_states: None,
            max_parents: Some(4),
            alpha: 1.0,
            seed: 1,
        }
    }
}

/// A learned network with the codings of its columns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableModel {
    /// [`TABLE_MODEL_VERSION`].
    pub version: u32,
    /// The network (one node per column).
    pub network: Network,
    /// Coding per node.
    pub codings: Vec<ColumnCoding>,
    /// BIC of the learned DAG on the training table.
    pub bic: f64,
    /// Training rows.
    pub rows: usize,
}

fn discretiser(
    values: &[f64],
    states: usize,
    seed: u64,
    column: &str,
) -> Result<GmmDiscretiser, TableModelError> {
    let params = GmmParams {
        k: states,
        starts: 3,
        max_iter: 200,
        ..GmmParams::default()
    };
    GmmDiscretiser::fit(values, 1, &params, &mut SmallRng::seed_from_u64(seed)).map_err(|source| {
        TableModelError::Discretise {
            column: column.to_string(),
            source,
        }
    })
}

fn discretised_column(
    d: &GmmDiscretiser,
    values: &[f64],
    column: &str,
) -> Result<Vec<u32>, TableModelError> {
    d.discretise(values)
        .map_err(|source| TableModelError::Discretise {
            column: column.to_string(),
            source,
        })
}

fn learn_network(
    data: &DiscreteData,
    root: usize,
    params: &TableLearnParams,
) -> Result<(Network, f64), BnError> {
    let options = HillClimbOptions {
        max_parents: params.max_parents,
        ..HillClimbOptions::default()
    };
    let dag = learn_dag(data, root, &options)?;
    let score = bic(data, &dag.parents)?;
    Ok((fit_cpts(data, &dag.parents, params.alpha)?, score))
}

/// Mean log p(target | all other columns) over 3 folds.
fn cv_target_loglik(
    data: &DiscreteData,
    target: usize,
    params: &TableLearnParams,
) -> Result<f64, BnError> {
    let n = data.rows();
    let mut total = 0.0;
    let mut post = vec![0.0; data.cardinality(target)];
    let mut evidence = Vec::with_capacity(data.width());
    // Seeded shuffled folds: a sorted table must not put one class in one fold.
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut SmallRng::seed_from_u64(params.seed));
    let mut fold = vec![0usize; n];
    for (k, &i) in order.iter().enumerate() {
        fold[i] = k % 3;
    }
    for f in 0..3 {
        let train: Vec<usize> = (0..n).filter(|&i| fold[i] != f).collect();
        let (net, _) = learn_network(&data.select_rows(&train), target, params)?;
        let mut jt = JunctionTree::new(&net)?;
        for i in (0..n).filter(|&i| fold[i] == f) {
            evidence.clear();
            evidence.extend(
                (0..data.width())
                    .filter(|&v| v != target)
                    .map(|v| (v, data.column(v)[i] as usize)),
            );
            let p = match jt.posterior(&evidence, target, &mut post) {
                Ok(()) => post[data.column(target)[i] as usize],
                Err(BnError::ImpossibleEvidence) => 0.0,
                Err(e) => return Err(e),
            };
            total += p.max(1e-12).ln();
        }
    }
    Ok(total / n as f64)
}

impl TableModel {
    /// Learns a network over `columns` of `table` (all when empty); `target`, if given, is
    /// the spanning tree's root and the variable state tuning predicts.
    pub fn learn(
        table: &Table,
        columns: &[usize],
        target: Option<usize>,
        params: &TableLearnParams,
    ) -> Result<Self, TableModelError> {
        let columns: Vec<usize> = if columns.is_empty() {
            (0..table.column_names().len()).collect()
        } else {
            columns.to_vec()
        };
        let categorical = table.discrete(&columns)?;
        let mut variables: Vec<Variable> = categorical.variables().to_vec();
        let mut data_columns: Vec<Vec<u32>> = (0..columns.len())
            .map(|k| categorical.column(k).to_vec())
            .collect();
        let mut codings = vec![ColumnCoding::Categorical; columns.len()];
        let mut numeric: Vec<(usize, Vec<f64>)> = Vec::new();
        for (k, &col) in columns.iter().enumerate() {
            if Some(col) == target || variables[k].cardinality() <= params.max_levels {
                continue;
            }
            if let Ok(values) = table.numeric(col) {
                let name = variables[k].name.clone();
                let d = discretiser(&values, params.states, params.seed, &name)?;
                data_columns[k] = discretised_column(&d, &values, &name)?;
                variables[k] = d.variable(&name);
                codings[k] = ColumnCoding::Continuous(Box::new(d));
                numeric.push((k, values));
            }
        }
        let root = target
            .and_then(|t| columns.iter().position(|&c| c == t))
            .unwrap_or(0);
        let mut data = DiscreteData::new(variables.clone(), data_columns.clone())?;
        if let (Some(grid), Some(_)) = (&params.tune_states, target) {
            for (k, values) in &numeric {
                let name = variables[*k].name.clone();
                let mut best: Option<(f64, GmmDiscretiser)> = None;
                for &m in grid {
                    let d = discretiser(values, m, params.seed, &name)?;
                    let mut cols = data_columns.clone();
                    cols[*k] = discretised_column(&d, values, &name)?;
                    let mut vars = variables.clone();
                    vars[*k] = d.variable(&name);
                    let trial = DiscreteData::new(vars, cols)?;
                    let score = cv_target_loglik(&trial, root, params)?;
                    if best.as_ref().is_none_or(|(b, _)| score > *b) {
                        best = Some((score, d));
                    }
                }
                if let Some((_, d)) = best {
                    data_columns[*k] = discretised_column(&d, values, &name)?;
                    variables[*k] = d.variable(&name);
                    codings[*k] = ColumnCoding::Continuous(Box::new(d));
                }
            }
            data = DiscreteData::new(variables, data_columns)?;
        }
        let (network, score) = learn_network(&data, root, params)?;
        Ok(Self {
            version: TABLE_MODEL_VERSION,
            network,
            codings,
            bic: score,
            rows: data.rows(),
        })
    }

    /// Reads a model file.
    pub fn load(path: &Path) -> Result<Self, TableModelError> {
        let bad = |message: String| TableModelError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| bad(e.to_string()))?;
        let model: Self = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if model.version != TABLE_MODEL_VERSION {
            return Err(bad(format!(
                "model version {}, this build reads {TABLE_MODEL_VERSION}",
                model.version
            )));
        }
        if model.codings.len() != model.network.len() {
            return Err(bad(format!(
                "{} codings for {} nodes",
                model.codings.len(),
                model.network.len()
            )));
        }
        for (v, c) in model.codings.iter().enumerate() {
            if let ColumnCoding::Continuous(d) = c
                && (d.states() != model.network.cardinality(v) || d.dim() != 1)
            {
                return Err(bad(format!(
                    "node '{}' has {} states, its mixture {} components",
                    model.network.variables()[v].name,
                    model.network.cardinality(v),
                    d.states()
                )));
            }
        }
        Ok(model)
    }

    /// Writes the model as JSON.
    pub fn save(&self, path: &Path) -> Result<(), TableModelError> {
        let bad = |message: String| TableModelError::File {
            path: path.display().to_string(),
            message,
        };
        let text = serde_json::to_string(self).map_err(|e| bad(e.to_string()))?;
        std::fs::write(path, text).map_err(|e| bad(e.to_string()))
    }

    /// Parses `A=x,B=y` into (node, state): a state name, or for a continuous column a
    /// number (discretised) or a state name (`c0`, …).
    pub fn evidence(&self, text: &str) -> Result<Vec<(usize, usize)>, TableModelError> {
        let mut out = Vec::new();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| TableModelError::Evidence(item.to_string()))?;
            let (name, value) = (name.trim(), value.trim());
            let v = self.network.index_of(name)?;
            let var = &self.network.variables()[v];
            let state = match (&self.codings[v], value.parse::<f64>()) {
                (ColumnCoding::Continuous(d), Ok(x)) if x.is_finite() => {
                    d.state(&[x])
                        .map_err(|source| TableModelError::Discretise {
                            column: name.to_string(),
                            source,
                        })? as usize
                }
                _ => var.state_index(value)?,
            };
            out.push((v, state));
        }
        Ok(out)
    }

    /// p(target | evidence).
    pub fn posterior(
        &self,
        target: &str,
        evidence: &[(usize, usize)],
    ) -> Result<Vec<f64>, TableModelError> {
        let t = self.network.index_of(target)?;
        let mut jt = JunctionTree::new(&self.network)?;
        let mut out = vec![0.0; self.network.cardinality(t)];
        jt.posterior(evidence, t, &mut out)?;
        Ok(out)
    }
}

#[cfg(test)]
mod tests;
