use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, Side};

use super::{Covariance, GpError, SquaredExponential};

/// Predictive distribution at one input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Predictive mean.
    pub mean: f64,
    /// Variance of the latent function f(x*).
    pub var_latent: f64,
    /// Variance of a new observation y* = f(x*) + ε (latent + σ_n²).
    pub var_observed: f64,
}

impl Prediction {
    /// Standard deviation of a new observation.
    pub fn std_observed(&self) -> f64 {
        self.var_observed.sqrt()
    }

    /// `mean − k·σ` of a new observation: with k = 2 the lower bound that paper B takes as the
    /// stability boundary (Section V-B).
    pub fn lower(&self, k: f64) -> f64 {
        self.mean - k * self.std_observed()
    }

    /// `mean + k·σ` of a new observation.
    pub fn upper(&self, k: f64) -> f64 {
        self.mean + k * self.std_observed()
    }
}

/// A fitted zero-mean GP regressor (Rasmussen & Williams, Alg. 2.1), as in paper B Eq. 5–6
/// with the squared exponential kernel and paper A Section III-B with the thin-plate one.
///
/// The factor of K + σ_n² I is kept dense, column-major, with room to grow, so that new
/// points are appended by a block update of the factor (O(n²m) for m points) instead of a
/// refit, and prediction is a plain forward substitution with no dispatch or allocation.
#[derive(Debug, Clone)]
pub struct GpRegression<K: Covariance = SquaredExponential> {
    kernel: K,
    /// Training inputs, row-major n × D.
    x: Vec<f64>,
    y: Vec<f64>,
    factor: Factor,
    alpha: Vec<f64>,
    lml: f64,
}

/// How K + σ_n² I is factorised.
#[derive(Debug, Clone)]
enum Factor {
    /// Lower Cholesky factor, column-major with leading dimension `stride` ≥ n.
    Cholesky { l: Vec<f64>, stride: usize },
    /// Bunch–Kaufman LBLᵀ of an indefinite matrix (a thin-plate covariance can be one).
    Indefinite(Box<faer::linalg::solvers::Lblt<f64>>),
}

fn check_data(x: &[Vec<f64>], y: &[f64], dim: usize) -> Result<(), GpError> {
    if x.is_empty() {
        return Err(GpError::Empty);
    }
    if x.len() != y.len() {
        return Err(GpError::Shape(format!(
            "{} inputs but {} outputs",
            x.len(),
            y.len()
        )));
    }
    for (i, (xi, yi)) in x.iter().zip(y).enumerate() {
        if xi.len() != dim {
            return Err(GpError::Shape(format!(
                "input {i} has {} features, the kernel expects {dim}",
                xi.len()
            )));
        }
        if !yi.is_finite() || xi.iter().any(|v| !v.is_finite()) {
            return Err(GpError::NotFinite { index: i });
        }
    }
    Ok(())
}

fn covariance(kernel: &SquaredExponential, x: &[Vec<f64>]) -> Mat<f64> {
    let n = x.len();
    let s2 = kernel.noise_std * kernel.noise_std;
    Mat::from_fn(n, n, |i, j| {
        kernel.k(&x[i], &x[j]) + if i == j { s2 } else { 0.0 }
    })
}

