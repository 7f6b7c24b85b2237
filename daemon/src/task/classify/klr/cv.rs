//! k-fold cross-validation of the KLR bandwidth h and regulariser η
//! ("the kernel bandwidth parameters and η are chosen by cross-validation",
//! paper D, Section II-A).
//!
//! The inputs are standardised once with statistics of the whole training set
//! handed to [`KlrCv::fit`] (unsupervised and never touching the caller's test
//! data), so one bandwidth means the same thing in every fold and in the final
//! refit. Per fold, basis points are chosen once; per (fold, h) the Nyström
//! features are built once; the η grid is then swept from strongest to weakest
//! regularisation, each Newton run warm-started at the previous solution.

use super::newton::{self, NewtonOptions, decision_values, sigmoid, softplus};
use super::nystrom::Nystrom;
use super::{
    Bandwidth, BasisSelection, Klr, KlrConfig, basis_for, check_hyper, standardised_table, targets,
};
use crate::task::classify::error::{LearnerError, check_table, check_two_classes};
use crate::task::classify::folds::stratified_folds;
use crate::task::classify::kernel::median_pairwise_distance;
use crate::task::classify::roc::auc;
use crate::task::classify::standardise::Standardiser;
use serde::{Deserialize, Serialize};

/// Validation criterion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CvMetric {
    /// Mean negative log-likelihood per validation point (lower is better).
    LogLoss,
    /// Area under the ROC curve (higher is better), paper D's evaluation metric.
    Auc,
}

/// Grid and solver settings of [`KlrCv`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KlrCvConfig {
    /// Number of stratified folds k (≥ 2).
    pub folds: usize,
    /// Bandwidth grid as multiples of the median pairwise distance of the
    /// standardised training rows.
    pub bandwidth_factors: Vec<f64>,
    /// η grid (conventionally logarithmic).
    pub etas: Vec<f64>,
    /// Validation criterion.
    pub metric: CvMetric,
    /// Seed for fold assignment, basis choice and median pair sampling.
    pub seed: u64,
    /// As [`KlrConfig::max_basis`].
    pub max_basis: usize,
    /// As [`KlrConfig::basis`].
    pub basis: BasisSelection,
    /// As [`KlrConfig::max_iter`].
    pub max_iter: usize,
    /// Newton tolerance inside CV; rankings are insensitive to it, so it is
    /// looser than the refit's.
    pub tol: f64,
    /// Newton tolerance of the final refit on all rows (as [`KlrConfig::tol`]).
    pub refit_tol: f64,
}

impl Default for KlrCvConfig {
    fn default() -> Self {
        Self {
            folds: 5,
            bandwidth_factors: vec![0.25, 0.5, 1.0, 2.0],
            etas: vec![1e-3, 1e-2, 1e-1, 1.0, 10.0],
            metric: CvMetric::LogLoss,
            seed: 0,
            max_basis: 400,
            basis: BasisSelection::default(),
            max_iter: 100,
            tol: 1e-6,
            refit_tol: 1e-9,
        }
    }
}

/// Cross-validated score of one grid point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CvCell {
    /// Bandwidth as a multiple of the median distance.
    pub bandwidth_factor: f64,
    /// Absolute bandwidth h (standardised units).
    pub bandwidth: f64,
    /// Regularisation constant η.
    pub eta: f64,
    /// Mean over folds of the metric.
    pub score: f64,
    /// Standard deviation over folds of the metric.
    pub score_sd: f64,
}

/// Outcome of [`KlrCv::fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KlrCvResult {
    /// Model refitted on all rows with the best grid point.
    pub model: Klr,
    /// Best grid point.
    pub best: CvCell,
    /// Every grid point, bandwidth-major in the order of the config.
    pub grid: Vec<CvCell>,
    /// Median pairwise distance the bandwidth factors refer to.
    pub median_distance: f64,
}

/// Cross-validating KLR trainer.
#[derive(Debug, Clone, PartialEq)]
pub struct KlrCv {
    config: KlrCvConfig,
}

impl KlrCv {
    /// Creates a trainer with the given grid.
    pub fn new(config: KlrCvConfig) -> Self {
        Self { config }
    }

    /// The grid and settings.
    pub fn config(&self) -> &KlrCvConfig {
        &self.config
    }

