//! f_slip / τ_slip from the force or torque profile of a training action: the peak of the
//! static-friction phase just before the drop to kinetic friction (paper B, Fig. 3 and 7).

/// Options of [`extract_peak`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakOptions {
    /// Width of the centred moving average that suppresses sensor noise, samples.
    pub smoothing: usize,
    /// A drop must reach at least this fraction of the peak …
    pub min_drop_fraction: f64,
    /// … and at least this many noise standard deviations.
    pub min_drop_sigmas: f64,
    /// The drop must happen within this many samples after the peak.
    pub drop_window: usize,
    /// Samples of the rise before the peak fitted by a line whose end is the estimate; a
    /// regression over many samples cancels sensor noise that a plain maximum would pick up.
    pub fit_window: usize,
}

impl Default for PeakOptions {
    fn default() -> Self {
        // 7 samples ≈ 11 ms at 650 Hz for detection; a 5 % drop within 0.3 s; the rise fitted
        // over the 0.12 s before the peak.
        Self {
            smoothing: 7,
            min_drop_fraction: 0.05,
            min_drop_sigmas: 6.0,
            drop_window: 200,
            fit_window: 80,
        }
    }
}

/// Why no slip peak was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PeakError {
    /// Fewer samples than the smoothing window needs.
    #[error("profile has {len} samples, need at least {need}")]
    TooShort {
        /// Samples given.
        len: usize,
        /// Samples needed.
        need: usize,
    },
    /// A sample is NaN or infinite.
    #[error("profile sample {index} is not finite")]
    NotFinite {
        /// Index of the sample.
        index: usize,
    },
    /// The signal never drops after a maximum: the object did not slip.
    #[error("no drop after the peak: the object did not slip (largest load {max:.4})")]
    NoSlip {
        /// Largest smoothed value.
        max: f64,
    },
}

/// A detected slip peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Sample index of the peak.
    pub index: usize,
    /// Smoothed value at the peak: the estimate of f_slip or τ_slip.
    pub value: f64,
    /// Robust estimate of the per-sample noise standard deviation.
    pub noise_std: f64,
}

/// Noise level from first differences: `σ = √π/2 · mean|Δ|` for white Gaussian noise, with
/// the largest 2 % of differences (the slip drop, steps) trimmed. A median (MAD) would be more
/// robust to outliers but collapses to zero on a quantised signal, where most differences are
/// exactly zero.
fn noise_std(signal: &[f64]) -> f64 {
    let mut d: Vec<f64> = signal.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    if d.is_empty() {
        return 0.0;
    }
    d.sort_unstable_by(f64::total_cmp);
    let keep = (d.len() as f64 * 0.98).ceil() as usize;
    let mean = d[..keep.max(1)].iter().sum::<f64>() / keep.max(1) as f64;
    // Differences of i.i.d. noise have std √2 σ and E|N(0, 2σ²)| = 2σ/√π.
    mean * std::f64::consts::PI.sqrt() / 2.0
}

/// Least-squares line through `signal[end − window ..= end]`, evaluated at `at`.
fn rise_fit_end(signal: &[f64], end: usize, window: usize, at: usize) -> Option<f64> {
    let start = end.saturating_sub(window);
    let m = end + 1 - start;
    if window < 2 || m < 3 {
        return None;
    }
    let xs = (start..=end).map(|k| k as f64);
    let mean_x = xs.clone().sum::<f64>() / m as f64;
    let mean_y = signal[start..=end].iter().sum::<f64>() / m as f64;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (x, y) in xs.zip(&signal[start..=end]) {
        sxy += (x - mean_x) * (y - mean_y);
        sxx += (x - mean_x) * (x - mean_x);
    }
    let slope = sxy / sxx;
    Some(mean_y + slope * (at as f64 - mean_x))
}

