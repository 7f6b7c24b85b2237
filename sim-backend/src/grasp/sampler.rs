//! Grasp hypotheses around an object, in place of paper D's planner (BADGr, Sec. IV-A):
//! an approach direction from the upper hemisphere (side, oblique and top approaches), a
//! target point offset along the object's height and radius (or on a mug's handle), and a
//! hand roll about the approach axis (mostly closing across the body axis, as a planner
//! would). All in the object frame, drawn from a seeded RNG.

use glam::{DAffine3, DMat3, DQuat, DVec3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use super::objects::GraspObject;
use glance::touch::hand::HandModel;

/// A planned grasp before execution (object frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hypothesis {
    /// Unit approach direction: the hand's +z, from the hand toward the target.
    pub approach: DVec3,
    /// The point the approach aims at (m).
    pub target: DVec3,
    /// Roll of the hand about the approach axis (rad); 0 = hand y as close to world-up as
    /// the approach allows (for a side approach, the closing plane is horizontal).
    pub roll: f64,
}

/// How hypotheses are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SamplerParams {
    /// Fraction of steep top approaches (elevation 70–90°), on top of the uniform
    /// hemisphere (which alone gives few: 6 % above 70°).
    pub top_fraction: f64,
    /// Target height range as fractions of the object height.
    pub height_range: (f64, f64),
    /// Largest horizontal offset of the target from the body axis, as a fraction of the
    /// body radius.
    pub radial_offset: f64,
    /// Fraction of mug hypotheses aimed at the handle.
    pub handle_fraction: f64,
    /// σ (m) of the target around a handle point.
    pub handle_std: f64,
    /// Fraction of hypotheses whose roll is planner-like: the closing plane across the body
    /// axis (roll 0 or π) within `roll_std_deg`; the others have a uniform roll.
    pub aligned_fraction: f64,
    /// σ (deg) of the roll of aligned hypotheses.
    pub roll_std_deg: f64,
}

impl Default for SamplerParams {
    fn default() -> Self {
        Self {
            top_fraction: 0.10,
            height_range: (0.05, 1.0),
            radial_offset: 0.5,
            handle_fraction: 0.2,
            handle_std: 0.005,
            aligned_fraction: 0.75,
            roll_std_deg: 15.0,
        }
    }
}

/// Draw one hypothesis for `object`.
pub fn sample<R: Rng + ?Sized>(object: &GraspObject, p: &SamplerParams, rng: &mut R) -> Hypothesis {
    let tau = std::f64::consts::TAU;
    let azimuth = rng.random::<f64>() * tau;
    // sin(elevation) uniform = uniform on the hemisphere.
    let sin_el = if rng.random::<f64>() < p.top_fraction {
        (70.0f64.to_radians() + rng.random::<f64>() * 20.0f64.to_radians()).sin()
    } else {
        rng.random::<f64>()
    };
    let cos_el = (1.0 - sin_el * sin_el).max(0.0).sqrt();
    // Where the hand comes from, seen from the target.
    let from = DVec3::new(cos_el * azimuth.cos(), cos_el * azimuth.sin(), sin_el);
    let handle = object.handle();
    let target = if !handle.is_empty() && rng.random::<f64>() < p.handle_fraction {
        let n = |rng: &mut R| -> f64 { StandardNormal.sample(rng) };
        let h = handle[rng.random_range(0..handle.len())];
        h + DVec3::new(n(rng), n(rng), n(rng)) * p.handle_std
    } else {
        let size = object.size();
        let (lo, hi) = p.height_range;
        let z = size.z * (lo + (hi - lo) * rng.random::<f64>());
        let rho = object.body_radius() * p.radial_offset * rng.random::<f64>();
        let phi = rng.random::<f64>() * tau;
        let axis = object.axis();
        DVec3::new(axis.x + rho * phi.cos(), axis.y + rho * phi.sin(), z)
    };
    // A planner closes the hand across the object's axis (paper D's BADGr grasps, Fig. 3).
    let roll = if rng.random::<f64>() < p.aligned_fraction {
        let n: f64 = StandardNormal.sample(rng);
        let flip = if rng.random::<bool>() {
            std::f64::consts::PI
        } else {
            0.0
        };
        flip + n * p.roll_std_deg.to_radians()
    } else {
        rng.random::<f64>() * tau
    };
    Hypothesis {
        approach: -from,
        target,
        roll,
    }
}

impl Hypothesis {
    /// Hand orientation (hand frame to object frame): +z along the approach, y rolled by
    /// `roll` from the up direction projected across the approach.
    pub fn rotation(&self) -> DMat3 {
        let z = self.approach.normalize();
        let up = if z.z.abs() < 0.95 { DVec3::Z } else { DVec3::X };
        let y0 = (up - z * up.dot(z)).normalize();
        let y = DQuat::from_axis_angle(z, self.roll) * y0;
        let x = y.cross(z);
        DMat3::from_cols(x, y, z)
    }

    /// Start pose (object frame) of the approach, clear of the object, and the travel (m)
    /// after which the palm centre reaches the target.
    pub fn start(&self, object: &GraspObject, model: &HandModel) -> (DAffine3, f64) {
        let size = object.size();
        let reach = (self.target - object.centre()).length()
            + 0.5 * size.length()
            + model.reach()
            + model.palm_half_extents.length()
            + 0.02;
        let rot = self.rotation();
        let origin = self.target - rot.z_axis * reach;
        (DAffine3::from_mat3_translation(rot, origin), reach)
    }
}