    /// Scores the grid by k-fold CV and refits the best point on all rows.
    pub fn fit(&self, x: &[Vec<f64>], y: &[bool]) -> Result<KlrCvResult, LearnerError> {
        let c = &self.config;
        let d = check_table(x, y.len())?;
        check_two_classes(y, "KLR CV labels")?;
        if c.folds < 2 || c.bandwidth_factors.is_empty() || c.etas.is_empty() || c.max_basis == 0 {
            return Err(LearnerError::InvalidParameter(
                "CV needs ≥ 2 folds, non-empty grids and max_basis ≥ 1".into(),
            ));
        }
        let npos = y.iter().filter(|&&v| v).count();
        if npos.min(y.len() - npos) < c.folds {
            return Err(LearnerError::SingleClass("each CV fold needs both classes"));
        }
        let s = Standardiser::fit(x)?;
        let z = standardised_table(&s, x);
        let med = median_pairwise_distance(&z, d, c.seed);
        let hs: Vec<f64> = c.bandwidth_factors.iter().map(|f| f * med).collect();
        // Strong to weak regularisation so warm starts move along a smooth path.
        let mut eta_order: Vec<usize> = (0..c.etas.len()).collect();
        eta_order.sort_by(|&a, &b| c.etas[b].total_cmp(&c.etas[a]));
        for &h in &hs {
            for &eta in &c.etas {
                check_hyper(h, eta)?;
            }
        }
        let fold = stratified_folds(y, c.folds, c.seed);
        let opts = NewtonOptions {
            max_iter: c.max_iter,
            tol: c.tol,
        };
        // Fold scores, indexed by (bandwidth, eta) cell then fold.
        let ne = c.etas.len();
        let mut scores = vec![0.0; hs.len() * ne * c.folds];
        for k in 0..c.folds {
            let split = |want: bool| -> (Vec<f64>, Vec<bool>) {
                let idx = (0..y.len()).filter(|&i| (fold[i] == k) == want);
                let rows: Vec<usize> = idx.collect();
                let zz = rows
                    .iter()
                    .flat_map(|&i| z[i * d..(i + 1) * d].iter().copied())
                    .collect();
                (zz, rows.iter().map(|&i| y[i]).collect())
            };
            let (z_tr, y_tr) = split(false);
            let (z_va, y_va) = split(true);
            let t_tr = targets(&y_tr);
            let centres = basis_for(
                &z_tr,
                d,
                c.max_basis,
                c.basis,
                c.seed.wrapping_add(k as u64 + 1),
            );
            for (hi, &h) in hs.iter().enumerate() {
                let nys = Nystrom::new(centres.clone(), d, h)?;
                let phi_tr = nys.features(&z_tr);
                let phi_va = nys.features(&z_va);
                let mut warm: Option<(Vec<f64>, f64)> = None;
                for &ei in &eta_order {
                    let start = warm.as_ref().map(|(a, b)| (a.as_slice(), *b));
                    let fit = newton::newton(phi_tr.as_ref(), &t_tr, c.etas[ei], start, opts)?;
                    let f = decision_values(phi_va.as_ref(), &fit.alpha, fit.bias);
                    scores[(hi * ne + ei) * c.folds + k] = match c.metric {
                        CvMetric::LogLoss => {
                            f.iter()
                                .zip(&y_va)
                                .map(|(&fi, &yi)| softplus(fi) - if yi { fi } else { 0.0 })
                                .sum::<f64>()
                                / f.len() as f64
                        }
                        CvMetric::Auc => {
                            let p: Vec<f64> = f.iter().map(|&v| sigmoid(v)).collect();
                            auc(&p, &y_va)?
                        }
                    };
                    warm = Some((fit.alpha, fit.bias));
                }
            }
        }
        let mut grid = Vec::with_capacity(hs.len() * c.etas.len());
        for (hi, &h) in hs.iter().enumerate() {
            for (ei, &eta) in c.etas.iter().enumerate() {
                let v = &scores[(hi * ne + ei) * c.folds..(hi * ne + ei + 1) * c.folds];
                let mean = v.iter().sum::<f64>() / v.len() as f64;
                let var = v.iter().map(|s| (s - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
                grid.push(CvCell {
                    bandwidth_factor: c.bandwidth_factors[hi],
                    bandwidth: h,
                    eta,
                    score: mean,
                    score_sd: var.sqrt(),
                });
            }
        }
        let better = |a: f64, b: f64| match c.metric {
            CvMetric::LogLoss => a < b,
            CvMetric::Auc => a > b,
        };
        let mut best = grid[0].clone();
        for cell in &grid[1..] {
            if better(cell.score, best.score) {
                best = cell.clone();
            }
        }
        let config = KlrConfig {
            bandwidth: Bandwidth::Absolute(best.bandwidth),
            eta: best.eta,
            max_basis: c.max_basis,
            basis: c.basis,
            seed: c.seed,
            max_iter: c.max_iter,
            tol: c.refit_tol,
        };
        let model = Klr::fit(x, y, &config)?;
        Ok(KlrCvResult {
            model,
            best,
            grid,
            median_distance: med,
        })
    }
}
