use super::GpError;

/// A covariance function with additive white noise, as the GP core needs it.
///
/// `k` is the noise-free covariance; the noise variance σ_n² is added on the diagonal of the
/// training covariance and to the variance of a new observation.
pub trait Covariance: Clone + std::fmt::Debug + Send + Sync {
    /// Input dimension.
    fn dim(&self) -> usize;
    /// Noise-free covariance of f(a) and f(b).
    fn k(&self, a: &[f64], b: &[f64]) -> f64;
    /// Observation noise variance σ_n².
    fn noise_variance(&self) -> f64;
    /// Checks that the hyperparameters are usable (positive, finite).
    fn validate(&self) -> Result<(), GpError>;
}

/// Squared-exponential covariance with additive white noise (paper B, Eq. 6), with one
/// length-scale per input dimension so that features of different units (hand position in m,
/// grip force in N) can share one GP. With one input dimension it is exactly Eq. 6.
///
/// `k(x, x') = σ_f² exp(−½ Σ_d (x_d − x'_d)² / l_d²) + σ_n² δ(x, x')`
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SquaredExponential {
    /// Signal standard deviation σ_f.
    pub signal_std: f64,
    /// Length-scales l_d, one per input dimension.
    pub length_scales: Vec<f64>,
    /// Noise standard deviation σ_n.
    pub noise_std: f64,
}

impl SquaredExponential {
    /// Number of hyperparameters: σ_f, each l_d, σ_n.
    pub fn n_params(&self) -> usize {
        self.length_scales.len() + 2
    }

    /// Input dimension.
    pub fn dim(&self) -> usize {
        self.length_scales.len()
    }

    /// Checks that every hyperparameter is positive and finite.
    pub fn validate(&self) -> Result<(), GpError> {
        let check = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(GpError::BadHyperparameter { name, value })
            }
        };
        check("signal_std", self.signal_std)?;
        check("noise_std", self.noise_std)?;
        for &l in &self.length_scales {
            check("length_scale", l)?;
        }
        Ok(())
    }

    /// Hyperparameters in log space: `[ln σ_f, ln l_1 … ln l_D, ln σ_n]`.
    pub fn to_log_params(&self) -> Vec<f64> {
        let mut p = Vec::with_capacity(self.n_params());
        p.push(self.signal_std.ln());
        p.extend(self.length_scales.iter().map(|l| l.ln()));
        p.push(self.noise_std.ln());
        p
    }

    /// Inverse of [`Self::to_log_params`].
    pub fn from_log_params(p: &[f64]) -> Self {
        let d = p.len() - 2;
        Self {
            signal_std: p[0].exp(),
            length_scales: p[1..=d].iter().map(|v| v.exp()).collect(),
            noise_std: p[d + 1].exp(),
        }
    }

    /// Noise-free covariance `σ_f² exp(−½ Σ (a_d − b_d)²/l_d²)`.
    #[inline]
    pub fn k(&self, a: &[f64], b: &[f64]) -> f64 {
        Covariance::k(self, a, b)
    }
}

impl Covariance for SquaredExponential {
    fn dim(&self) -> usize {
        self.length_scales.len()
    }

    fn noise_variance(&self) -> f64 {
        self.noise_std * self.noise_std
    }

    fn validate(&self) -> Result<(), GpError> {
        SquaredExponential::validate(self)
    }

    #[inline]
    fn k(&self, a: &[f64], b: &[f64]) -> f64 {
        let mut r2 = 0.0;
        for ((x, y), l) in a.iter().zip(b).zip(&self.length_scales) {
            let d = (x - y) / l;
            r2 += d * d;
        }
        self.signal_std * self.signal_std * (-0.5 * r2).exp()
    }
}

/// Thin-plate covariance in 3-D (paper A, Section III-B, after Williams & Fitzgibbon):
///
/// `k(x_i, x_j) = 2|r|³ − 3R r² + R³`, `r = |x_i − x_j|`,
///
/// where R is the largest distance two points of the scene can have (paper A: R = √3·L for
/// a scene cube of side L). It is only conditionally positive definite, so a covariance
/// matrix built from it can be indefinite; [`crate::gp::GpRegression`] falls back to a
/// symmetric indefinite (Bunch–Kaufman LBLᵀ) factorisation when Cholesky fails.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ThinPlate {
    /// R, the largest possible distance between two inputs (same unit as the inputs).
    pub max_distance: f64,
    /// Noise variance σ_n² of the observations y.
    pub noise_variance: f64,
}

impl ThinPlate {
    /// Covariance at distance `r`.
    #[inline]
    pub fn at_distance(&self, r: f64) -> f64 {
        let big_r = self.max_distance;
        // paper A, Section III-B: 2|r|³ − 3Rr² + R³
        2.0 * r * r * r - 3.0 * big_r * r * r + big_r * big_r * big_r
    }

    /// Prior variance k(x, x) = R³.
    pub fn prior_variance(&self) -> f64 {
        self.max_distance.powi(3)
    }
}

impl Covariance for ThinPlate {
    fn dim(&self) -> usize {
        3
    }

    #[inline]
    fn k(&self, a: &[f64], b: &[f64]) -> f64 {
        let dx = a[0] - b[0];
        let dy = a[1] - b[1];
        let dz = a[2] - b[2];
        self.at_distance((dx * dx + dy * dy + dz * dz).sqrt())
    }

    fn noise_variance(&self) -> f64 {
        self.noise_variance
    }

    fn validate(&self) -> Result<(), GpError> {
        if !(self.max_distance.is_finite() && self.max_distance > 0.0) {
            return Err(GpError::BadHyperparameter {
                name: "max_distance",
                value: self.max_distance,
            });
        }
        if !(self.noise_variance.is_finite() && self.noise_variance >= 0.0) {
            return Err(GpError::BadHyperparameter {
                name: "noise_variance",
                value: self.noise_variance,
            });
        }
        Ok(())
    }
}
