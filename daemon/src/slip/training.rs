//! Training examples from recorded F/T profiles of the training actions (paper B, Section V-A):
//! tare, move the wrench to the hand frame, take the load the action exerts (f_t for a slide,
//! τ_n for a push or rotation) and extract its slip peak.

use super::{PeakError, PeakOptions, SensorMount, TrainingAction, TrainingExample, extract_peak};

/// Samples at the start of a profile, before contact, used to tare the sensor (77 ≈ 0.12 s at
/// 650 Hz).
pub const TARE_SAMPLES: usize = 77;

/// The load signal of `action` from a sensor-frame profile (`[fx, fy, fz, τx, τy, τz]` per
/// sample): tared by the mean of the first `tare` samples, then f_t = |(f_y, f_z)| for a slide
/// or τ_n = |τ_x| for a push or rotation, in the hand frame.
pub fn load_signal(
    profile: &[[f64; 6]],
    action: TrainingAction,
    mount: &SensorMount,
    tare: usize,
) -> Vec<f64> {
    let tare = tare.min(profile.len());
    let mut bias = [0.0; 6];
    for s in &profile[..tare] {
        for i in 0..6 {
            bias[i] += s[i] / tare.max(1) as f64;
        }
    }
    profile
        .iter()
        .map(|s| {
            let f = [s[0] - bias[0], s[1] - bias[1], s[2] - bias[2]];
            let t = [s[3] - bias[3], s[4] - bias[4], s[5] - bias[5]];
            let (fh, th) = mount.to_hand(&f, &t);
            if action.is_torsional() {
                th[0].abs()
            } else {
                fh[1].hypot(fh[2])
            }
        })
        .collect()
}

/// One training example from one action's profile.
pub fn example_from_profile(
    profile: &[[f64; 6]],
    action: TrainingAction,
    features: Vec<f64>,
    mount: &SensorMount,
    options: &PeakOptions,
) -> Result<TrainingExample, PeakError> {
    let signal = load_signal(profile, action, mount, TARE_SAMPLES);
    let peak = extract_peak(&signal, options)?;
    Ok(TrainingExample {
        action,
        features,
        value: peak.value,
    })
}
