//! Kernel Logistic Regression, paper D, Section II-A (Eq. 1–2), after Zhu &
//! Hastie 2005 ("Kernel logistic regression and the import vector machine").
//!
//! Model: p(t = 1 | x) = σ(Σ_j w_j K(x, c_j) + b) with the Gaussian kernel
//! K(x, y) = exp(−|x − y|² / (2h²)) on inputs standardised with training
//! statistics (the [`Standardiser`] is stored in the model).
//!
//! Training minimises the regularised negative log-likelihood of paper D, Eq. 2,
//! −Σ_i log p(y_i | x_i) + η wᵀ K w, by Newton's method (IRLS) with an Armijo
//! step-halving line search, stopping when the relative objective decrease of a
//! step falls below `tol`.
//!
//! Additions to the paper's formulation, both standard:
//! * an **unpenalised bias b**, so that the regulariser shrinks towards the class
//!   prior σ(b) rather than towards p = ½ (paper D's data sets are balanced, so
//!   this matters little there, but it keeps the model sane on unbalanced folds);
//! * for n > `max_basis` the **subset-of-regressors (Nyström) approximation**:
//!   only m = `max_basis` basis points c_j (k-means++ centres or a random subset)
//!   carry weights, f(x) = Σ_{j≤m} w_j K(x, c_j) + b, with penalty η wᵀ K_mm w.
//!   Exact KLR needs an n × n Newton system per step (O(n³), n ≈ 1600 in paper D);
//!   the approximation costs O(n m²) per step, which is what lets 50 trials ×
//!   3 tasks × a CV grid run in minutes on two cores. For n ≤ `max_basis` every
//!   training point is a basis point and the fit is exact KLR.
//!
//! Numerically the problem is solved in whitened coordinates (see `nystrom.rs`);
//! eigen-directions of K_mm below 1e-10 of its largest eigenvalue are dropped,
//! which changes the solution only by terms of that relative size.

pub mod cv;

mod basis;
mod newton;
mod nystrom;
#[cfg(test)]
mod tests;

pub use basis::BasisSelection;

use crate::task::classify::error::{LearnerError, check_table, check_two_classes};
use crate::task::classify::kernel::median_pairwise_distance;
use crate::task::classify::standardise::Standardiser;
use newton::{NewtonFit, NewtonOptions, sigmoid};
use nystrom::Nystrom;
use serde::{Deserialize, Serialize};

/// Kernel bandwidth h, in units of the standardised inputs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Bandwidth {
    /// h itself.
    Absolute(f64),
    /// h = factor × median pairwise distance of the standardised training rows.
    MedianRelative(f64),
}

/// Hyper-parameters and solver settings of [`Klr::fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KlrConfig {
    /// Gaussian kernel bandwidth h.
    pub bandwidth: Bandwidth,
    /// Regularisation constant η of paper D, Eq. 2 (> 0).
    pub eta: f64,
    /// Largest n fitted exactly; above it, this many basis points are used.
    pub max_basis: usize,
    /// How basis points are chosen when n > `max_basis`.
    pub basis: BasisSelection,
    /// Seed for the basis choice (and the median-distance pair sample).
    pub seed: u64,
    /// Most Newton steps.
    pub max_iter: usize,
    /// Relative objective decrease at which Newton stops.
    pub tol: f64,
}

impl Default for KlrConfig {
    fn default() -> Self {
        Self {
            bandwidth: Bandwidth::MedianRelative(1.0),
            eta: 0.1,
            max_basis: 400,
            basis: BasisSelection::default(),
            seed: 0,
            max_iter: 100,
            tol: 1e-9,
        }
    }
}

/// What the Newton solver did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Objective (paper D, Eq. 2, plus the bias) after initialisation and after each step.
    pub objective_history: Vec<f64>,
    /// Whether the relative-change criterion was met within `max_iter` steps.
    pub converged: bool,
    /// Retained rank of K_mm (≤ number of basis points).
    pub rank: usize,
    /// True when every training point is a basis point (no approximation).
    pub exact: bool,
}

/// A fitted kernel logistic regression model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Klr {
    standardiser: Standardiser,
    /// Basis points in standardised units, row-major m × d.
    centres: Vec<f64>,
    /// Basis points in raw input units, row-major m × d (used by `probability`).
    raw_centres: Vec<f64>,
    /// Per-column 1 / (2 h² sd_k²): the kernel exponent evaluated in raw units.
    raw_scale: Vec<f64>,
    weights: Vec<f64>,
    bias: f64,
    bandwidth: f64,
    eta: f64,
    report: FitReport,
}

/// Converts boolean labels to the 0/1 targets of the likelihood.
pub(crate) fn targets(y: &[bool]) -> Vec<f64> {
    y.iter().map(|&v| f64::from(u8::from(v))).collect()
}

/// Flattens rows to a row-major table of standardised values.
pub(crate) fn standardised_table(s: &Standardiser, x: &[Vec<f64>]) -> Vec<f64> {
    x.iter()
        .flat_map(|r| r.iter().enumerate().map(|(k, &v)| s.value(k, v)))
        .collect()
}

