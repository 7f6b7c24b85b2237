//! Paper D, Sec. VI-B: 50 trials of 20 % hold-out; in each, the BN's structure and CPTs
//! are learned on the training rows and p(T | evidence) predicted for the held-out rows
//! with full (O, A, H) and partial (O, A₁₋₃) observation from the one network, against
//! kernel logistic regression trained separately for each observation condition.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use rand::SeedableRng;
use rand::rngs::SmallRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::bn::JunctionTree;
use super::classify::{
    Bandwidth, CvCell, Klr, KlrConfig, KlrCv, KlrCvConfig, auc, fpr_grid, mean_roc, roc_curve,
};
use super::features::{FeatureGroup, Task};
use super::gate::{Encoder, TaskModel};
use super::representation::Representation;
use super::selection::{SelectionError, SelectionParams, learn_network};

/// The four models of Table II.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Condition {
    /// KLR on O, A, H.
    KlrFull,
    /// KLR on O, A₁₋₃.
    KlrPartial,
    /// BN with O, A, H observed.
    BnFull,
    /// BN with O, A₁₋₃ observed.
    BnPartial,
}

impl Condition {
    /// Table II's column order.
    pub const ALL: [Condition; 4] = [
        Condition::KlrFull,
        Condition::KlrPartial,
        Condition::BnFull,
        Condition::BnPartial,
    ];

    /// Column label.
    pub fn label(self) -> &'static str {
        match self {
            Condition::KlrFull => "KLR full",
            Condition::KlrPartial => "KLR partial",
            Condition::BnFull => "BN full",
            Condition::BnPartial => "BN partial",
        }
    }
}

/// Settings of the evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrialParams {
    /// Trials (paper D: 50).
    pub trials: usize,
    /// Held-out fraction (paper D: 20 %).
    pub holdout: f64,
    /// Worker threads.
    pub threads: usize,
    /// Seed of the splits.
    pub seed: u64,
    /// Folds of the KLR hyper-parameter search.
    pub klr_folds: usize,
    /// KLR bandwidth grid, multiples of the median pairwise distance.
    pub klr_bandwidths: Vec<f64>,
    /// KLR η grid.
    pub klr_etas: Vec<f64>,
    /// KLR basis points (subset of regressors beyond this many rows).
    pub klr_basis: usize,
    /// Points of the FPR grid the ROC curves are averaged on.
    pub roc_points: usize,
}

impl Default for TrialParams {
    fn default() -> Self {
        Self {
            trials: 50,
            holdout: 0.2,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            seed: 1,
            klr_folds: 3,
            klr_bandwidths: vec![0.25, 0.5, 1.0, 2.0],
            klr_etas: vec![1e-3, 1e-2, 1e-1, 1.0],
            klr_basis: 400,
            roc_points: 101,
        }
    }
}

/// One trial's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// AUC per [`Condition`], Table II order.
    pub auc: [f64; 4],
    /// ROC curve per condition.
    pub roc: [Vec<(f64, f64)>; 4],
    /// The learned DAG (parent sets; node 0 = T).
    pub parents: Vec<Vec<usize>>,
}

/// The evaluation of one task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskEvaluation {
    /// The task.
    pub task: Task,
    /// Node names of the networks (T, then the selected groups).
    pub nodes: Vec<String>,
    /// Every trial.
    pub trials: Vec<Trial>,
    /// The FPR grid of the averaged curves.
    pub fpr: Vec<f64>,
    /// Mean and sd of the TPR on the grid per condition.
    pub mean_roc: Vec<(Vec<f64>, Vec<f64>)>,
    /// KLR hyper-parameters chosen by cross-validation, full observation.
    pub klr_full: CvCell,
    /// KLR hyper-parameters chosen by cross-validation, partial observation.
    pub klr_partial: CvCell,
}

impl TaskEvaluation {
    /// AUCs of one condition over the trials.
    pub fn aucs(&self, c: Condition) -> Vec<f64> {
        let i = Condition::ALL.iter().position(|&x| x == c).unwrap_or(0);
        self.trials.iter().map(|t| t.auc[i]).collect()
    }

    /// The trial whose BN (full observation) classified best: paper D shows that DAG
    /// (Fig. 4).
    pub fn best_dag(&self) -> Option<&Trial> {
        self.trials
            .iter()
            .max_by(|a, b| a.auc[2].total_cmp(&b.auc[2]))
    }
}

fn cv_klr(x: &[Vec<f64>], y: &[bool], params: &TrialParams) -> Result<CvCell, SelectionError> {
    let config = KlrCvConfig {
        folds: params.klr_folds,
        bandwidth_factors: params.klr_bandwidths.clone(),
        etas: params.klr_etas.clone(),
        seed: params.seed,
        max_basis: params.klr_basis,
        ..KlrCvConfig::default()
    };
    Ok(KlrCv::new(config).fit(x, y)?.best)
}

fn klr_scores(
    train_x: &[Vec<f64>],
    train_y: &[bool],
    test_x: &[Vec<f64>],
    cell: &CvCell,
    params: &TrialParams,
    seed: u64,
) -> Result<Vec<f64>, SelectionError> {
    let config = KlrConfig {
        bandwidth: Bandwidth::Absolute(cell.bandwidth),
        eta: cell.eta,
        max_basis: params.klr_basis,
        seed,
        tol: 1e-7,
        ..KlrConfig::default()
    };
    let model = Klr::fit(train_x, train_y, &config)?;
    Ok(test_x.iter().map(|x| model.probability(x)).collect())
}

