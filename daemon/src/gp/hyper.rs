use rand::{Rng, SeedableRng, rngs::SmallRng};

use super::regression::log_marginal_likelihood_with_gradient;
use super::{GpError, GpRegression, Minimizer, SquaredExponential};

/// Options of the hyperparameter search.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FitOptions {
    /// Number of starts: the first from a data-driven guess, the others random in the box.
    pub restarts: usize,
    /// BFGS iterations per start.
    pub max_iterations: usize,
    /// Seed of the random starts, so a fit is reproducible.
    pub seed: u64,
    /// Smallest noise standard deviation, relative to the RMS of the outputs; keeps the
    /// covariance well conditioned when points repeat.
    pub min_relative_noise: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            restarts: 8,
            max_iterations: 200,
            seed: 7,
            min_relative_noise: 1e-3,
        }
    }
}

/// Maximises the log marginal likelihood over σ_f, the length-scales and σ_n (paper B,
/// Section V-B: "hyperparameters … calculated by maximizing a Gaussian likelihood") with the
/// analytic gradient, from `options.restarts` starts, and returns the GP of the best start.
pub fn fit_hyperparameters(
    x: &[Vec<f64>],
    y: &[f64],
    options: &FitOptions,
) -> Result<GpRegression, GpError> {
    if x.is_empty() {
        return Err(GpError::Empty);
    }
    let d = x[0].len();
    if d == 0 {
        return Err(GpError::Shape("inputs have no features".into()));
    }
    let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64)
        .sqrt()
        .max(1e-12);
    let spans: Vec<f64> = (0..d)
        .map(|k| {
            let (lo, hi) = x
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v[k]), hi.max(v[k]))
                });
            if hi > lo { hi - lo } else { 1.0 }
        })
        .collect();
    // Box in log space: σ_f ∈ [1e-2, 1e2]·rms, l_d ∈ [1e-2, 1e2]·span_d, σ_n ∈ [min, 1]·rms.
    let mut lower = vec![(1e-2 * rms).ln()];
    let mut upper = vec![(1e2 * rms).ln()];
    for s in &spans {
        lower.push((1e-2 * s).ln());
        upper.push((1e2 * s).ln());
    }
    lower.push((options.min_relative_noise * rms).ln());
    upper.push(rms.ln());
    let minimizer = Minimizer {
        lower: lower.clone(),
        upper: upper.clone(),
        max_iterations: options.max_iterations,
        gradient_tolerance: 1e-7,
    };
    let objective = |p: &[f64]| {
        log_marginal_likelihood_with_gradient(&SquaredExponential::from_log_params(p), x, y)
            .ok()
            .map(|(lml, g)| (-lml, g.into_iter().map(|v| -v).collect()))
    };
    let mut guess = vec![rms.ln()];
    guess.extend(spans.iter().map(|s| (s / 3.0).ln()));
    guess.push((0.1 * rms).ln().max(lower[d + 1]));
    let mut rng = SmallRng::seed_from_u64(options.seed);
    let mut best: Option<(f64, Vec<f64>)> = None;
    for start in 0..options.restarts.max(1) {
        let x0: Vec<f64> = if start == 0 {
            guess.clone()
        } else {
            lower
                .iter()
                .zip(&upper)
                .map(|(lo, hi)| rng.random_range(*lo..*hi))
                .collect()
        };
        if let Some(r) = minimizer.minimize(&x0, objective)
            && best.as_ref().is_none_or(|(v, _)| r.value < *v)
        {
            best = Some((r.value, r.x));
        }
    }
    let (_, p) = best.ok_or(GpError::OptimisationFailed)?;
    GpRegression::fit(SquaredExponential::from_log_params(&p), x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_a_sensible_fit_and_beats_the_start() {
        let mut rng = SmallRng::seed_from_u64(3);
        let x: Vec<Vec<f64>> = (0..30).map(|i| vec![i as f64 / 29.0]).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| 5.0 + 2.0 * (6.0 * v[0]).sin() + 0.1 * (rng.random::<f64>() - 0.5) * 3.46)
            .collect();
        let gp = fit_hyperparameters(&x, &y, &FitOptions::default()).unwrap();
        let k = gp.kernel();
        assert!(
            k.noise_std > 0.02 && k.noise_std < 0.3,
            "noise {}",
            k.noise_std
        );
        assert!(
            k.length_scales[0] > 0.05 && k.length_scales[0] < 1.0,
            "l {}",
            k.length_scales[0]
        );
        let start = GpRegression::fit(
            SquaredExponential {
                signal_std: 5.0,
                length_scales: vec![1.0 / 3.0],
                noise_std: 0.5,
            },
            &x,
            &y,
        )
        .unwrap();
        assert!(gp.log_marginal_likelihood() > start.log_marginal_likelihood());
        // The optimum has zero gradient (interior point).
        let (_, g) = log_marginal_likelihood_with_gradient(k, &x, &y).unwrap();
        assert!(
            g.iter().all(|v| v.abs() < 1e-3),
            "gradient at optimum {g:?}"
        );
    }
}