/// Log marginal likelihood of `y` under `kernel` and its gradient with respect to the log
/// hyperparameters `[ln σ_f, ln l_1 … ln l_D, ln σ_n]`:
///
/// `log p(y|X) = −½ yᵀα − Σ ln L_ii − n/2 ln 2π`,
/// `∂/∂θ_j = ½ tr((ααᵀ − K⁻¹) ∂K/∂θ_j)` (Rasmussen & Williams, Eq. 5.8–5.9).
pub fn log_marginal_likelihood_with_gradient(
    kernel: &SquaredExponential,
    x: &[Vec<f64>],
    y: &[f64],
) -> Result<(f64, Vec<f64>), GpError> {
    kernel.validate()?;
    check_data(x, y, kernel.dim())?;
    let n = x.len();
    let k = covariance(kernel, x);
    let llt = k.llt(Side::Lower).map_err(
        |faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }| {
            GpError::NotPositiveDefinite { index }
        },
    )?;
    let yv = Mat::from_fn(n, 1, |i, _| y[i]);
    let alpha = llt.solve(&yv);
    let kinv = llt.inverse();
    let l = llt.L();
    let mut lml = -0.5 * (0..n).map(|i| y[i] * alpha[(i, 0)]).sum::<f64>();
    lml -= (0..n).map(|i| l[(i, i)].ln()).sum::<f64>();
    lml -= 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();

    let d = kernel.dim();
    let mut grad = vec![0.0; kernel.n_params()];
    let s2 = kernel.noise_std * kernel.noise_std;
    for i in 0..n {
        for j in 0..n {
            let a = alpha[(i, 0)] * alpha[(j, 0)] - kinv[(i, j)];
            let kf = kernel.k(&x[i], &x[j]);
            grad[0] += a * 2.0 * kf;
            for (dd, ls) in kernel.length_scales.iter().enumerate() {
                let diff = (x[i][dd] - x[j][dd]) / ls;
                grad[1 + dd] += a * kf * diff * diff;
            }
            if i == j {
                grad[d + 1] += a * 2.0 * s2;
            }
        }
    }
    for g in &mut grad {
        *g *= 0.5;
    }
    Ok((lml, grad))
}

impl<K: Covariance> GpRegression<K> {
    /// Fits a GP with fixed hyperparameters to inputs `x` (each of the kernel's dimension) and
    /// outputs `y`.
    pub fn fit(kernel: K, x: &[Vec<f64>], y: &[f64]) -> Result<Self, GpError> {
        Self::fit_with_capacity(kernel, x, y, x.len())
    }

    /// As [`Self::fit`], reserving room for `capacity` points so that appends up to that
    /// count never reallocate the factor.
    pub fn fit_with_capacity(
        kernel: K,
        x: &[Vec<f64>],
        y: &[f64],
        capacity: usize,
    ) -> Result<Self, GpError> {
        kernel.validate()?;
        check_data(x, y, kernel.dim())?;
        let mut gp = Self {
            kernel,
            x: x.iter().flatten().copied().collect(),
            y: y.to_vec(),
            factor: Factor::Cholesky {
                l: Vec::new(),
                stride: 0,
            },
            alpha: Vec::new(),
            lml: 0.0,
        };
        gp.refactor(capacity.max(x.len()));
        gp.update_alpha();
        Ok(gp)
    }

    /// Factorises K + σ_n² I from scratch: Cholesky, or LBLᵀ if the matrix is not
    /// numerically positive definite.
    fn refactor(&mut self, capacity: usize) {
        let n = self.len();
        let d = self.kernel.dim();
        let s2 = self.kernel.noise_variance();
        let k = Mat::from_fn(n, n, |i, j| {
            self.kernel
                .k(&self.x[i * d..(i + 1) * d], &self.x[j * d..(j + 1) * d])
                + if i == j { s2 } else { 0.0 }
        });
        self.factor = match k.llt(Side::Lower) {
            Ok(llt) => {
                let lm = llt.L();
                let stride = capacity.max(n);
                let mut l = vec![0.0; stride * stride];
                for j in 0..n {
                    for i in j..n {
                        l[i + j * stride] = lm[(i, j)];
                    }
                }
                Factor::Cholesky { l, stride }
            }
            Err(_) => Factor::Indefinite(Box::new(k.lblt(Side::Lower))),
        };
    }

    /// Solves for α = (K + σ_n² I)⁻¹ y and the log marginal likelihood from the factor.
    fn update_alpha(&mut self) {
        let n = self.y.len();
        match &self.factor {
            Factor::Cholesky { l, stride } => {
                let mut z = self.y.clone();
                forward_substitute(l, *stride, n, &mut z);
                let data_fit: f64 = z.iter().map(|v| v * v).sum();
                backward_substitute_transposed(l, *stride, n, &mut z);
                self.alpha = z;
                let log_det: f64 = (0..n).map(|i| l[i + i * stride].ln()).sum();
                self.lml =
                    -0.5 * data_fit - log_det - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
            }
            Factor::Indefinite(lblt) => {
                let yv = Mat::from_fn(n, 1, |i, _| self.y[i]);
                let a = lblt.solve(&yv);
                self.alpha = (0..n).map(|i| a[(i, 0)]).collect();
                // No Gaussian likelihood exists for an indefinite covariance.
                self.lml = f64::NAN;
            }
        }
    }