/// Runs the trials for `task` with the groups and encoders selected in `model`.
/// `progress` is called after each trial.
pub fn evaluate_task(
    rep: &Representation,
    labels: &[bool],
    model: &TaskModel,
    selection: &SelectionParams,
    params: &TrialParams,
    progress: &(dyn Fn() + Sync),
) -> Result<TaskEvaluation, SelectionError> {
    let groups: Vec<(FeatureGroup, &Encoder)> = model
        .variables
        .iter()
        .map(|v| (v.group, &v.encoder))
        .collect();
    let full: Vec<FeatureGroup> = groups.iter().map(|g| g.0).collect();
    let planned: Vec<FeatureGroup> = full.iter().copied().filter(|g| g.planned()).collect();
    let all_rows: Vec<usize> = (0..rep.rows).collect();
    let data = rep.discrete(labels, &groups, &all_rows)?;
    let x_full = rep.design(&full, &all_rows);
    let x_partial = rep.design(&planned, &all_rows);
    let klr_full = cv_klr(&x_full, labels, params)?;
    let klr_partial = cv_klr(&x_partial, labels, params)?;
    let planned_nodes: Vec<usize> = (0..groups.len())
        .filter(|&i| groups[i].0.planned())
        .map(|i| i + 1)
        .collect();

    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Trial, SelectionError>>>> =
        Mutex::new((0..params.trials).map(|_| None).collect());
    let run_trial = |t: usize| -> Result<Trial, SelectionError> {
        let mut idx = all_rows.clone();
        idx.shuffle(&mut SmallRng::seed_from_u64(
            params.seed.wrapping_mul(1000).wrapping_add(t as u64),
        ));
        let n_test = ((rep.rows as f64) * params.holdout).round().max(1.0) as usize;
        let (test, train) = idx.split_at(n_test.min(rep.rows - 1));
        let net = learn_network(&data.select_rows(train), selection)?;
        let mut jt = JunctionTree::new(&net)?;
        let mut post = [0.0; 2];
        let mut evidence = Vec::with_capacity(groups.len());
        let mut bn_full = Vec::with_capacity(test.len());
        let mut bn_partial = Vec::with_capacity(test.len());
        for &i in test {
            evidence.clear();
            evidence.extend((1..data.width()).map(|v| (v, data.column(v)[i] as usize)));
            jt.posterior(&evidence, 0, &mut post)?;
            bn_full.push(post[1]);
            evidence.clear();
            evidence.extend(
                planned_nodes
                    .iter()
                    .map(|&v| (v, data.column(v)[i] as usize)),
            );
            jt.posterior(&evidence, 0, &mut post)?;
            bn_partial.push(post[1]);
        }
        let pick = |x: &[Vec<f64>], rows: &[usize]| -> Vec<Vec<f64>> {
            rows.iter().map(|&i| x[i].clone()).collect()
        };
        let train_y: Vec<bool> = train.iter().map(|&i| labels[i]).collect();
        let test_y: Vec<bool> = test.iter().map(|&i| labels[i]).collect();
        let seed = params.seed ^ t as u64;
        let klr_f = klr_scores(
            &pick(&x_full, train),
            &train_y,
            &pick(&x_full, test),
            &klr_full,
            params,
            seed,
        )?;
        let klr_p = klr_scores(
            &pick(&x_partial, train),
            &train_y,
            &pick(&x_partial, test),
            &klr_partial,
            params,
            seed,
        )?;
        let scores = [klr_f, klr_p, bn_full, bn_partial];
        let mut aucs = [0.0; 4];
        let mut rocs: [Vec<(f64, f64)>; 4] = Default::default();
        for (k, s) in scores.iter().enumerate() {
            aucs[k] = auc(s, &test_y)?;
            rocs[k] = roc_curve(s, &test_y)?;
        }
        Ok(Trial {
            auc: aucs,
            roc: rocs,
            parents: net.parent_sets().to_vec(),
        })
    };
    std::thread::scope(|scope| {
        for _ in 0..params.threads.max(1) {
            scope.spawn(|| {
                loop {
                    let t = next.fetch_add(1, Ordering::Relaxed);
                    if t >= params.trials {
                        break;
                    }
                    let r = run_trial(t);
                    if let Ok(mut all) = results.lock() {
                        all[t] = Some(r);
                    }
                    progress();
                }
            });
        }
    });
    let results = results.into_inner().unwrap_or_default();
    let mut trials = Vec::with_capacity(params.trials);
    for r in results.into_iter().flatten() {
        trials.push(r?);
    }
    if trials.len() != params.trials {
        return Err(SelectionError::Data {
            task: model.task,
            message: format!(
                "{} of {} trials finished (a worker thread failed)",
                trials.len(),
                params.trials
            ),
        });
    }
    let fpr = fpr_grid(params.roc_points);
    let mut curves = Vec::with_capacity(4);
    for k in 0..4 {
        let c: Vec<Vec<(f64, f64)>> = trials.iter().map(|t| t.roc[k].clone()).collect();
        curves.push(mean_roc(&c, &fpr)?);
    }
    let mut nodes = vec!["T".to_string()];
    nodes.extend(full.iter().map(|g| g.name().to_string()));
    Ok(TaskEvaluation {
        task: model.task,
        nodes,
        trials,
        fpr,
        mean_roc: curves,
        klr_full,
        klr_partial,
    })
}
