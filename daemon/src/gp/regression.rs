use faer::linalg::solvers::{DenseSolveCore, Solve};
use faer::{Mat, Side};

use super::{GpError, SquaredExponential};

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

/// A fitted zero-mean GP regressor (Rasmussen & Williams, Alg. 2.1), as in paper B Eq. 5–6.
#[derive(Debug, Clone)]
pub struct GpRegression {
    kernel: SquaredExponential,
    /// Training inputs, row-major n × D.
    x: Vec<f64>,
    y: Vec<f64>,
    /// Lower Cholesky factor of K + σ_n² I, dense row-major n × n. Kept dense and small so that
    /// prediction is a plain forward substitution with no dispatch or allocation.
    l: Vec<f64>,
    alpha: Vec<f64>,
    lml: f64,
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

impl GpRegression {
    /// Fits a GP with fixed hyperparameters to inputs `x` (each of the kernel's dimension) and
    /// outputs `y`.
    pub fn fit(kernel: SquaredExponential, x: &[Vec<f64>], y: &[f64]) -> Result<Self, GpError> {
        kernel.validate()?;
        check_data(x, y, kernel.dim())?;
        let n = x.len();
        let k = covariance(&kernel, x);
        let llt = k.llt(Side::Lower).map_err(
            |faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }| {
                GpError::NotPositiveDefinite { index }
            },
        )?;
        let lm = llt.L();
        let mut l = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..=i {
                l[i * n + j] = lm[(i, j)];
            }
        }
        let mut gp = Self {
            kernel,
            x: x.iter().flatten().copied().collect(),
            y: y.to_vec(),
            l,
            alpha: vec![0.0; n],
            lml: 0.0,
        };
        gp.update_alpha();
        Ok(gp)
    }

    /// Solves `L Lᵀ α = y` and the log marginal likelihood from the current factor.
    fn update_alpha(&mut self) {
        let n = self.y.len();
        let mut z = self.y.clone();
        forward_substitute(&self.l, n, &mut z);
        let data_fit: f64 = z.iter().map(|v| v * v).sum();
        backward_substitute_transposed(&self.l, n, &mut z);
        self.alpha = z;
        let log_det: f64 = (0..n).map(|i| self.l[i * n + i].ln()).sum();
        self.lml = -0.5 * data_fit - log_det - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln();
    }

    /// Appends one training point with an O(n²) update of the Cholesky factor, keeping the
    /// hyperparameters. Equals a full refit up to rounding.
    pub fn append(&mut self, x: &[f64], y: f64) -> Result<(), GpError> {
        let d = self.kernel.dim();
        if x.len() != d {
            return Err(GpError::Shape(format!(
                "input has {} features, expected {d}",
                x.len()
            )));
        }
        if !y.is_finite() || x.iter().any(|v| !v.is_finite()) {
            return Err(GpError::NotFinite { index: self.len() });
        }
        let n = self.len();
        let mut row: Vec<f64> = (0..n)
            .map(|i| self.kernel.k(&self.x[i * d..(i + 1) * d], x))
            .collect();
        forward_substitute(&self.l, n, &mut row);
        let kxx = self.kernel.k(x, x) + self.kernel.noise_std * self.kernel.noise_std;
        let pivot = kxx - row.iter().map(|v| v * v).sum::<f64>();
        if pivot <= 0.0 || !pivot.is_finite() {
            return Err(GpError::NotPositiveDefinite { index: n });
        }
        let m = n + 1;
        let mut l = vec![0.0; m * m];
        for i in 0..n {
            l[i * m..i * m + i + 1].copy_from_slice(&self.l[i * n..i * n + i + 1]);
        }
        l[n * m..n * m + n].copy_from_slice(&row);
        l[n * m + n] = pivot.sqrt();
        self.l = l;
        self.x.extend_from_slice(x);
        self.y.push(y);
        self.update_alpha();
        Ok(())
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
    pub fn kernel(&self) -> &SquaredExponential {
        &self.kernel
    }

    /// Log marginal likelihood of the training data.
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

    /// Training outputs.
    pub fn outputs(&self) -> &[f64] {
        &self.y
    }

    /// Scratch length [`Self::predict_into`] needs.
    pub fn scratch_len(&self) -> usize {
        self.len()
    }

    /// Predictive distribution at `x`, allocation-free: `scratch` must hold at least
    /// [`Self::scratch_len`] values.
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
        forward_substitute(&self.l, n, ks);
        let explained: f64 = ks.iter().map(|v| v * v).sum();
        let prior = self.kernel.signal_std * self.kernel.signal_std;
        let var_latent = (prior - explained).max(0.0);
        Prediction {
            mean,
            var_latent,
            var_observed: var_latent + self.kernel.noise_std * self.kernel.noise_std,
        }
    }

    /// Predictive distribution at `x` (allocates its scratch).
    pub fn predict(&self, x: &[f64]) -> Prediction {
        let mut scratch = vec![0.0; self.scratch_len()];
        self.predict_into(x, &mut scratch)
    }
}

/// Solves `L z = b` in place; `l` dense row-major lower triangular n × n.
fn forward_substitute(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..i * n + i];
        let s: f64 = row.iter().zip(&b[..i]).map(|(a, c)| a * c).sum();
        b[i] = (b[i] - s) / l[i * n + i];
    }
}

/// Solves `Lᵀ z = b` in place.
fn backward_substitute_transposed(l: &[f64], n: usize, b: &mut [f64]) {
    for i in (0..n).rev() {
        let mut s = 0.0;
        for (j, bj) in b.iter().enumerate().take(n).skip(i + 1) {
            s += l[j * n + i] * bj;
        }
        b[i] = (b[i] - s) / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