    /// Whether the covariance matrix was indefinite, so the LBLᵀ fallback is in use: the
    /// mean is still exact, variances are clamped at zero, the likelihood is NaN and appends
    /// refactorise in O(n³).
    pub fn is_indefinite(&self) -> bool {
        matches!(self.factor, Factor::Indefinite(_))
    }

    /// Appends one training point, keeping the hyperparameters (see [`Self::append_batch`]).
    pub fn append(&mut self, x: &[f64], y: f64) -> Result<(), GpError> {
        self.append_batch(&[x.to_vec()], &[y])
    }

    /// Appends training points with a block update of the Cholesky factor, O(n²m) for m new
    /// points, keeping the hyperparameters: with L₁₁ the old factor, L₂₁ = K₂₁ L₁₁⁻ᵀ and
    /// L₂₂ = chol(K₂₂ + σ_n² I − L₂₁ L₂₁ᵀ). Equals a full refit up to rounding. If the
    /// update meets a non-positive pivot (or the indefinite fallback is already in use) the
    /// whole matrix is refactorised instead.
    pub fn append_batch(&mut self, x: &[Vec<f64>], y: &[f64]) -> Result<(), GpError> {
        let d = self.kernel.dim();
        if x.is_empty() && y.is_empty() {
            return Ok(());
        }
        if x.len() != y.len() {
            return Err(GpError::Shape(format!(
                "{} inputs but {} outputs",
                x.len(),
                y.len()
            )));
        }
        for (i, (xi, yi)) in x.iter().zip(y).enumerate() {
            if xi.len() != d {
                return Err(GpError::Shape(format!(
                    "input has {} features, expected {d}",
                    xi.len()
                )));
            }
            if !yi.is_finite() || xi.iter().any(|v| !v.is_finite()) {
                return Err(GpError::NotFinite {
                    index: self.len() + i,
                });
            }
        }
        let n = self.len();
        let m = x.len();
        self.x.extend(x.iter().flatten());
        self.y.extend_from_slice(y);
        if !self.block_update(n, m) {
            let cap = self.capacity().max(n + m);
            self.refactor(cap);
        }
        self.update_alpha();
        Ok(())
    }

    /// Room in the factor before it must grow.
    pub fn capacity(&self) -> usize {
        match &self.factor {
            Factor::Cholesky { stride, .. } => *stride,
            Factor::Indefinite(_) => self.len(),
        }
    }

    /// The block Cholesky update for the last `m` of `n + m` points; false if it cannot be
    /// done (indefinite fallback in use, or a non-positive pivot).
    fn block_update(&mut self, n: usize, m: usize) -> bool {
        let d = self.kernel.dim();
        let s2 = self.kernel.noise_variance();
        let Factor::Cholesky { l, stride } = &mut self.factor else {
            return false;
        };
        if n + m > *stride {
            // Grow geometrically so that a run of appends costs amortised O(n²) copying.
            let new_stride = (*stride * 3 / 2).max(n + m);
            let mut grown = vec![0.0; new_stride * new_stride];
            for j in 0..n {
                grown[j * new_stride..j * new_stride + n]
                    .copy_from_slice(&l[j * *stride..j * *stride + n]);
            }
            *l = grown;
            *stride = new_stride;
        }
        let st = *stride;
        let xs = &self.x;
        let point = |i: usize| &xs[i * d..(i + 1) * d];
        // B = K(old, new), n × m, then L₁₁ B' = B.
        let mut b = Mat::from_fn(n, m, |i, j| self.kernel.k(point(i), point(n + j)));
        if n > 0 {
            let l11 = faer::MatRef::from_column_major_slice_with_stride(&l[..], n, n, st);
            faer::linalg::triangular_solve::solve_lower_triangular_in_place(
                l11,
                b.as_mut(),
                faer::Par::Seq,
            );
        }
        // Schur complement S = K₂₂ + σ² I − B'ᵀ B'.
        let mut schur = Mat::from_fn(m, m, |i, j| {
            self.kernel.k(point(n + i), point(n + j)) + if i == j { s2 } else { 0.0 }
        });
        if n > 0 {
            faer::linalg::matmul::matmul(
                schur.as_mut(),
                faer::Accum::Add,
                b.transpose(),
                b.as_ref(),
                -1.0,
                faer::Par::Seq,
            );
        }
        let Ok(llt) = schur.llt(Side::Lower) else {
            return false;
        };
        let l22 = llt.L();
        for r in 0..m {
            for c in 0..n {
                l[n + r + c * st] = b[(c, r)];
            }
            for c in 0..=r {
                l[n + r + (n + c) * st] = l22[(r, c)];
            }
        }
        true
    }