pub(crate) fn check_hyper(h: f64, eta: f64) -> Result<(), LearnerError> {
    if !(h > 0.0 && h.is_finite()) {
        return Err(LearnerError::InvalidParameter(format!(
            "bandwidth {h} must be positive"
        )));
    }
    if !(eta > 0.0 && eta.is_finite()) {
        return Err(LearnerError::InvalidParameter(format!(
            "eta {eta} must be positive"
        )));
    }
    Ok(())
}

/// Basis points for `z` (all rows when n ≤ max_basis).
pub(crate) fn basis_for(
    z: &[f64],
    d: usize,
    max_basis: usize,
    sel: BasisSelection,
    seed: u64,
) -> Vec<f64> {
    let n = z.len() / d;
    if n <= max_basis {
        z.to_vec()
    } else {
        basis::choose_basis(z, d, max_basis, sel, seed)
    }
}

impl Klr {
    /// Fits KLR to rows `x` (n × d, finite) with labels `y` (both classes present).
    pub fn fit(x: &[Vec<f64>], y: &[bool], config: &KlrConfig) -> Result<Self, LearnerError> {
        let d = check_table(x, y.len())?;
        check_two_classes(y, "KLR training labels")?;
        if config.max_basis == 0 {
            return Err(LearnerError::InvalidParameter(
                "max_basis must be ≥ 1".into(),
            ));
        }
        let standardiser = Standardiser::fit(x)?;
        let z = standardised_table(&standardiser, x);
        let h = match config.bandwidth {
            Bandwidth::Absolute(h) => h,
            Bandwidth::MedianRelative(c) => c * median_pairwise_distance(&z, d, config.seed),
        };
        check_hyper(h, config.eta)?;
        let centres = basis_for(&z, d, config.max_basis, config.basis, config.seed);
        let exact = centres.len() == z.len();
        let nys = Nystrom::new(centres, d, h)?;
        let phi = nys.features(&z);
        let opts = NewtonOptions {
            max_iter: config.max_iter,
            tol: config.tol,
        };
        let fit = newton::newton(phi.as_ref(), &targets(y), config.eta, None, opts)?;
        Ok(Self::assemble(standardiser, nys, fit, h, config.eta, exact))
    }

    fn assemble(
        s: Standardiser,
        nys: Nystrom,
        fit: NewtonFit,
        h: f64,
        eta: f64,
        exact: bool,
    ) -> Self {
        let d = nys.d;
        let weights = nys.weights(&fit.alpha);
        let raw_centres = nys
            .centres
            .chunks_exact(d)
            .flat_map(|c| {
                c.iter()
                    .enumerate()
                    .map(|(k, &v)| s.inverse_value(k, v))
                    .collect::<Vec<_>>()
            })
            .collect();
        let raw_scale = s.sd().iter().map(|sd| nys.inv_two_h2 / (sd * sd)).collect();
        let report = FitReport {
            objective_history: fit.history,
            converged: fit.converged,
            rank: nys.rank(),
            exact,
        };
        Self {
            standardiser: s,
            centres: nys.centres,
            raw_centres,
            raw_scale,
            weights,
            bias: fit.bias,
            bandwidth: h,
            eta,
            report,
        }
    }

    /// Input dimension d.
    pub fn dim(&self) -> usize {
        self.raw_scale.len()
    }

    /// Latent decision value f(x) = Σ_j w_j K(x, c_j) + b for a raw input row.
    /// Does not allocate. Returns NaN when `x.len() != self.dim()`.
    pub fn decision(&self, x: &[f64]) -> f64 {
        let d = self.dim();
        if x.len() != d {
            return f64::NAN;
        }
        let mut f = self.bias;
        for (c, w) in self.raw_centres.chunks_exact(d).zip(&self.weights) {
            let mut e = 0.0;
            for ((xi, ci), a) in x.iter().zip(c).zip(&self.raw_scale) {
                let t = xi - ci;
                e += a * t * t;
            }
            f += w * (-e).exp();
        }
        f
    }

    /// p(t = 1 | x) of paper D, Eq. 1 for a raw (unstandardised) input row.
    /// Does not allocate. Returns NaN when `x.len() != self.dim()` (see
    /// [`Self::checked_probability`] for a typed error).
    pub fn probability(&self, x: &[f64]) -> f64 {
        sigmoid(self.decision(x))
    }

    /// [`Self::probability`] with the row length and finiteness checked.
    pub fn checked_probability(&self, x: &[f64]) -> Result<f64, LearnerError> {
        if x.len() != self.dim() {
            return Err(LearnerError::Shape(format!(
                "input has {} features, model has {}",
                x.len(),
                self.dim()
            )));
        }
        if x.iter().any(|v| !v.is_finite()) {
            return Err(LearnerError::NotFinite("KLR input"));
        }
        Ok(self.probability(x))
    }

    /// Kernel weights w_j, one per basis point.
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// Unpenalised bias b.
    pub fn bias(&self) -> f64 {
        self.bias
    }

    /// Basis points in standardised units (row-major, m × d).
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// Bandwidth h actually used (standardised units).
    pub fn bandwidth(&self) -> f64 {
        self.bandwidth
    }

    /// Regularisation constant η.
    pub fn eta(&self) -> f64 {
        self.eta
    }

    /// The training standardiser.
    pub fn standardiser(&self) -> &Standardiser {
        &self.standardiser
    }

    /// Solver trace.
    pub fn report(&self) -> &FitReport {
        &self.report
    }
}
