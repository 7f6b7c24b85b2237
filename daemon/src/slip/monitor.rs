//! Per-sample slip monitor: the margin of the measured wrench to the slip boundary of the
//! current grasp (paper B, Eq. 9–10) and the predicted slip mode (Section IV). Allocation-free
//! after construction.

use glance_ipc::{GraspState, MAX_GRASP_FEATURES, SlipMode};

use super::SlipModel;
use super::friction::linear_load;

/// Where the F/T sensor sits relative to the hand frame H (paper B, Fig. 5: x_H is the grasp
/// normal, y_H–z_H the plane the object can slide in).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SensorMount {
    /// Rotation taking sensor-frame vectors to the hand frame, row-major.
    pub hand_from_sensor: [[f64; 3]; 3],
    /// Position of the sensor origin in the hand frame, m.
    pub sensor_in_hand: [f64; 3],
}

impl SensorMount {
    /// The simulated hand of `glance-sim`: sensor at the wrist flange, axes aligned with the
    /// hand, the hand frame (between the fingertips) 0.10 m along the sensor's z axis.
    pub const SIMULATED_HAND: Self = Self {
        hand_from_sensor: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        sensor_in_hand: [0.0, 0.0, -0.10],
    };

    /// The wrench in the hand frame: `f_H = R f_S`, `τ_H = R τ_S + p × f_H`, with the moment
    /// taken about the hand-frame origin.
    pub fn to_hand(&self, force: &[f64; 3], torque: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
        let r = &self.hand_from_sensor;
        let rot = |v: &[f64; 3]| {
            [
                r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
                r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
                r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
            ]
        };
        let f = rot(force);
        let t = rot(torque);
        let p = &self.sensor_in_hand;
        let pxf = [
            p[1] * f[2] - p[2] * f[1],
            p[2] * f[0] - p[0] * f[2],
            p[0] * f[1] - p[1] * f[0],
        ];
        (f, [t[0] + pxf[0], t[1] + pxf[1], t[2] + pxf[2]])
    }

    /// Inverse of [`Self::to_hand`]: what the sensor reads for a hand-frame wrench.
    pub fn to_sensor(&self, force: &[f64; 3], torque: &[f64; 3]) -> ([f64; 3], [f64; 3]) {
        let r = &self.hand_from_sensor;
        let p = &self.sensor_in_hand;
        let f = force;
        let pxf = [
            p[1] * f[2] - p[2] * f[1],
            p[2] * f[0] - p[0] * f[2],
            p[0] * f[1] - p[1] * f[0],
        ];
        let t = [torque[0] - pxf[0], torque[1] - pxf[1], torque[2] - pxf[2]];
        let rot_t = |v: &[f64; 3]| {
            [
                r[0][0] * v[0] + r[1][0] * v[1] + r[2][0] * v[2],
                r[0][1] * v[0] + r[1][1] * v[1] + r[2][1] * v[2],
                r[0][2] * v[0] + r[1][2] * v[1] + r[2][2] * v[2],
            ]
        };
        (rot_t(f), rot_t(&t))
    }
}

impl Default for SensorMount {
    fn default() -> Self {
        Self::SIMULATED_HAND
    }
}

/// The slip boundary of one grasp.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Boundary {
    /// GP mean of f_slip, N.
    pub f_mean: f64,
    /// Lower bound of f_slip, N.
    pub f_lower: f64,
    /// GP mean of τ_slip, N·m.
    pub tau_mean: f64,
    /// Lower bound of τ_slip, N·m.
    pub tau_lower: f64,
    /// A lower bound is ≤ 0: the model does not know this grasp.
    pub uncertain: bool,
}

/// The monitor's verdict on one wrench.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipEvaluation {
    /// Tangential force |(f_y, f_z)| in the hand frame, N.
    pub f_t: f64,
    /// |τ_x| in the hand frame, N·m.
    pub tau_n: f64,
    /// `1 − (f_t/f_lower + τ_n/τ_lower)`: 1 unloaded, 0 on the boundary, < 0 beyond.
    pub margin: f64,
    /// Which way the grasp would fail.
    pub mode: SlipMode,
    /// The wrench lies beyond the boundary (margin < 0).
    pub beyond: bool,
}

/// Smallest lower bound used in the margin, so an uncertain model yields a very negative
/// (conservative) margin rather than a division by zero.
const MIN_BOUND: f64 = 1e-6;

/// Evaluates wrenches against a [`SlipModel`].
#[derive(Debug, Clone)]
pub struct SlipMonitor {
    model: SlipModel,
    mount: SensorMount,
    scratch: Vec<f64>,
    x: [f64; MAX_GRASP_FEATURES + 4],
}

impl SlipMonitor {
    /// A monitor for `model` with the sensor at `mount`. Allocates its scratch once.
    pub fn new(model: SlipModel, mount: SensorMount) -> Self {
        let n = model.f_slip.scratch_len().max(model.tau_slip.scratch_len());
        Self {
            model,
            mount,
            scratch: vec![0.0; n],
            x: [0.0; MAX_GRASP_FEATURES + 4],
        }
    }

    /// The model.
    pub fn model(&self) -> &SlipModel {
        &self.model
    }

    /// The sensor mount.
    pub fn mount(&self) -> &SensorMount {
        &self.mount
    }

    /// The boundary at the given grasp features (in the model's order).
    pub fn boundary_at(&mut self, features: &[f64]) -> Boundary {
        let k = self.model.confidence_k;
        let f = self.model.f_slip.predict_into(features, &mut self.scratch);
        let t = self
            .model
            .tau_slip
            .predict_into(features, &mut self.scratch);
        let (f_lower, tau_lower) = (f.lower(k), t.lower(k));
        Boundary {
            f_mean: f.mean,
            f_lower,
            tau_mean: t.mean,
            tau_lower,
            uncertain: f_lower <= 0.0 || tau_lower <= 0.0,
        }
    }

