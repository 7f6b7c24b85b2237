//! Grasp hypotheses around an object, in place of paper D's planner (BADGr, Sec. IV-A):
//! an approach direction from the upper hemisphere (side, oblique and top approaches), a
//! target point near the body axis at some height (or on a mug's handle), and a hand roll
//! about the approach axis. All in the object frame, drawn from a seeded RNG.
//!
//! The draws imitate what a planner outputs, namely grasps that close on the object (paper
//! D's hypotheses are BADGr grasps the tutor then labels, Fig. 3):
//!
//! | choice | default | why |
//! |---|---|---|
//! | no extra steep draws (`top_fraction` = 0; the hemisphere alone has 29 % above 45°) | was 0.10 | steep approaches close on a tall bottle's shoulder with the fingertips (3 in 100 held) and are never good for pouring or dish-washing; top grasps stay well represented for hand-over |
//! | target within `radial_offset` = 0.15 body radii of the axis | was 0.5 | the approach axis passes through the body, so the palm meets the body face-on and thumb and fingers land on opposite sides; at 0.5 the palm often met the body with its edge and the fingers closed past one side |
//! | height 0.1–0.95 of the object, and `finger_offset` = 3.8 cm × cos(elevation) inside its base and top | was 0.05–1 | near the base or the rim one of the two stacked fingers (±3.3 cm along hand y) closed on air, leaving a thumb–finger pinch (half the grasps had ≤ 2 pads in contact, and 1 in 4 of those held) |
//! | roll across the body axis for `aligned_fraction` = 0.9 | was 0.75 | with the closing plane along the axis the fingers meet the body with their tips and sides, not their pads (2 of 3 such draws failed) |
//! | handle grasps from the handle's side (azimuth within `handle_azimuth_deg` = 35° of its outward direction, elevation ≤ `handle_elevation_deg` = 30°) | was any direction | from any other side the fingertips hit the handle (or the body) first and the hand stops too far away to close on it: 9 of 10 handle draws failed |
//!
//! | up to `attempts` = 4 draws per hypothesis | was 1 | a planner proposes grasps that close on the object; what still misses (mostly steep approaches whose fingertips meet a tall bottle's shoulder, and mug approaches whose fingertips meet the handle) is drawn again from the same RNG stream |
//!
//! The first-contact approach itself ([`crate::touch::touch_sim::TactileHand::grasp`]) sets
//! the palm distance: the palm stops at the body, where the preshaped fingers (14 cm
//! aperture, paper A's SDH-like hand) reach around objects up to ≈ 10 cm wide.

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
    /// Height (m) of each of the two stacked fingers above and below the target for a side
    /// approach (half the SDH-like finger spacing, 3.3 cm, plus 0.5 cm); scaled by the cosine
    /// of the elevation. Targets stay this far inside the object's height, so both fingers
    /// land on the body (the centre height when the object is too short for that).
    pub finger_offset: f64,
    /// Fraction of mug hypotheses aimed at the handle.
    pub handle_fraction: f64,
    /// σ (m) of the target around a handle point.
    pub handle_std: f64,
    /// Largest azimuth (deg) of a handle approach from the handle's outward direction.
    pub handle_azimuth_deg: f64,
    /// Largest elevation (deg) of a handle approach.
    pub handle_elevation_deg: f64,
    /// Fraction of hypotheses whose roll is planner-like: the closing plane across the body
    /// axis (roll 0 or π) within `roll_std_deg`; the others have a uniform roll.
    pub aligned_fraction: f64,
    /// σ (deg) of the roll of aligned hypotheses.
    pub roll_std_deg: f64,
    /// Draws per hypothesis: a draw whose planned grasp does not close on the object (fewer
    /// than two fingers read contact on their pads) is discarded and drawn again, up to this
    /// many times, as a planner only proposes grasps it found to close in simulation (paper
    /// D's BADGr hypotheses, Sec. IV-A). 1 keeps every first draw.
    pub attempts: usize,
}

impl Default for SamplerParams {
    fn default() -> Self {
        Self {
            top_fraction: 0.0,
            height_range: (0.1, 0.95),
            radial_offset: 0.15,
            finger_offset: 0.038,
            handle_fraction: 0.2,
            handle_std: 0.005,
            handle_azimuth_deg: 35.0,
            handle_elevation_deg: 30.0,
            aligned_fraction: 0.9,
            roll_std_deg: 15.0,
            attempts: 4,
        }
    }
}

/// Draw one hypothesis for `object`.
pub fn sample<R: Rng + ?Sized>(object: &GraspObject, p: &SamplerParams, rng: &mut R) -> Hypothesis {
    let tau = std::f64::consts::TAU;
    let handle = object.handle();
    let on_handle = !handle.is_empty() && rng.random::<f64>() < p.handle_fraction;
    let (azimuth, sin_el) = if on_handle {
        // From the handle's side, low: the fingers then wrap the handle's bar (and the wall
        // behind it) instead of stopping on it with their tips.
        let out = handle.iter().sum::<DVec3>() / handle.len() as f64 - object.axis().extend(0.0);
        let spread = p.handle_azimuth_deg.to_radians();
        let az = out.y.atan2(out.x) + spread * (2.0 * rng.random::<f64>() - 1.0);
        let el = p.handle_elevation_deg.to_radians() * rng.random::<f64>();
        (az, el.sin())
    } else {
        let az = rng.random::<f64>() * tau;
        // sin(elevation) uniform = uniform on the hemisphere.
        let sin_el = if rng.random::<f64>() < p.top_fraction {
            (70.0f64.to_radians() + rng.random::<f64>() * 20.0f64.to_radians()).sin()
        } else {
            rng.random::<f64>()
        };
        (az, sin_el)
    };
    let cos_el = (1.0 - sin_el * sin_el).max(0.0).sqrt();
    // Where the hand comes from, seen from the target.
    let from = DVec3::new(cos_el * azimuth.cos(), cos_el * azimuth.sin(), sin_el);
    let target = if on_handle {
        let n = |rng: &mut R| -> f64 { StandardNormal.sample(rng) };
        let h = handle[rng.random_range(0..handle.len())];
        h + DVec3::new(n(rng), n(rng), n(rng)) * p.handle_std
    } else {
        let size = object.size();
        // Keep both stacked fingers on the body (else one closes past the base or the rim
        // and the grasp is a two-contact pinch that pivots under gravity).
        let off = p.finger_offset * cos_el;
        let lo = (p.height_range.0 * size.z).max(off);
        let hi = (p.height_range.1 * size.z).min(size.z - off);
        let u = rng.random::<f64>();
        let z = if lo <= hi {
            lo + (hi - lo) * u
        } else {
            0.5 * size.z
        };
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
