//! Model selection of paper D, Sec. V, for one task: kernel PCA representation, HITON
//! Markov-blanket selection with the SVM wrapper and the paper's heuristics, and the number
//! of discrete states per variable chosen by cross-validated BN task classification; then
//! the network itself (maximum weight spanning tree start, hill climbing on BIC, Dirichlet
//! CPTs: Sec. III-B).

use std::collections::BTreeMap;

use rand::SeedableRng;
use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::bn::{
    BnError, DiscreteData, HillClimbOptions, JunctionTree, Network, fit_cpts, learn_dag,
};
use super::classify::{LearnerError, auc, cross_validated_accuracy};
use super::features::{FeatureGroup, FeatureSet, Task};
use super::gate::{Encoder, GateVariable, TaskModel};
use super::representation::Representation;
use super::select::hiton::{HitonParams, hiton_mb};

/// Errors of model selection.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SelectionError {
    /// Projection or discretisation failed.
    #[error(transparent)]
    Features(#[from] super::select::FeatureError),
    /// Structure or parameter learning failed.
    #[error(transparent)]
    Network(#[from] BnError),
    /// The SVM wrapper failed.
    #[error(transparent)]
    Classifier(#[from] LearnerError),
    /// A feature could not be encoded.
    #[error(transparent)]
    Encode(#[from] super::gate::GateError),
    /// Too few rows or one class only.
    #[error("task '{}': {message}", task.column())]
    Data {
        /// The task.
        task: Task,
        /// What is wrong.
        message: String,
    },
}

/// Settings of model selection and network learning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SelectionParams {
    /// Points kernel PCA learns its basis on.
    pub kpca_fit: usize,
    /// EM starts per mixture.
    pub gmm_starts: usize,
    /// HITON's significance level.
    pub hiton_alpha: f64,
    /// HITON's largest conditioning set.
    pub hiton_max_condition: usize,
    /// Rows the SVM wrapper uses (a seeded subset; the wrapper's cost grows as n²).
    pub wrapper_rows: usize,
    /// Folds of every cross-validation.
    pub folds: usize,
    /// SVM box constraint C.
    pub svm_c: f64,
    /// The wrapper stops once this cross-validated accuracy is reached (paper D: 95 %).
    pub stop_accuracy: f64,
    /// At most this many groups from each of O, A and H (paper D's heuristic 2).
    pub max_per_set: usize,
    /// Candidate numbers of states for the tuned groups (paper D, Sec. V-3).
    pub state_grid: Vec<usize>,
    /// Tune the number of states of every selected continuous group except npos (fixed at
    /// Table I's 16), not only paper D's {cvox, rad, fcon, iC, aNV}: our selections include
    /// groups the paper's did not (size, dir, pG, pC), and 5 states lose what separates
    /// them (size is the object's identity: 7 objects).
    pub tune_all_states: bool,
    /// Dirichlet equivalent sample size of the CPTs.
    pub dirichlet: f64,
    /// Largest parent set in structure search.
    pub max_parents: usize,
    /// Keep an arc from T to every selected group during structure search (a white list
    /// for hill climbing). The groups were selected as T's Markov blanket; with BIC's
    /// penalty on many-state variables (npos has 16 states) a free search on ~2000 rows
    /// often routes them through the object variables instead, and the network then
    /// ignores them given the object (see the README's gate figures for both variants).
    pub link_target: bool,
    /// Seed.
    pub seed: u64,
}

impl Default for SelectionParams {
    fn default() -> Self {
        Self {
            kpca_fit: 800,
            gmm_starts: 3,
            hiton_alpha: 0.05,
            hiton_max_condition: 3,
            wrapper_rows: 1000,
            folds: 3,
            svm_c: 4.0,
            stop_accuracy: 0.95,
            max_per_set: 2,
            state_grid: vec![2, 3, 5, 7, 9, 12],
            dirichlet: 1.0,
            max_parents: 3,
            link_target: true,
            tune_all_states: true,
            seed: 1,
        }
    }
}

/// What selection found for one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionReport {
    /// The task.
    pub task: Task,
    /// HITON's Markov blanket of T (all groups discretised at their default states).
    pub markov_blanket: Vec<FeatureGroup>,
    /// The wrapper's steps: the subset and its cross-validated SVM accuracy.
    pub wrapper_steps: Vec<(Vec<FeatureGroup>, f64)>,
    /// The selected groups.
    pub selected: Vec<FeatureGroup>,
    /// A haptic group the wrapper did not pick, added so the EXECUTED guard has one
    /// (`None`: the wrapper picked one itself).
    pub added_haptic: Option<FeatureGroup>,
    /// The number of states per selected group.
    pub states: BTreeMap<FeatureGroup, usize>,
    /// Cross-validated BN AUC (full observation) for each tried (group, states).
    pub state_trials: Vec<(FeatureGroup, usize, f64)>,
}

/// Learns a network over `data` with node 0 = T: Chow–Liu tree rooted at T, hill climbing
/// on BIC, CPTs with Dirichlet smoothing (paper D, Sec. III-B).
pub fn learn_network(data: &DiscreteData, params: &SelectionParams) -> Result<Network, BnError> {
    let required = if params.link_target {
        (1..data.width()).map(|v| (0, v)).collect()
    } else {
        Vec::new()
    };
    let options = HillClimbOptions {
        max_parents: Some(params.max_parents),
        required,
        ..HillClimbOptions::default()
    };
    let result = learn_dag(data, 0, &options)?;
    fit_cpts(data, &result.parents, params.dirichlet)
}

/// `folds` folds of `n` rows, seeded.
pub fn folds(n: usize, k: usize, seed: u64) -> Vec<Vec<usize>> {
    let mut idx: Vec<usize> = (0..n).collect();
    idx.shuffle(&mut SmallRng::seed_from_u64(seed));
    let k = k.max(2);
    (0..k)
        .map(|f| idx.iter().copied().skip(f).step_by(k).collect())
        .collect()
}

/// Cross-validated AUC of the BN with full observation, over `groups` with `encoders`.
fn bn_cv_auc(
    rep: &Representation,
    labels: &[bool],
    groups: &[(FeatureGroup, &Encoder)],
    params: &SelectionParams,
) -> Result<f64, SelectionError> {
    let all = rep.discrete(labels, groups, &(0..rep.rows).collect::<Vec<_>>())?;
    let mut scores = Vec::with_capacity(rep.rows);
    let mut truth = Vec::with_capacity(rep.rows);
    let mut evidence = Vec::with_capacity(groups.len());
    let mut post = [0.0; 2];
    for test in folds(rep.rows, params.folds, params.seed) {
        let mut is_test = vec![false; rep.rows];
        for &i in &test {
            is_test[i] = true;
        }
        let train: Vec<usize> = (0..rep.rows).filter(|&i| !is_test[i]).collect();
        let net = learn_network(&all.select_rows(&train), params)?;
        let mut jt = JunctionTree::new(&net)?;
        for &i in &test {
            evidence.clear();
            evidence.extend((1..all.width()).map(|v| (v, all.column(v)[i] as usize)));
            jt.posterior(&evidence, 0, &mut post)?;
            scores.push(post[1]);
            truth.push(labels[i]);
        }
    }
    Ok(auc(&scores, &truth)?)
}

fn set_count(groups: &[FeatureGroup], set: FeatureSet) -> usize {
    groups.iter().filter(|g| g.set() == set).count()
}

/// Runs model selection for `task` and trains its network on all rows.
pub fn select_task(
    task: Task,
    rep: &Representation,
    labels: &[bool],
    params: &SelectionParams,
) -> Result<(TaskModel, SelectionReport), SelectionError> {
    let positives = labels.iter().filter(|&&l| l).count();
    if rep.rows < 4 * params.folds || positives == 0 || positives == rep.rows {
        return Err(SelectionError::Data {
            task,
            message: format!(
                "{} rows, {positives} positive: too few, or one class only",
                rep.rows
            ),
        });
    }
    // Every group discretised at its default number of states, for HITON.
    let mut encoders: BTreeMap<FeatureGroup, Encoder> = BTreeMap::new();
    for g in FeatureGroup::ALL {
        encoders.insert(
            g,
            rep.encoder(g, g.default_states(), params.gmm_starts, params.seed)?,
        );
    }
    let every: Vec<(FeatureGroup, &Encoder)> = FeatureGroup::ALL
        .iter()
        .map(|&g| (g, &encoders[&g]))
        .collect();
    let all_rows: Vec<usize> = (0..rep.rows).collect();
    let data = rep.discrete(labels, &every, &all_rows)?;
    let hiton = HitonParams {
        alpha: params.hiton_alpha,
        max_conditioning: params.hiton_max_condition,
        ..HitonParams::default()
    };
    let markov_blanket: Vec<FeatureGroup> = hiton_mb(&data, 0, &hiton)?
        .into_iter()
        .map(|v| FeatureGroup::ALL[v - 1])
        .collect();

    // SVM wrapper (paper D, Sec. V-2): greedy forward from the required {obcl, npos},
    // candidates from the Markov blanket, at most `max_per_set` per set, stop at the
    // accuracy threshold or when no candidate improves.
    let mut sub: Vec<usize> = all_rows.clone();
    sub.shuffle(&mut SmallRng::seed_from_u64(params.seed ^ 0x5eed));
    sub.truncate(params.wrapper_rows.max(4 * params.folds));
    let y: Vec<bool> = sub.iter().map(|&i| labels[i]).collect();
    let accuracy = |groups: &[FeatureGroup]| -> Result<f64, SelectionError> {
        let x = standardised(rep.design(groups, &sub));
        let gamma = 1.0 / x[0].len() as f64;
        Ok(cross_validated_accuracy(
            &x,
            &y,
            params.folds,
            params.svm_c,
            gamma,
            params.seed,
        )?)
    };
    let mut selected = vec![FeatureGroup::Obcl, FeatureGroup::Npos];
    let mut best = accuracy(&selected)?;
    let mut wrapper_steps = vec![(selected.clone(), best)];
    while best < params.stop_accuracy {
        let mut step: Option<(FeatureGroup, f64)> = None;
        for &c in &markov_blanket {
            if selected.contains(&c) || set_count(&selected, c.set()) >= params.max_per_set {
                continue;
            }
            let mut trial = selected.clone();
            trial.push(c);
            let a = accuracy(&trial)?;
            if step.is_none_or(|(_, b)| a > b) {
                step = Some((c, a));
            }
        }
        match step {
            Some((c, a)) if a > best => {
                selected.push(c);
                best = a;
                wrapper_steps.push((selected.clone(), a));
            }
            _ => break,
        }
    }
    // Our addition: the EXECUTED guard needs a haptic group; if the wrapper stopped
    // without one, add the haptic group it scores best (from the blanket if any).
    let mut added_haptic = None;
    if set_count(&selected, FeatureSet::H) == 0 {
        let pool: Vec<FeatureGroup> = {
            let mb: Vec<FeatureGroup> = markov_blanket
                .iter()
                .copied()
                .filter(|g| g.set() == FeatureSet::H)
                .collect();
            if mb.is_empty() {
                FeatureGroup::ALL
                    .iter()
                    .copied()
                    .filter(|g| g.set() == FeatureSet::H)
                    .collect()
            } else {
                mb
            }
        };
        let mut pick: Option<(FeatureGroup, f64)> = None;
        for c in pool {
            let mut trial = selected.clone();
            trial.push(c);
            let a = accuracy(&trial)?;
            if pick.is_none_or(|(_, b)| a > b) {
                pick = Some((c, a));
            }
        }
        if let Some((c, a)) = pick {
            selected.push(c);
            added_haptic = Some(c);
            wrapper_steps.push((selected.clone(), a));
        }
    }
    selected.sort();

    // States (paper D, Sec. V-3): coordinate search over the grid for the tuned groups,
    // by cross-validated BN AUC with full observation.
    let mut states: BTreeMap<FeatureGroup, usize> =
        selected.iter().map(|&g| (g, g.default_states())).collect();
    let mut chosen: BTreeMap<FeatureGroup, Encoder> = selected
        .iter()
        .map(|&g| (g, encoders[&g].clone()))
        .collect();
    let mut state_trials = Vec::new();
    let tuned = |g: &FeatureGroup| {
        g.tuned_states()
            || (params.tune_all_states && !matches!(g, FeatureGroup::Obcl | FeatureGroup::Npos))
    };
    for &g in selected.iter().filter(|g| tuned(g)) {
        let mut best_here: Option<(usize, f64, Encoder)> = None;
        for &m in &params.state_grid {
            let enc = match rep.encoder(g, m, params.gmm_starts, params.seed) {
                Ok(e) => e,
                // More states than distinct values (e.g. size: one value per object).
                Err(super::select::FeatureError::TooFewDistinct { .. }) => continue,
                Err(e) => return Err(e.into()),
            };
            let groups: Vec<(FeatureGroup, &Encoder)> = selected
                .iter()
                .map(|&h| (h, if h == g { &enc } else { &chosen[&h] }))
                .collect();
            let a = bn_cv_auc(rep, labels, &groups, params)?;
            state_trials.push((g, m, a));
            if best_here.as_ref().is_none_or(|b| a > b.1) {
                best_here = Some((m, a, enc));
            }
        }
        if let Some((m, _, enc)) = best_here {
            states.insert(g, m);
            chosen.insert(g, enc);
        }
    }

    let groups: Vec<(FeatureGroup, &Encoder)> =
        selected.iter().map(|&g| (g, &chosen[&g])).collect();
    let network = learn_network(&rep.discrete(labels, &groups, &all_rows)?, params)?;
    let model = TaskModel {
        task,
        variables: selected
            .iter()
            .map(|&g| GateVariable {
                group: g,
                encoder: chosen[&g].clone(),
            })
            .collect(),
        network,
        threshold: 0.5,
    };
    let report = SelectionReport {
        task,
        markov_blanket,
        wrapper_steps,
        selected,
        added_haptic,
        states,
        state_trials,
    };
    Ok((model, report))
}

/// Rows standardised per column (zero mean, unit sd; constant columns left at 0).
pub fn standardised(mut x: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let Some(d) = x.first().map(Vec::len) else {
        return x;
    };
    let n = x.len() as f64;
    for j in 0..d {
        let mean = x.iter().map(|r| r[j]).sum::<f64>() / n;
        let var = x.iter().map(|r| (r[j] - mean).powi(2)).sum::<f64>() / n;
        let sd = if var > 0.0 { var.sqrt() } else { 1.0 };
        for r in &mut x {
            r[j] = (r[j] - mean) / sd;
        }
    }
    x
}

#[cfg(test)]
mod tests;
