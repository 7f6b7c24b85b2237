//! Gaussian mixture model with full covariances (paper D, Eq. 4:
//! `p(x) ∝ Σ_k λ_k N(x | u_k, Σ_k)`), learned by EM (Dempster, Laird & Rubin 1977) from
//! k-means++ seeds with several random starts; the start with the best final
//! log-likelihood is kept.
//!
//! Regularisation: every M-step covariance is the weighted sample covariance (1/N_k, the
//! maximum-likelihood form) plus `reg · I`, so no component can collapse to a singular
//! covariance on duplicate points. For `reg` small against the data variances the
//! perturbation of the M-step is second order and the EM log-likelihood trace stays
//! monotone (tested to 1e-9 relative).
//!
//! Components are sorted by their mean (lexicographically, first coordinate first) so that
//! the MAP component — the discrete state handed to the Bayesian network — is numbered the
//! same way on every fit of similar data.

use faer::{Mat, Side};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::task::select::error::{FeatureError, check_point, check_rows};
use em::{normalise_log, run_em};
use file::GmmFile;

/// Default covariance regularisation added to the diagonal.
pub const DEFAULT_REG: f64 = 1e-6;

/// Components whose responsibility mass falls below this keep their previous mean and
/// covariance (the M-step would divide by ~0) and get this mass as their weight.
const MIN_MASS: f64 = 1e-10;

/// EM settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GmmParams {
    /// Number of components M.
    pub k: usize,
    /// Random restarts (k-means++ seeding each time).
    pub starts: usize,
    /// Most EM iterations (M-steps) per start.
    pub max_iter: usize,
    /// Stop when the relative change of the log-likelihood is at most this.
    pub tol: f64,
    /// Added to every covariance diagonal (see module docs).
    pub reg: f64,
}

impl Default for GmmParams {
    fn default() -> Self {
        Self {
            k: 2,
            starts: 5,
            max_iter: 300,
            tol: 1e-6,
            reg: DEFAULT_REG,
        }
    }
}

/// One mixture component with its cached Cholesky factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Component {
    weight: f64,
    mean: Vec<f64>,
    /// Row-major `d × d`.
    cov: Vec<f64>,
    /// Lower Cholesky factor of `cov`, row-major.
    #[serde(skip)]
    chol: Vec<f64>,
    /// `ln λ − (d/2) ln 2π − Σ ln L_ii`.
    #[serde(skip)]
    log_norm: f64,
}

impl Component {
    fn new(weight: f64, mean: Vec<f64>, cov: Vec<f64>) -> Result<Self, FeatureError> {
        let d = mean.len();
        let l = Mat::<f64>::from_fn(d, d, |i, j| cov[i * d + j])
            .as_ref()
            .llt(Side::Lower)
            .map_err(|e| {
                FeatureError::Numerical(format!("covariance not positive definite: {e:?}"))
            })?;
        let chol: Vec<f64> = (0..d * d).map(|t| l.L()[(t / d, t % d)]).collect();
        let log_det_half: f64 = (0..d).map(|i| chol[i * d + i].ln()).sum();
        let log_norm =
            weight.ln() - 0.5 * d as f64 * (2.0 * std::f64::consts::PI).ln() - log_det_half;
        if !log_norm.is_finite() {
            return Err(FeatureError::Numerical(format!(
                "component normaliser is not finite (weight {weight})"
            )));
        }
        Ok(Self {
            weight,
            mean,
            cov,
            chol,
            log_norm,
        })
    }

    /// `ln λ_k + ln N(x | u_k, Σ_k)`, using `z` (length d) as scratch.
    fn log_weighted(&self, x: &[f64], z: &mut [f64]) -> f64 {
        let d = self.mean.len();
        let mut q = 0.0;
        // Forward substitution L y = x − μ; the Mahalanobis term is ‖y‖².
        for i in 0..d {
            let row = &self.chol[i * d..i * d + i];
            let s: f64 = row.iter().zip(&z[..i]).map(|(l, y)| l * y).sum();
            z[i] = (x[i] - self.mean[i] - s) / self.chol[i * d + i];
            q += z[i] * z[i];
        }
        self.log_norm - 0.5 * q
    }
}

/// A fitted Gaussian mixture.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GmmFile")]
pub struct Gmm {
    dim: usize,
    components: Vec<Component>,
    log_likelihood: f64,
    #[serde(skip)]
    trace: Vec<f64>,
}

impl Gmm {
    /// Fit with `k` components on `x` (row-major `n × d`), `starts` random starts, at most
    /// `max_iter` EM iterations each, relative log-likelihood tolerance `tol` and
    /// [`DEFAULT_REG`].
    pub fn fit<R: Rng + ?Sized>(
        x: &[f64],
        d: usize,
        k: usize,
        starts: usize,
        max_iter: usize,
        tol: f64,
        rng: &mut R,
    ) -> Result<Self, FeatureError> {
        let params = GmmParams {
            k,
            starts,
            max_iter,
            tol,
            reg: DEFAULT_REG,
        };
        Self::fit_with(x, d, &params, rng)
    }

