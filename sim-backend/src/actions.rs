//! Training and test actions of paper B, Section V-A, simulated at the sensor's 650 Hz.

use glance::slip::{SensorMount, TrainingAction};

use crate::ft_sensor::FtSensor;
use crate::object::FrictionBox;
use crate::stick_slip::{LoadDirection, StickSlip, static_limit};

/// Sampling rate of the F/T sensor in paper B, Hz.
pub const SENSOR_RATE_HZ: f64 = 650.0;
/// Physics sub-steps per sensor sample.
const SUBSTEPS: usize = 10;
/// Rest before the action starts, s (used to tare the sensor).
const REST_S: f64 = 0.15;
/// How long the profile continues after the first slip, s.
const AFTER_SLIP_S: f64 = 0.4;

/// How the load is applied in one action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionSetup {
    /// The action.
    pub action: TrainingAction,
    /// Grasp position along the box, m (the GP feature, paper B Eq. 7).
    pub x: f64,
    /// Grip (normal) force, N.
    pub f_n: f64,
    /// Load direction in (f_t, τ_n).
    pub direction: LoadDirection,
    /// Direction of the tangential force in the y_H–z_H plane, rad from y_H.
    pub in_plane_angle: f64,
    /// Time the drive needs to reach the static limit, s.
    pub ramp_s: f64,
}

/// One simulated action: the sensor-frame profile and the true peak.
#[derive(Debug, Clone)]
pub struct ActionRun {
    /// The set-up.
    pub setup: ActionSetup,
    /// Measured `[fx, fy, fz, τx, τy, τz]`, sensor frame, at 650 Hz.
    pub profile: Vec<[f64; 6]>,
    /// True peak of the action's measured quantity: f_t at slip for a slide, τ_n for a push or
    /// rotation. Ground truth, for evaluation only.
    pub true_peak: f64,
}

impl ActionSetup {
    /// Sliding along y_H by the other arm: pure tangential force (Fig. 7).
    pub fn slide(x: f64, f_n: f64, ramp_s: f64) -> Self {
        Self {
            action: TrainingAction::Slide,
            x,
            f_n,
            direction: LoadDirection { a: 1.0, b: 0.0 },
            in_plane_angle: 0.0,
            ramp_s,
        }
    }

    /// Pushing on a corner at `lever` m from the grasp axis: force F with torque `lever·F`
    /// about x_H (Fig. 8).
    pub fn push(x: f64, f_n: f64, lever: f64, ramp_s: f64) -> Self {
        Self {
            action: TrainingAction::Push,
            x,
            f_n,
            direction: LoadDirection { a: 1.0, b: lever },
            in_plane_angle: 0.0,
            ramp_s,
        }
    }

    /// Rotating the hand about the fixed object: torque τ about x_H, with the rotation axis
    /// `offset` m off the grasp axis, which adds a tangential force τ/offset (Fig. 9).
    pub fn rotate(x: f64, f_n: f64, offset: f64, ramp_s: f64) -> Self {
        Self {
            action: TrainingAction::Rotate,
            x,
            f_n,
            direction: LoadDirection {
                a: 1.0 / offset,
                b: 1.0,
            },
            in_plane_angle: std::f64::consts::FRAC_PI_2,
            ramp_s,
        }
    }
}

/// Hand-frame wrench of a load `l` along `setup`'s direction.
pub fn hand_wrench(setup: &ActionSetup, l: f64) -> ([f64; 3], [f64; 3]) {
    let ft = setup.direction.a * l;
    let (s, c) = setup.in_plane_angle.sin_cos();
    ([0.0, ft * c, ft * s], [setup.direction.b * l, 0.0, 0.0])
}

/// Trial-to-trial variation of the grip force the hand actually applies around the commanded
/// one (relative σ): grip-force control error and finger placement. It makes repeated
/// trials at one position differ, as on a real robot.
pub const GRIP_FORCE_VARIATION: f64 = 0.03;

/// Simulates one action on `object`, read through `sensor` mounted at `mount`. The applied
/// grip force varies from trial to trial by [`GRIP_FORCE_VARIATION`].
pub fn simulate(
    setup: &ActionSetup,
    object: &FrictionBox,
    sensor: &mut FtSensor,
    mount: &SensorMount,
) -> ActionRun {
    let f_n = setup.f_n * (1.0 + GRIP_FORCE_VARIATION * sensor.gaussian()).max(0.5);
    simulate_with_grip(setup, f_n, object, sensor, mount)
}

/// The load of one action over time: the drive's contact load along the action's direction,
/// one value per sensor sample, and the sample of the first slip.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadProfile {
    /// Contact load per sample at [`SENSOR_RATE_HZ`], along `setup.direction`.
    pub loads: Vec<f64>,
    /// Index of the first sample after the contact slipped.
    pub slip_sample: Option<usize>,
    /// The static limit of the load, the action's true peak along its direction.
    pub limit: f64,
}

