//! C-SVM with a Gaussian RBF kernel K(x, y) = exp(−γ|x − y|²), trained by SMO
//! with the second-order working-set selection of Fan, Chen & Lin 2005
//! ("Working set selection using second order information for training SVM",
//! the WSS of LIBSVM). It is the wrapper classifier of HITON variable selection
//! (Aliferis et al. 2003), used in paper D, Section V-2 to prune the Markov
//! blanket by cross-validated classification rate.
//!
//! Dual: min ½ αᵀQα − 1ᵀα subject to 0 ≤ α ≤ C, yᵀα = 0, with Q_ij = y_i y_j K_ij.
//! Each SMO step moves one pair along the feasible direction
//! α_i += y_i λ, α_j −= y_j λ (which keeps yᵀα fixed); the pair is (i, j) with
//! i maximising −y_i ∇_i and j minimising the second-order gain −b²/a.

use crate::task::classify::error::{LearnerError, check_table, check_two_classes};
use crate::task::classify::folds::stratified_folds;
use crate::task::classify::kernel::sq_dist;
use crate::task::classify::standardise::Standardiser;
use serde::{Deserialize, Serialize};

#[cfg(test)]
mod tests;

/// Curvature floor τ for non-positive-definite pairs (Fan et al. 2005, Sec. 4).
const TAU: f64 = 1e-12;

/// Hyper-parameters and solver settings of [`Svm::fit`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SvmConfig {
    /// Box constraint C (> 0).
    pub c: f64,
    /// RBF width γ (> 0).
    pub gamma: f64,
    /// Stopping tolerance ε on the maximal KKT violation m(α) − M(α) (LIBSVM's 1e-3).
    pub tol: f64,
    /// Most SMO iterations.
    pub max_iter: usize,
    /// Largest n for which the full Gram matrix is precomputed (n² doubles);
    /// above it kernel rows are recomputed on demand.
    pub precompute_limit: usize,
}

impl Default for SvmConfig {
    fn default() -> Self {
        Self {
            c: 1.0,
            gamma: 1.0,
            tol: 1e-3,
            max_iter: 10_000_000,
            precompute_limit: 3000,
        }
    }
}

/// A trained RBF C-SVM.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Svm {
    /// Support vectors, row-major.
    support: Vec<f64>,
    dim: usize,
    /// α_i y_i for each support vector.
    coef: Vec<f64>,
    support_indices: Vec<usize>,
    /// −ρ: decision = Σ α_i y_i K(x_i, x) + bias.
    bias: f64,
    gamma: f64,
    iterations: usize,
    converged: bool,
}

/// Kernel rows, precomputed or on demand.
struct Kernel<'a> {
    x: &'a [Vec<f64>],
    gamma: f64,
    full: Option<Vec<f64>>,
}

impl Kernel<'_> {
    fn k(&self, a: usize, b: usize) -> f64 {
        (-self.gamma * sq_dist(&self.x[a], &self.x[b])).exp()
    }

    /// Row i of K, borrowed from the Gram matrix or computed into `buf`.
    fn row<'s>(&'s self, i: usize, buf: &'s mut [f64]) -> &'s [f64] {
        let n = self.x.len();
        match &self.full {
            Some(g) => &g[i * n..(i + 1) * n],
            None => {
                for (t, v) in buf.iter_mut().enumerate() {
                    *v = self.k(i, t);
                }
                buf
            }
        }
    }
}