    /// Fit with explicit [`GmmParams`].
    pub fn fit_with<R: Rng + ?Sized>(
        x: &[f64],
        d: usize,
        params: &GmmParams,
        rng: &mut R,
    ) -> Result<Self, FeatureError> {
        let n = check_rows(x, d, "GMM input")?;
        let GmmParams { k, starts, .. } = *params;
        if k == 0 || starts == 0 {
            return Err(FeatureError::Parameter(format!(
                "GMM needs k ≥ 1 and starts ≥ 1 (k = {k}, starts = {starts})"
            )));
        }
        if !(params.tol >= 0.0 && params.reg >= 0.0 && params.reg.is_finite()) {
            return Err(FeatureError::Parameter(format!(
                "GMM needs tol ≥ 0 and finite reg ≥ 0 (tol = {}, reg = {})",
                params.tol, params.reg
            )));
        }
        if n < k {
            return Err(FeatureError::TooFewDistinct { distinct: n, k });
        }
        let mut best: Option<Gmm> = None;
        let mut last_err = None;
        for _ in 0..starts {
            match run_em(x, d, params, rng) {
                Ok(g) => {
                    if best
                        .as_ref()
                        .is_none_or(|b| g.log_likelihood > b.log_likelihood)
                    {
                        best = Some(g);
                    }
                }
                // Too few distinct points fails every start the same way.
                Err(e @ FeatureError::TooFewDistinct { .. }) => return Err(e),
                Err(e) => last_err = Some(e),
            }
        }
        let mut g = best.ok_or_else(|| {
            last_err.unwrap_or_else(|| FeatureError::Numerical("no EM start succeeded".into()))
        })?;
        g.components.sort_by(|a, b| cmp_lex(&a.mean, &b.mean));
        Ok(g)
    }

    /// `ln(λ_k N_k(x))` per component.
    fn log_weighted(&self, x: &[f64]) -> Result<Vec<f64>, FeatureError> {
        check_point(x, self.dim)?;
        let mut z = vec![0.0; self.dim];
        Ok(self
            .components
            .iter()
            .map(|c| c.log_weighted(x, &mut z))
            .collect())
    }

    /// `ln p(x)` under the mixture.
    pub fn log_density(&self, x: &[f64]) -> Result<f64, FeatureError> {
        Ok(normalise_log(&mut self.log_weighted(x)?))
    }

    /// Posterior component probabilities `p(k | x)` (log-sum-exp normalised).
    pub fn responsibilities(&self, x: &[f64]) -> Result<Vec<f64>, FeatureError> {
        let mut lp = self.log_weighted(x)?;
        normalise_log(&mut lp);
        Ok(lp)
    }

    /// The MAP component of `x`: its discrete state for the Bayesian network.
    pub fn predict(&self, x: &[f64]) -> Result<usize, FeatureError> {
        check_point(x, self.dim)?;
        // A stack scratch for the gate's query path (low-D variables, ≤ 16 values); the
        // heap only for larger inputs.
        let mut stack = [0.0; 16];
        let mut heap = Vec::new();
        let z: &mut [f64] = if self.dim <= stack.len() {
            &mut stack[..self.dim]
        } else {
            heap.resize(self.dim, 0.0);
            &mut heap
        };
        let mut best = (0, f64::NEG_INFINITY);
        for (j, c) in self.components.iter().enumerate() {
            let v = c.log_weighted(x, z);
            if v > best.1 {
                best = (j, v);
            }
        }
        Ok(best.0)
    }

    /// Number of components.
    pub fn components(&self) -> usize {
        self.components.len()
    }

    /// Dimension of the data.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Mixing proportions λ_k, in canonical component order.
    pub fn weights(&self) -> Vec<f64> {
        self.components.iter().map(|c| c.weight).collect()
    }

    /// Mean of component `j` (`None` when out of range).
    pub fn mean(&self, j: usize) -> Option<&[f64]> {
        self.components.get(j).map(|c| c.mean.as_slice())
    }

    /// Covariance of component `j`, row-major `d × d` (regularisation included).
    pub fn covariance(&self, j: usize) -> Option<&[f64]> {
        self.components.get(j).map(|c| c.cov.as_slice())
    }

    /// Total training log-likelihood of the kept start.
    pub fn log_likelihood(&self) -> f64 {
        self.log_likelihood
    }

    /// Training log-likelihood after initialisation and after each EM iteration of the kept
    /// start (empty on a deserialised model).
    pub fn trace(&self) -> &[f64] {
        &self.trace
    }
}

fn cmp_lex(a: &[f64], b: &[f64]) -> std::cmp::Ordering {
    a.iter()
        .zip(b)
        .map(|(x, y)| x.total_cmp(y))
        .find(|o| o.is_ne())
        .unwrap_or(std::cmp::Ordering::Equal)
}

mod em;
mod file;

#[cfg(test)]
mod tests;