    /// The boundary of `grasp`; `None` when the grasp lacks a feature the model uses.
    pub fn boundary(&mut self, grasp: &GraspState) -> Option<Boundary> {
        let d = self.model.features.len();
        for i in 0..d {
            self.x[i] = self.model.features[i].value(grasp)?;
        }
        let x = self.x;
        Some(self.boundary_at(&x[..d]))
    }

    /// Margin and slip mode of a sensor-frame wrench against `boundary` (paper B, Eq. 10 with
    /// the lower bounds as the stability boundary).
    pub fn evaluate(
        &self,
        force: &[f64; 3],
        torque: &[f64; 3],
        boundary: &Boundary,
    ) -> SlipEvaluation {
        let (f, t) = self.mount.to_hand(force, torque);
        let f_t = f[1].hypot(f[2]);
        let tau_n = t[0].abs();
        let fl = boundary.f_lower.max(MIN_BOUND);
        let tl = boundary.tau_lower.max(MIN_BOUND);
        let margin = 1.0 - linear_load(f_t, tau_n, fl, tl);
        // Section IV: a large torque with relatively low force → rotation about x_H.
        let (rf, rt) = (f_t / fl, tau_n / tl);
        let mode = if rf.max(rt) < 1e-3 {
            SlipMode::Unknown
        } else if rt > rf {
            SlipMode::Rotation
        } else {
            SlipMode::Translation
        };
        SlipEvaluation {
            f_t,
            tau_n,
            margin,
            mode,
            beyond: margin < 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gp::GpRegression;
    use crate::gp::SquaredExponential;
    use crate::slip::{Feature, TrainingAction};

    fn flat_model(f: f64, tau: f64) -> SlipModel {
        let k = |s| SquaredExponential {
            signal_std: s,
            length_scales: vec![0.1],
            noise_std: 1e-3 * s,
        };
        let x: Vec<Vec<f64>> = (0..10).map(|i| vec![i as f64 * 0.03]).collect();
        SlipModel {
            features: vec![Feature::HandX],
            confidence_k: 2.0,
            f_slip: GpRegression::fit(k(f), &x, &[f; 10]).unwrap(),
            tau_slip: GpRegression::fit(k(tau), &x, &[tau; 10]).unwrap(),
            tau_action: TrainingAction::Push,
            description: String::new(),
            fit_options: Default::default(),
        }
    }

    fn identity_mount() -> SensorMount {
        SensorMount {
            hand_from_sensor: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            sensor_in_hand: [0.0; 3],
        }
    }

    #[test]
    fn margin_is_one_unloaded_zero_on_the_boundary_negative_beyond() {
        let mut m = SlipMonitor::new(flat_model(10.0, 0.5), identity_mount());
        let b = m.boundary_at(&[0.12]);
        assert!((b.f_mean - 10.0).abs() < 0.05 && b.f_lower < b.f_mean && !b.uncertain);
        let e = m.evaluate(&[5.0, 0.0, 0.0], &[0.0; 3], &b);
        assert!(
            (e.margin - 1.0).abs() < 1e-12,
            "normal force alone does not load the boundary"
        );
        assert_eq!(e.mode, SlipMode::Unknown);
        // Half of f_lower plus half of τ_lower: exactly on the linear boundary.
        let e = m.evaluate(
            &[0.0, 0.3 * b.f_lower, 0.4 * b.f_lower],
            &[0.5 * b.tau_lower, 0.0, 0.0],
            &b,
        );
        assert!(e.margin.abs() < 1e-12, "margin {}", e.margin);
        let e = m.evaluate(
            &[0.0, 0.0, 0.9 * b.f_lower],
            &[-0.3 * b.tau_lower, 0.0, 0.0],
            &b,
        );
        assert!(e.beyond && (e.margin + 0.2).abs() < 1e-12);
        assert_eq!(e.mode, SlipMode::Translation);
        let e = m.evaluate(&[0.0, 0.1, 0.0], &[0.8 * b.tau_lower, 0.0, 0.0], &b);
        assert_eq!(e.mode, SlipMode::Rotation);
    }

    #[test]
    fn mount_moves_the_moment_to_the_hand() {
        let mount = SensorMount::SIMULATED_HAND;
        // A tangential force f_y at the hand tip reads at the sensor as f_y and τ_x = −0.1 f_y.
        let (f, t) = mount.to_hand(&[0.0, 2.0, 0.0], &[-0.2, 0.0, 0.0]);
        assert_eq!(f, [0.0, 2.0, 0.0]);
        assert!(t.iter().all(|v| v.abs() < 1e-12), "{t:?}");
        let (fs, ts) = mount.to_sensor(&[0.3, -1.0, 2.0], &[0.05, 0.1, -0.2]);
        let (fh, th) = mount.to_hand(&fs, &ts);
        for (a, b) in fh
            .iter()
            .chain(&th)
            .zip([0.3, -1.0, 2.0, 0.05, 0.1, -0.2].iter())
        {
            assert!((a - b).abs() < 1e-12);
        }
    }

    #[test]
    fn unknown_grasp_is_uncertain_and_conservative() {
        let mut m = SlipMonitor::new(flat_model(10.0, 0.5), identity_mount());
        let b = m.boundary_at(&[5.0]);
        assert!(b.uncertain);
        let e = m.evaluate(&[0.0, 0.5, 0.0], &[0.0; 3], &b);
        assert!(e.beyond);
    }
}