/// Finds the first peak of `signal` (the load magnitude along the action) that is followed by
/// a clear drop: the onset of slip.
pub fn extract_peak(signal: &[f64], options: &PeakOptions) -> Result<Peak, PeakError> {
    let w = options.smoothing.max(1) | 1;
    if signal.len() < 3 * w {
        return Err(PeakError::TooShort {
            len: signal.len(),
            need: 3 * w,
        });
    }
    if let Some(index) = signal.iter().position(|v| !v.is_finite()) {
        return Err(PeakError::NotFinite { index });
    }
    let sigma = noise_std(signal);
    let half = w / 2;
    let n = signal.len();
    let mut smooth = vec![0.0; n];
    let mut acc: f64 = signal[..w].iter().sum();
    for i in half..n - half {
        smooth[i] = acc / w as f64;
        if i + half + 1 < n {
            acc += signal[i + half + 1] - signal[i - half];
        }
    }
    for i in 0..half {
        smooth[i] = smooth[half];
        smooth[n - 1 - i] = smooth[n - 1 - half];
    }
    let smoothed_sigma = sigma / (w as f64).sqrt();
    let mut max_seen = f64::NEG_INFINITY;
    let mut i = half;
    while i < n - half {
        let v = smooth[i];
        max_seen = max_seen.max(v);
        let is_local_max = smooth[i - 1] <= v && v >= smooth[i + 1] && v > 0.0;
        if is_local_max {
            let need =
                (options.min_drop_fraction * v).max(options.min_drop_sigmas * smoothed_sigma);
            let end = (i + options.drop_window).min(n - half);
            let mut drop_at = None;
            for (k, &u) in smooth.iter().enumerate().take(end).skip(i + 1) {
                if u > v {
                    break; // a higher value comes first: not the peak yet
                }
                if v - u >= need {
                    drop_at = Some(k);
                    break;
                }
            }
            if let Some(j) = drop_at {
                // The kinetic drop is sharp, so the rise ends just before `j`; `i` itself may be
                // a noise maximum well before it. The centred average peaks `half` samples
                // before the drop; the value there is the end of the rise, estimated by a
                // least-squares line over the rise.
                let from = j.saturating_sub(2 * w).max(i);
                let k = (from..j)
                    .max_by(|&a, &b| smooth[a].total_cmp(&smooth[b]))
                    .unwrap_or(i);
                let top = (k + half).min(n - 1);
                let value = rise_fit_end(signal, k.saturating_sub(half), options.fit_window, top)
                    .unwrap_or(smooth[k]);
                return Ok(Peak {
                    index: top,
                    value,
                    noise_std: sigma,
                });
            }
        }
        i += 1;
    }
    Err(PeakError::NoSlip { max: max_seen })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;
    use rand::{SeedableRng, rngs::SmallRng};

    /// Linear rise to `peak`, sudden drop to 0.7 peak, kinetic plateau with ripple.
    fn profile(peak: f64, noise: f64, seed: u64) -> Vec<f64> {
        let mut rng = SmallRng::seed_from_u64(seed);
        let mut v = Vec::new();
        for i in 0..650 {
            v.push(peak * i as f64 / 650.0);
        }
        for i in 0..400 {
            v.push(0.7 * peak + 0.02 * peak * (i as f64 * 0.2).sin());
        }
        // Box–Muller Gaussian noise.
        v.iter()
            .map(|x| {
                let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-300), rng.random());
                x + noise * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
            })
            .collect()
    }

    #[test]
    fn finds_the_peak_under_sensor_noise() {
        for (seed, peak) in [(1, 6.0), (2, 11.0), (3, 0.25)] {
            let noise = if peak < 1.0 { 0.002 } else { 0.06 };
            let p = extract_peak(&profile(peak, noise, seed), &PeakOptions::default()).unwrap();
            let rel = (p.value - peak).abs() / peak;
            assert!(
                rel < 0.01,
                "peak {peak}: got {} ({:.1} %)",
                p.value,
                100.0 * rel
            );
            assert!((p.index as i64 - 649).abs() < 4, "index {}", p.index);
            assert!(
                (p.noise_std - noise).abs() < 0.3 * noise,
                "noise {} vs {noise}",
                p.noise_std
            );
        }
    }

    #[test]
    fn ignores_noise_wiggles_before_the_real_peak() {
        // Heavy noise on the ramp must not produce an early false "drop".
        let p = extract_peak(&profile(8.0, 0.2, 9), &PeakOptions::default()).unwrap();
        assert!(p.index > 600, "false early peak at {}", p.index);
    }

    #[test]
    fn no_slip_is_an_error() {
        let ramp: Vec<f64> = (0..800).map(|i| i as f64 * 0.01).collect();
        assert!(matches!(
            extract_peak(&ramp, &PeakOptions::default()),
            Err(PeakError::NoSlip { .. })
        ));
        assert!(matches!(
            extract_peak(&[1.0; 5], &PeakOptions::default()),
            Err(PeakError::TooShort { .. })
        ));
        let mut p = profile(5.0, 0.05, 4);
        p[17] = f64::NAN;
        assert_eq!(
            extract_peak(&p, &PeakOptions::default()),
            Err(PeakError::NotFinite { index: 17 })
        );
    }
}
