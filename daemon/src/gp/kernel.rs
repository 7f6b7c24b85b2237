use super::GpError;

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
        let mut r2 = 0.0;
        for ((x, y), l) in a.iter().zip(b).zip(&self.length_scales) {
            let d = (x - y) / l;
            r2 += d * d;
        }
        self.signal_std * self.signal_std * (-0.5 * r2).exp()
    }
}
