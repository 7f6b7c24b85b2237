//! Planned and "real" execution of a hypothesis (paper D, Sec. IV-A).
//!
//! The planned grasp is the simulator's: the preshaped hand approaches along its +z from
//! outside until contact and closes (`TactileHand::grasp`). The real execution goes to the
//! planned hand pose perturbed by zero-mean Gaussian noise ("the resulting grasping position
//! has noise with standard deviation about 0.4 to 1.1 cm in the three dimensions"), backing
//! off along its approach first so that a pose pushed into the object approaches it again
//! instead of starting inside it, and closes the fingers there. The object is fixed.

use glam::{DAffine3, DQuat, DVec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::objects::GraspObject;
use super::sampler::Hypothesis;
use crate::touch::objects::TouchObject;
use crate::touch::touch_sim::{TactileHand, TouchOutcome};

/// Pose noise of the real execution, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseNoise {
    /// σ (m) of the palm position along object x, y, z (paper D: 0.4–1.1 cm; by default
    /// 1.1, 0.7, 0.4 cm: the vertical is the smallest, see [`PoseNoise::default`]).
    pub position_std: DVec3,
    /// σ (degrees) of a rotation about each object axis, about the palm centre.
    pub rotation_std_deg: f64,
    /// How far (m) the hand backs off along its approach before going to the noisy pose.
    pub backoff: f64,
}

impl PoseNoise {
    /// No noise: the execution repeats the plan.
    pub const NONE: Self = Self {
        position_std: DVec3::ZERO,
        rotation_std_deg: 0.0,
        backoff: 0.03,
    };
}

impl Default for PoseNoise {
    fn default() -> Self {
        Self {
            // Largest in the table plane, where the manual placement errs (paper D places
            // the object by hand, turning it in 45° steps); smallest vertically, where only
            // the arm errs (the object stands on the table).
            position_std: DVec3::new(0.011, 0.007, 0.004),
            rotation_std_deg: 2.0,
            backoff: 0.03,
        }
    }
}

/// The object's pose as an affine transform (object frame to world).
pub fn object_to_world(object: &TouchObject) -> DAffine3 {
    DAffine3::from_rotation_translation(
        DQuat::from_rotation_z(f64::from(object.pose.yaw)),
        object.pose.translation.as_dvec3(),
    )
}

/// The planned grasp of `h` on `object` (placed in the world as `placed`), world frame.
pub fn plan<R: Rng + ?Sized>(
    hand: &TactileHand,
    object: &GraspObject,
    placed: &TouchObject,
    h: &Hypothesis,
    rng: &mut R,
) -> TouchOutcome {
    let (start, travel) = h.start(object, &hand.model);
    hand.grasp(placed, object_to_world(placed) * start, travel, rng)
}

/// The noisy execution of a plan whose final hand pose (world) is `planned`.
pub fn execute<R: Rng + ?Sized>(
    hand: &TactileHand,
    placed: &TouchObject,
    planned: &DAffine3,
    noise: &PoseNoise,
    rng: &mut R,
) -> TouchOutcome {
    let to_world = object_to_world(placed);
    let p = to_world.inverse() * *planned;
    let mut n = || -> f64 { StandardNormal.sample(rng) };
    let dp = DVec3::new(n(), n(), n()) * noise.position_std;
    let sr = noise.rotation_std_deg.to_radians();
    let dr = DVec3::new(n(), n(), n()) * sr;
    let rot = DQuat::from_scaled_axis(dr);
    let noisy = DAffine3 {
        matrix3: glam::DMat3::from_quat(rot) * p.matrix3,
        translation: p.translation + dp,
    };
    let back = noisy.matrix3.z_axis * noise.backoff;
    let start = DAffine3 {
        matrix3: noisy.matrix3,
        translation: noisy.translation - back,
    };
    hand.grasp(placed, to_world * start, noise.backoff, rng)
}