    /// Number of training points.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// Whether there are no training points (never true for a fitted GP).
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// The kernel and its hyperparameters.
    pub fn kernel(&self) -> &K {
        &self.kernel
    }

    /// Log marginal likelihood of the training data (NaN with the indefinite fallback).
    pub fn log_marginal_likelihood(&self) -> f64 {
        self.lml
    }

    /// Training inputs, one vector per point.
    pub fn inputs(&self) -> Vec<Vec<f64>> {
        self.x
            .chunks(self.kernel.dim())
            .map(<[f64]>::to_vec)
            .collect()
    }

    /// Training inputs, row-major n × D.
    pub fn inputs_flat(&self) -> &[f64] {
        &self.x
    }

    /// Training outputs.
    pub fn outputs(&self) -> &[f64] {
        &self.y
    }

    /// The weights α = (K + σ_n² I)⁻¹ y: the mean at x is Σ α_i k(x_i, x).
    pub fn alpha(&self) -> &[f64] {
        &self.alpha
    }

    /// Scratch length [`Self::predict_into`] needs.
    pub fn scratch_len(&self) -> usize {
        self.len()
    }

    /// Predictive distribution at `x`, allocation-free with the Cholesky factor: `scratch`
    /// must hold at least [`Self::scratch_len`] values. (The indefinite fallback allocates.)
    #[track_caller]
    pub fn predict_into(&self, x: &[f64], scratch: &mut [f64]) -> Prediction {
        let n = self.len();
        let d = self.kernel.dim();
        assert_eq!(x.len(), d, "input dimension");
        let ks = &mut scratch[..n];
        let mut mean = 0.0;
        for (i, (k, a)) in ks.iter_mut().zip(&self.alpha).enumerate() {
            *k = self.kernel.k(&self.x[i * d..(i + 1) * d], x);
            mean += *k * a;
        }
        let explained = match &self.factor {
            Factor::Cholesky { l, stride } => {
                forward_substitute(l, *stride, n, ks);
                ks.iter().map(|v| v * v).sum::<f64>()
            }
            Factor::Indefinite(lblt) => {
                let kv = Mat::from_fn(n, 1, |i, _| ks[i]);
                let w = lblt.solve(&kv);
                (0..n).map(|i| ks[i] * w[(i, 0)]).sum::<f64>()
            }
        };
        let prior = self.kernel.k(x, x);
        let var_latent = (prior - explained).max(0.0);
        Prediction {
            mean,
            var_latent,
            var_observed: var_latent + self.kernel.noise_variance(),
        }
    }

    /// Predictive distribution at `x` (allocates its scratch).
    pub fn predict(&self, x: &[f64]) -> Prediction {
        let mut scratch = vec![0.0; self.scratch_len()];
        self.predict_into(x, &mut scratch)
    }

    /// Latent variances at many inputs at once: one blocked triangular solve for all of
    /// them, much faster than one [`Self::predict_into`] per input when there are many.
    pub fn latent_variances(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        let n = self.len();
        let d = self.kernel.dim();
        let point = |i: usize| &self.x[i * d..(i + 1) * d];
        let mut ks = Mat::from_fn(n, xs.len(), |i, j| self.kernel.k(point(i), &xs[j]));
        let explained: Vec<f64> = match &self.factor {
            Factor::Cholesky { l, stride } => {
                let l11 = faer::MatRef::from_column_major_slice_with_stride(&l[..], n, n, *stride);
                faer::linalg::triangular_solve::solve_lower_triangular_in_place(
                    l11,
                    ks.as_mut(),
                    faer::Par::Seq,
                );
                (0..xs.len())
                    .map(|j| ks.col(j).iter().map(|v| v * v).sum())
                    .collect()
            }
            Factor::Indefinite(lblt) => {
                let w = lblt.solve(&ks);
                (0..xs.len())
                    .map(|j| (0..n).map(|i| ks[(i, j)] * w[(i, j)]).sum())
                    .collect()
            }
        };
        xs.iter()
            .zip(explained)
            .map(|(x, e)| (self.kernel.k(x, x) - e).max(0.0))
            .collect()
    }
}

