//! Damped Newton (IRLS) for ridge-penalised logistic regression on a feature
//! matrix Φ: minimise J(α, b) = Σ_i [softplus(f_i) − y_i f_i] + η|α|², f = Φα + b.
//! This is paper D, Eq. 2 after the Nyström whitening of `nystrom.rs`.

use crate::task::classify::error::LearnerError;
use crate::task::classify::simd_state::clear_upper_state;
use faer::linalg::matmul::triangular::{BlockStructure, matmul as tri_matmul};
use faer::prelude::Solve;
use faer::{Accum, Mat, MatRef, Par, Side};

/// Armijo sufficient-decrease constant of the backtracking line search.
const ARMIJO: f64 = 1e-4;
/// Step halvings before a direction is declared useless (numerical floor reached).
const MAX_HALVINGS: usize = 40;
/// Ridge on the unpenalised bias entry of the Hessian, only to keep the Cholesky
/// factorisation defined if every probability saturates.
const BIAS_RIDGE: f64 = 1e-10;

/// Stopping rules of the Newton iteration.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NewtonOptions {
    /// Most Newton steps.
    pub max_iter: usize,
    /// Stop when the relative objective decrease of a step falls below this.
    pub tol: f64,
}

/// Solution and trace of one Newton run.
#[derive(Debug, Clone)]
pub(crate) struct NewtonFit {
    pub alpha: Vec<f64>,
    pub bias: f64,
    /// J after initialisation and after every accepted step.
    pub history: Vec<f64>,
    pub converged: bool,
}

/// Numerically stable log(1 + eᶠ).
#[inline]
pub(crate) fn softplus(f: f64) -> f64 {
    f.max(0.0) + (-f.abs()).exp().ln_1p()
}

/// Logistic sigmoid σ(f) = 1 / (1 + e⁻ᶠ).
#[inline]
pub(crate) fn sigmoid(f: f64) -> f64 {
    if f >= 0.0 {
        1.0 / (1.0 + (-f).exp())
    } else {
        let e = f.exp();
        e / (1.0 + e)
    }
}

/// Decision values f = Φα + b.
pub(crate) fn decision_values(phi: MatRef<'_, f64>, alpha: &[f64], bias: f64) -> Vec<f64> {
    let mut f = vec![bias; phi.nrows()];
    for (k, &a) in alpha.iter().enumerate() {
        if a != 0.0 {
            for (fi, p) in f.iter_mut().zip(phi.col(k).iter()) {
                *fi += a * p;
            }
        }
    }
    f
}

fn objective(f: &[f64], y: &[f64], alpha: &[f64], eta: f64) -> f64 {
    let nll: f64 = f
        .iter()
        .zip(y)
        .map(|(&fi, &yi)| softplus(fi) - yi * fi)
        .sum();
    nll + eta * alpha.iter().map(|a| a * a).sum::<f64>()
}

/// Runs Newton from `start` (or α = 0, b = logit of the class prior).
/// `y` holds 0/1 targets; `eta` > 0.
pub(crate) fn newton(
    phi: MatRef<'_, f64>,
    y: &[f64],
    eta: f64,
    start: Option<(&[f64], f64)>,
    opts: NewtonOptions,
) -> Result<NewtonFit, LearnerError> {
    let (n, r) = (phi.nrows(), phi.ncols());
    let (mut alpha, mut bias) = match start {
        Some((a, b)) => (a.to_vec(), b),
        None => {
            let prior = (y.iter().sum::<f64>() / n as f64).clamp(1e-9, 1.0 - 1e-9);
            (vec![0.0; r], (prior / (1.0 - prior)).ln())
        }
    };
    let mut f = decision_values(phi, &alpha, bias);
    let mut j = objective(&f, y, &alpha, eta);
    let mut history = vec![j];
    let mut converged = false;
    let mut b = Mat::<f64>::zeros(n, r + 1);
    let mut h = Mat::<f64>::zeros(r + 1, r + 1);
    let mut f_new = vec![0.0; n];
    let mut alpha_new = vec![0.0; r];
    for _ in 0..opts.max_iter {
        // Gradient and the IRLS weights s_i = p_i (1 − p_i).
        let mut resid = vec![0.0; n];
        let mut sq = vec![0.0; n];
        let mut g = vec![0.0; r + 1];
        for i in 0..n {
            let p = sigmoid(f[i]);
            resid[i] = p - y[i];
            sq[i] = (p * (1.0 - p)).sqrt();
        }
        // Column by column: faer matrices are column-major.
        for k in 0..r {
            for (i, (dst, src)) in b.col_mut(k).iter_mut().zip(phi.col(k).iter()).enumerate() {
                *dst = sq[i] * src;
            }
        }
        for (dst, s) in b.col_mut(r).iter_mut().zip(&sq) {
            *dst = *s;
        }
        for k in 0..r {
            let col = phi.col(k);
            g[k] = col.iter().zip(&resid).map(|(p, e)| p * e).sum::<f64>() + 2.0 * eta * alpha[k];
        }
        g[r] = resid.iter().sum();
        // Lower triangle of H = Bᵀ B + diag(2η, …, 2η, ridge).
        tri_matmul(
            &mut h,
            BlockStructure::TriangularLower,
            Accum::Replace,
            b.transpose(),
            BlockStructure::Rectangular,
            &b,
            BlockStructure::Rectangular,
            1.0,
            Par::Seq,
        );
        for k in 0..r {
            h[(k, k)] += 2.0 * eta;
        }
        h[(r, r)] += BIAS_RIDGE;
        let llt = h.llt(Side::Lower).map_err(|e| {
            LearnerError::Numerical(format!("Newton Hessian not positive definite: {e:?}"))
        })?;
        let mut step = Mat::from_fn(r + 1, 1, |k, _| -g[k]);
        llt.solve_in_place(&mut step);
        // The line search below evaluates n exponentials per trial step.
        clear_upper_state();
        let slope: f64 = (0..=r).map(|k| g[k] * step[(k, 0)]).sum();
        if slope >= 0.0 || !slope.is_finite() {
            // Only possible through rounding at the optimum: nothing left to gain.
            converged = true;
            break;
        }
        // Change of f along the direction, computed once for the whole line search.
        let dalpha: Vec<f64> = (0..r).map(|k| step[(k, 0)]).collect();
        let df = decision_values(phi, &dalpha, step[(r, 0)]);
        let mut t = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_HALVINGS {
            for i in 0..n {
                f_new[i] = f[i] + t * df[i];
            }
            for k in 0..r {
                alpha_new[k] = alpha[k] + t * dalpha[k];
            }
            let jn = objective(&f_new, y, &alpha_new, eta);
            if jn <= j + ARMIJO * t * slope {
                accepted = Some(jn);
                break;
            }
            t *= 0.5;
        }
        let Some(jn) = accepted else {
            converged = true;
            break;
        };
        std::mem::swap(&mut f, &mut f_new);
        std::mem::swap(&mut alpha, &mut alpha_new);
        bias += t * step[(r, 0)];
        let rel = (j - jn) / jn.max(f64::MIN_POSITIVE);
        j = jn;
        history.push(j);
        if rel < opts.tol {
            converged = true;
            break;
        }
    }
    Ok(NewtonFit {
        alpha,
        bias,
        history,
        converged,
    })
}