/// The contact load of one action with exactly the grip force `f_n`: rest, ramp until the
/// contact slips, then 0.4 s of sliding. Noise-free; the sensor adds its own.
pub fn load_profile(setup: &ActionSetup, f_n: f64, object: &FrictionBox) -> LoadProfile {
    let f_s = object.f_slip(setup.x, f_n);
    let tau_s = object.tau_slip(setup.x, f_n);
    let limit = static_limit(setup.direction, f_s, tau_s);
    // Drive compliance: the limit is reached after 1 cm of drive travel.
    let mut contact = StickSlip::new(limit, object.kinetic_ratio, limit / 0.01);
    let velocity = 0.01 / setup.ramp_s;
    let dt = 1.0 / SENSOR_RATE_HZ;
    let mut loads = Vec::new();
    let mut slip_sample = None;
    let mut t = 0.0;
    let max_s = REST_S + 3.0 * setup.ramp_s + AFTER_SLIP_S;
    while t < max_s {
        for _ in 0..SUBSTEPS {
            let v = if t < REST_S { 0.0 } else { velocity };
            t += dt / SUBSTEPS as f64;
            contact.step(dt / SUBSTEPS as f64, v, t);
        }
        loads.push(contact.load());
        if contact.first_slip_s.is_some() {
            slip_sample.get_or_insert(loads.len() - 1);
        }
        if contact.first_slip_s.is_some_and(|s| t > s + AFTER_SLIP_S) {
            break;
        }
    }
    LoadProfile {
        loads,
        slip_sample,
        limit,
    }
}

/// Simulates one action with exactly the grip force `f_n`.
pub fn simulate_with_grip(
    setup: &ActionSetup,
    f_n: f64,
    object: &FrictionBox,
    sensor: &mut FtSensor,
    mount: &SensorMount,
) -> ActionRun {
    let load = load_profile(setup, f_n, object);
    let dt = 1.0 / SENSOR_RATE_HZ;
    let profile = load
        .loads
        .iter()
        .map(|&l| {
            let (fh, th) = hand_wrench(setup, l);
            let (fs, ts) = mount.to_sensor(&fh, &th);
            let (f, tq) = sensor.read(fs, ts, dt);
            [f[0], f[1], f[2], tq[0], tq[1], tq[2]]
        })
        .collect();
    let true_peak = if setup.action.is_torsional() {
        setup.direction.b * load.limit
    } else {
        setup.direction.a * load.limit
    };
    ActionRun {
        setup: *setup,
        profile,
        true_peak,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ft_sensor::FtSensorModel;
    use glance::slip::PeakOptions;
    use glance::slip::training::example_from_profile;

    #[test]
    fn peak_extraction_recovers_the_true_slip_force_and_torque_under_noise() {
        let object = FrictionBox::default();
        let mount = SensorMount::SIMULATED_HAND;
        let mut sensor = FtSensor::new(FtSensorModel::ATI_MINI45, 11);
        for (i, setup) in [
            ActionSetup::slide(0.05, 12.0, 0.8),
            ActionSetup::slide(0.21, 12.0, 0.6),
            ActionSetup::push(0.10, 12.0, 0.10, 0.8),
            ActionSetup::rotate(0.18, 12.0, 0.02, 0.8),
        ]
        .iter()
        .enumerate()
        {
            let run = simulate(setup, &object, &mut sensor, &mount);
            let ex = example_from_profile(
                &run.profile,
                setup.action,
                vec![setup.x],
                &mount,
                &PeakOptions::default(),
            )
            .unwrap();
            let rel = (ex.value - run.true_peak).abs() / run.true_peak;
            assert!(
                rel < 0.03,
                "case {i}: extracted {} true {} ({:.1} %)",
                ex.value,
                run.true_peak,
                rel * 100.0
            );
        }
    }

    #[test]
    fn rotation_gives_a_lower_torque_than_a_push() {
        // The physical inconsistency paper B reports (Fig. 12): the rotation adds a tangential
        // force, so the torque at slip is lower than for a push at the same grasp.
        let object = FrictionBox::default();
        let mount = SensorMount::SIMULATED_HAND;
        let mut sensor = FtSensor::new(FtSensorModel::IDEAL, 1);
        let push = simulate_with_grip(
            &ActionSetup::push(0.15, 12.0, 0.10, 0.8),
            12.0,
            &object,
            &mut sensor,
            &mount,
        );
        let rot = simulate_with_grip(
            &ActionSetup::rotate(0.15, 12.0, 0.02, 0.8),
            12.0,
            &object,
            &mut sensor,
            &mount,
        );
        assert!(
            rot.true_peak < 0.9 * push.true_peak,
            "rotate {} push {}",
            rot.true_peak,
            push.true_peak
        );
    }
}