/// Solves `L z = b` in place; `l` dense column-major lower triangular n × n, leading
/// dimension `stride`. Column-oriented so the inner loop runs over contiguous memory.
fn forward_substitute(l: &[f64], stride: usize, n: usize, b: &mut [f64]) {
    for j in 0..n {
        let col = &l[j * stride..j * stride + n];
        let bj = b[j] / col[j];
        b[j] = bj;
        for (bi, lij) in b[j + 1..n].iter_mut().zip(&col[j + 1..]) {
            *bi -= bj * lij;
        }
    }
}

/// Solves `Lᵀ z = b` in place (column i of L is row i of Lᵀ: contiguous dot products).
fn backward_substitute_transposed(l: &[f64], stride: usize, n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let col = &l[i * stride..i * stride + n];
        let s: f64 = col[i + 1..]
            .iter()
            .zip(&b[i + 1..n])
            .map(|(a, c)| a * c)
            .sum();
        b[i] = (b[i] - s) / col[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::ThinPlate;

    fn kernel(sf: f64, l: f64, sn: f64) -> SquaredExponential {
        SquaredExponential {
            signal_std: sf,
            length_scales: vec![l],
            noise_std: sn,
        }
    }

    fn data() -> (Vec<Vec<f64>>, Vec<f64>) {
        let x: Vec<Vec<f64>> = (0..8).map(|i| vec![i as f64 * 0.4]).collect();
        let y = x.iter().map(|v| (v[0] * 1.3).sin() * 2.0).collect();
        (x, y)
    }

    #[test]
    fn posterior_interpolates_training_points_with_small_noise() {
        let (x, y) = data();
        let gp = GpRegression::fit(kernel(2.0, 0.7, 1e-4), &x, &y).unwrap();
        for (xi, yi) in x.iter().zip(&y) {
            let p = gp.predict(xi);
            assert!((p.mean - yi).abs() < 1e-5, "mean {} vs {}", p.mean, yi);
            assert!(p.var_latent < 1e-6, "latent variance {}", p.var_latent);
        }
    }

    #[test]
    fn far_from_data_returns_the_prior() {
        let (x, y) = data();
        let gp = GpRegression::fit(kernel(2.0, 0.7, 0.1), &x, &y).unwrap();
        let p = gp.predict(&[1e3]);
        assert!(p.mean.abs() < 1e-12);
        assert!((p.var_latent - 4.0).abs() < 1e-12);
        assert!((p.var_observed - 4.01).abs() < 1e-12);
    }

    #[test]
    fn lml_matches_a_hand_computed_value() {
        // Two points: K = [[a, b], [b, a]] with a = σ_f² + σ_n², b = σ_f² e^{-1/2 (Δ/l)²}.
        let k = kernel(1.5, 0.8, 0.3);
        let x = vec![vec![0.0], vec![0.5]];
        let y = [1.0, -0.5];
        let a: f64 = 1.5f64.powi(2) + 0.09;
        let b: f64 = 1.5f64.powi(2) * (-0.5f64 * (0.5f64 / 0.8).powi(2)).exp();
        let det = a * a - b * b;
        let quad = (a * y[0] * y[0] - 2.0 * b * y[0] * y[1] + a * y[1] * y[1]) / det;
        let expected = -0.5 * quad - 0.5 * det.ln() - (2.0 * std::f64::consts::PI).ln();
        let gp = GpRegression::fit(k.clone(), &x, &y).unwrap();
        assert!((gp.log_marginal_likelihood() - expected).abs() < 1e-12);
        let (lml, _) = log_marginal_likelihood_with_gradient(&k, &x, &y).unwrap();
        assert!((lml - expected).abs() < 1e-12);
    }

    #[test]
    fn gradient_matches_central_differences() {
        let x: Vec<Vec<f64>> = (0..7)
            .map(|i| vec![i as f64 * 0.3, (i * i) as f64 * 0.05])
            .collect();
        let y: Vec<f64> = x.iter().map(|v| v[0].cos() + 0.3 * v[1]).collect();
        let k = SquaredExponential {
            signal_std: 1.2,
            length_scales: vec![0.6, 0.9],
            noise_std: 0.2,
        };
        let (_, grad) = log_marginal_likelihood_with_gradient(&k, &x, &y).unwrap();
        let p = k.to_log_params();
        for j in 0..p.len() {
            let h = 1e-6;
            let mut pp = p.clone();
            pp[j] += h;
            let up = log_marginal_likelihood_with_gradient(
                &SquaredExponential::from_log_params(&pp),
                &x,
                &y,
            )
            .unwrap()
            .0;
            pp[j] -= 2.0 * h;
            let dn = log_marginal_likelihood_with_gradient(
                &SquaredExponential::from_log_params(&pp),
                &x,
                &y,
            )
            .unwrap()
            .0;
            let fd = (up - dn) / (2.0 * h);
            assert!(
                (fd - grad[j]).abs() < 1e-6 * (1.0 + fd.abs()),
                "param {j}: fd {fd} vs {}",
                grad[j]
            );
        }
    }

    #[test]
    fn append_equals_full_refit() {
        let (x, y) = data();
        let k = kernel(2.0, 0.7, 0.05);
        let mut gp = GpRegression::fit(k.clone(), &x[..5], &y[..5]).unwrap();
        for i in 5..8 {
            gp.append(&x[i], y[i]).unwrap();
        }
        let full = GpRegression::fit(k, &x, &y).unwrap();
        assert!((gp.log_marginal_likelihood() - full.log_marginal_likelihood()).abs() < 1e-9);
        for t in [0.1, 1.0, 2.5, 3.3] {
            let (a, b) = (gp.predict(&[t]), full.predict(&[t]));
            assert!((a.mean - b.mean).abs() < 1e-9 && (a.var_latent - b.var_latent).abs() < 1e-9);
        }
    }

    #[test]
    fn rejects_bad_input() {
        let k = kernel(1.0, 1.0, 0.1);
        assert_eq!(
            GpRegression::fit(k.clone(), &[], &[]).unwrap_err(),
            GpError::Empty
        );
        assert!(matches!(
            GpRegression::fit(k.clone(), &[vec![f64::NAN]], &[1.0]),
            Err(GpError::NotFinite { index: 0 })
        ));
        assert!(matches!(
            GpRegression::fit(k.clone(), &[vec![1.0, 2.0]], &[1.0]),
            Err(GpError::Shape(_))
        ));
        let bad = kernel(-1.0, 1.0, 0.1);
        assert!(matches!(
            GpRegression::fit(bad, &[vec![1.0]], &[1.0]),
            Err(GpError::BadHyperparameter { .. })
        ));
    }

    fn thin_plate_data(n: usize) -> (Vec<Vec<f64>>, Vec<f64>) {
        // Points on and around a sphere of radius 5 (cm), with implicit-surface targets.
        let x: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                let t = i as f64 * 2.399_963;
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let r = (1.0 - z * z).sqrt();
                let scale = [5.0, 7.0, 3.0][i % 3];
                vec![scale * r * t.cos(), scale * r * t.sin(), scale * z]
            })
            .collect();
        let y = (0..n).map(|i| [0.0, 1.0, -1.0][i % 3]).collect();
        (x, y)
    }

    #[test]
    fn block_append_equals_full_refit_with_the_thin_plate_kernel() {
        let (x, y) = thin_plate_data(60);
        let k = ThinPlate {
            max_distance: 30.0,
            noise_variance: 0.1,
        };
        let mut gp = GpRegression::fit_with_capacity(k, &x[..20], &y[..20], 25).unwrap();
        gp.append_batch(&x[20..45], &y[20..45]).unwrap(); // grows past the capacity
        gp.append(&x[45], y[45]).unwrap();
        gp.append_batch(&x[46..], &y[46..]).unwrap();
        let full = GpRegression::fit(k, &x, &y).unwrap();
        assert!(!full.is_indefinite());
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
        assert!(rel(gp.log_marginal_likelihood(), full.log_marginal_likelihood()) < 1e-9);
        let probes = [[0.5, 1.0, -2.0], [6.0, 0.0, 0.0], [-3.0, 4.0, 2.0]];
        let ps: Vec<Vec<f64>> = probes.iter().map(|p| p.to_vec()).collect();
        let batch = full.latent_variances(&ps);
        for (p, vb) in ps.iter().zip(batch) {
            let (a, b) = (gp.predict(p), full.predict(p));
            assert!(rel(a.mean, b.mean) < 1e-9, "{} vs {}", a.mean, b.mean);
            assert!(rel(a.var_latent, b.var_latent) < 1e-9);
            assert!(rel(vb, b.var_latent) < 1e-9);
            assert!(b.var_latent >= 0.0);
        }
    }

    #[test]
    fn thin_plate_posterior_matches_a_dense_direct_solve() {
        let (x, y) = thin_plate_data(12);
        let k = ThinPlate {
            max_distance: 20.0,
            noise_variance: 0.1,
        };
        let gp = GpRegression::fit(k, &x, &y).unwrap();
        // Dense solve by Gaussian elimination, independent of the Cholesky path.
        let n = x.len();
        let a: Vec<Vec<f64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| Covariance::k(&k, &x[i], &x[j]) + if i == j { 0.1 } else { 0.0 })
                    .collect()
            })
            .collect();
        let solve = |rhs: &[f64]| -> Vec<f64> {
            let mut m: Vec<Vec<f64>> = a.clone();
            let mut b = rhs.to_vec();
            for c in 0..n {
                let p = (c..n)
                    .max_by(|&i, &j| m[i][c].abs().total_cmp(&m[j][c].abs()))
                    .unwrap();
                m.swap(c, p);
                b.swap(c, p);
                let pivot = m[c].clone();
                for r in c + 1..n {
                    let f = m[r][c] / pivot[c];
                    for (x, p) in m[r][c..].iter_mut().zip(&pivot[c..]) {
                        *x -= f * p;
                    }
                    b[r] -= f * b[c];
                }
            }
            let mut z = vec![0.0; n];
            for r in (0..n).rev() {
                let s: f64 = (r + 1..n).map(|cc| m[r][cc] * z[cc]).sum();
                z[r] = (b[r] - s) / m[r][r];
            }
            z
        };
        let p = [1.0, -2.0, 0.5];
        let ks: Vec<f64> = x.iter().map(|xi| Covariance::k(&k, xi, &p)).collect();
        let alpha = solve(&y);
        let w = solve(&ks);
        let mean: f64 = ks.iter().zip(&alpha).map(|(a, b)| a * b).sum();
        let var = k.prior_variance() - ks.iter().zip(&w).map(|(a, b)| a * b).sum::<f64>();
        let pred = gp.predict(&p);
        assert!((pred.mean - mean).abs() < 1e-9 * mean.abs().max(1.0));
        assert!((pred.var_latent - var).abs() < 1e-7 * k.prior_variance());
    }

    #[test]
    fn an_indefinite_thin_plate_covariance_falls_back_to_lblt() {
        // Without noise, points spread over a range comparable to R make the thin-plate
        // matrix indefinite; the fit must still interpolate the data.
        let (x, y) = thin_plate_data(40);
        let k = ThinPlate {
            max_distance: 8.0,
            noise_variance: 0.0,
        };
        let gp = GpRegression::fit(k, &x, &y).unwrap();
        assert!(gp.is_indefinite(), "expected the fallback to be exercised");
        assert!(gp.log_marginal_likelihood().is_nan());
        for (xi, yi) in x.iter().zip(&y) {
            let p = gp.predict(xi);
            assert!((p.mean - yi).abs() < 1e-6, "{} vs {yi}", p.mean);
            assert!(p.var_latent >= 0.0);
        }
        let mut grown = gp.clone();
        grown.append(&[0.0, 0.0, 0.0], -1.0).unwrap();
        assert!((grown.predict(&[0.0, 0.0, 0.0]).mean + 1.0).abs() < 1e-6);
    }
}