impl Svm {
    /// Trains on rows `x` (finite, equal length) with labels `y` (both classes).
    /// Inputs are used as given; standardise them first (see [`Standardiser`]).
    pub fn fit(x: &[Vec<f64>], y: &[bool], config: &SvmConfig) -> Result<Self, LearnerError> {
        let d = check_table(x, y.len())?;
        check_two_classes(y, "SVM training labels")?;
        let (c, gamma) = (config.c, config.gamma);
        if !(c > 0.0 && c.is_finite() && gamma > 0.0 && gamma.is_finite() && config.tol > 0.0) {
            return Err(LearnerError::InvalidParameter(format!(
                "SVM needs C > 0, gamma > 0, tol > 0 (got C = {c}, gamma = {gamma}, tol = {})",
                config.tol
            )));
        }
        let n = x.len();
        let mut kernel = Kernel {
            x,
            gamma,
            full: None,
        };
        if n <= config.precompute_limit {
            let mut g = vec![0.0; n * n];
            for i in 0..n {
                g[i * n + i] = 1.0;
                for j in 0..i {
                    let v = kernel.k(i, j);
                    g[i * n + j] = v;
                    g[j * n + i] = v;
                }
            }
            kernel.full = Some(g);
        }
        let ys: Vec<f64> = y.iter().map(|&v| if v { 1.0 } else { -1.0 }).collect();
        let mut alpha = vec![0.0; n];
        // Gradient of the dual objective, Qα − 1, at α = 0.
        let mut grad = vec![-1.0; n];
        let (mut buf_i, mut buf_j) = (vec![0.0; n], vec![0.0; n]);
        let up = |a: f64, yt: f64| if yt > 0.0 { a < c } else { a > 0.0 };
        let low = |a: f64, yt: f64| if yt > 0.0 { a > 0.0 } else { a < c };
        let mut iterations = 0;
        let mut converged = false;
        while iterations < config.max_iter {
            // i: most violating index in I_up.
            let mut gmax = f64::NEG_INFINITY;
            let mut i = usize::MAX;
            for t in 0..n {
                if up(alpha[t], ys[t]) && -ys[t] * grad[t] >= gmax {
                    gmax = -ys[t] * grad[t];
                    i = t;
                }
            }
            if i == usize::MAX {
                converged = true;
                break;
            }
            let ki = kernel.row(i, &mut buf_i);
            // j: second-order choice in I_low; gmax2 = max_{I_low} y_t ∇_t.
            let mut gmax2 = f64::NEG_INFINITY;
            let mut best = f64::INFINITY;
            let mut j = usize::MAX;
            let mut j_curv = 1.0;
            for t in 0..n {
                if !low(alpha[t], ys[t]) {
                    continue;
                }
                let v = ys[t] * grad[t];
                gmax2 = gmax2.max(v);
                let b = gmax + v;
                if b > 0.0 {
                    // K_ii = K_tt = 1 for the RBF kernel.
                    let a = (2.0 - 2.0 * ki[t]).max(TAU);
                    let gain = -b * b / a;
                    if gain <= best {
                        best = gain;
                        j = t;
                        j_curv = a;
                    }
                }
            }
            if gmax + gmax2 < config.tol || j == usize::MAX {
                converged = true;
                break;
            }
            iterations += 1;
            // Step λ along α_i += y_i λ, α_j −= y_j λ: unconstrained optimum b/a, then the box.
            let b = gmax + ys[j] * grad[j];
            let cap_i = if ys[i] > 0.0 { c - alpha[i] } else { alpha[i] };
            let cap_j = if ys[j] > 0.0 { alpha[j] } else { c - alpha[j] };
            let lambda = (b / j_curv).min(cap_i).min(cap_j);
            alpha[i] = if lambda == cap_i {
                if ys[i] > 0.0 { c } else { 0.0 }
            } else {
                alpha[i] + ys[i] * lambda
            };
            alpha[j] = if lambda == cap_j {
                if ys[j] > 0.0 { 0.0 } else { c }
            } else {
                alpha[j] - ys[j] * lambda
            };
            // ∇_t += Q_ti Δα_i + Q_tj Δα_j = y_t λ (K_ti − K_tj).
            let kj = kernel.row(j, &mut buf_j);
            for t in 0..n {
                grad[t] += ys[t] * lambda * (ki[t] - kj[t]);
            }
        }
        let bias = -offset(&alpha, &ys, &grad, c);
        let support_indices: Vec<usize> = (0..n).filter(|&t| alpha[t] > 0.0).collect();
        Ok(Self {
            support: support_indices
                .iter()
                .flat_map(|&t| x[t].iter().copied())
                .collect(),
            dim: d,
            coef: support_indices.iter().map(|&t| alpha[t] * ys[t]).collect(),
            support_indices,
            bias,
            gamma,
            iterations,
            converged,
        })
    }

    /// Decision value Σ α_i y_i K(x_i, x) + b (positive → class `true`).
    /// Returns NaN when `x.len()` differs from the training dimension.
    pub fn decision(&self, x: &[f64]) -> f64 {
        if x.len() != self.dim {
            return f64::NAN;
        }
        self.support
            .chunks_exact(self.dim)
            .zip(&self.coef)
            .map(|(s, a)| a * (-self.gamma * sq_dist(s, x)).exp())
            .sum::<f64>()
            + self.bias
    }

    /// Predicted class: `decision(x) > 0` (NaN decisions predict `false`).
    pub fn predict(&self, x: &[f64]) -> bool {
        self.decision(x) > 0.0
    }

    /// Training-row indices of the support vectors (α_i > 0).
    pub fn support_indices(&self) -> &[usize] {
        &self.support_indices
    }

    /// α_i y_i for each support vector, aligned with [`Self::support_indices`].
    pub fn dual_coefficients(&self) -> &[f64] {
        &self.coef
    }

    /// Bias b = −ρ.
    pub fn bias(&self) -> f64 {
        self.bias
    }

    /// SMO iterations performed and whether the KKT tolerance was reached.
    pub fn solver_status(&self) -> (usize, bool) {
        (self.iterations, self.converged)
    }
}

/// ρ from the KKT conditions: the mean of y_t ∇_t over free α_t; without free
/// variables, the midpoint of the interval the bounded ones allow (as in LIBSVM).
fn offset(alpha: &[f64], ys: &[f64], grad: &[f64], c: f64) -> f64 {
    let (mut sum, mut nfree) = (0.0, 0usize);
    let (mut ub, mut lb) = (f64::INFINITY, f64::NEG_INFINITY);
    for t in 0..alpha.len() {
        let v = ys[t] * grad[t];
        let at_upper = alpha[t] >= c;
        let at_lower = alpha[t] <= 0.0;
        if !at_upper && !at_lower {
            sum += v;
            nfree += 1;
        } else if (at_upper && ys[t] > 0.0) || (at_lower && ys[t] < 0.0) {
            lb = lb.max(v);
        } else {
            ub = ub.min(v);
        }
    }
    if nfree > 0 {
        sum / nfree as f64
    } else {
        (ub + lb) / 2.0
    }
}

/// Stratified k-fold cross-validated accuracy of an RBF C-SVM with the given
/// C and γ: the HITON wrapper's performance metric (paper D, Section V-2).
/// Each training fold is standardised with its own statistics (applied to its
/// held-out fold), so γ refers to z-scored inputs. Returns the fraction of all
/// rows classified correctly when held out.
pub fn cross_validated_accuracy(
    x: &[Vec<f64>],
    y: &[bool],
    folds: usize,
    c: f64,
    gamma: f64,
    seed: u64,
) -> Result<f64, LearnerError> {
    check_table(x, y.len())?;
    check_two_classes(y, "SVM CV labels")?;
    if folds < 2 || folds > x.len() {
        return Err(LearnerError::InvalidParameter(format!(
            "{folds} folds for {} rows",
            x.len()
        )));
    }
    let config = SvmConfig {
        c,
        gamma,
        ..SvmConfig::default()
    };
    let fold = stratified_folds(y, folds, seed);
    let mut correct = 0usize;
    for k in 0..folds {
        let (tr, te): (Vec<usize>, Vec<usize>) = (0..x.len()).partition(|&i| fold[i] != k);
        let xs: Vec<Vec<f64>> = tr.iter().map(|&i| x[i].clone()).collect();
        let st = Standardiser::fit(&xs)?;
        let svm = Svm::fit(
            &st.transform(&xs)?,
            &tr.iter().map(|&i| y[i]).collect::<Vec<_>>(),
            &config,
        )?;
        let mut z = vec![0.0; x[0].len()];
        for &i in &te {
            st.transform_into(&x[i], &mut z)?;
            correct += usize::from(svm.predict(&z) == y[i]);
        }
    }
    Ok(correct as f64 / x.len() as f64)
}
