//! The tutor's geometric task constraints T_sim (paper D, Sec. IV-A), evaluated on the
//! PLANNED grasp (the simulated hand pose with its closed fingers), and the final label
//! T = T_sim ∧ stability of the task's manipulation in the noisy execution ("a grasp that
//! is considered to be good for a task … that results in an unstable 90° rotation … will be
//! considered to be bad for pouring in the final task label T").
//!
//! | task | manipulation | geometric constraint |
//! |---|---|---|
//! | hand-over | Tr | a mug's handle free (no hand box within `handle_clearance`), or at least `free_fraction` of the outer surface farther than `regrasp_clearance` from every hand box (room for the receiver's hand) |
//! | pouring | R90 | not a top grasp (approach within `top_angle_deg` of straight down), and no hand box within `opening_clearance` of the opening (a bottle's top disc, a mug's rim and hole) |
//! | dish-washing | R180 | mugs only; not a top grasp, no hand box within `rim_clearance` of the rim, and no part of the hand more than `rim_overhang` beyond the rim plane, so the mug can be put down upside down on its rim |
//!
//! Defaults, and why they changed:
//! - `opening_clearance` and `rim_clearance` 5 mm (were 10 mm): the tutor rejects a hand
//!   that covers or touches the opening ("should not cover opening part", Sec. IV-A); a palm
//!   resting against the wall beside the rim stops `standoff` = 5 mm from the wall, ≥ 7 mm
//!   from the mid-wall rim ring, and does not cover it, but at 10 mm it counted as covering
//!   (every side grasp on the two short mugs failed pouring and dish-washing);
//! - `rim_overhang` 10 cm (was 3 cm): "the grasp should allow placing the object
//!   upside-down" is, in essence, rim clear and not from the top; a rack or a sink leaves
//!   room beside the rim, so only a hand reaching far past the rim plane blocks it.

use glam::{DAffine3, DVec3};

use super::objects::{GraspObject, ObjectClass};
use glance::touch::hand::{HandModel, LinkBox};

/// The three tasks of paper D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Task {
    /// Hand-over (transport).
    HandOver,
    /// Pouring (90° rotation).
    Pouring,
    /// Dish-washing (180° rotation).
    DishWashing,
}

impl Task {
    /// The three, in column order.
    pub const ALL: [Self; 3] = [Self::HandOver, Self::Pouring, Self::DishWashing];

    /// Index in per-task arrays.
    pub fn index(self) -> usize {
        self as usize
    }

    /// CSV column name.
    pub fn name(self) -> &'static str {
        match self {
            Self::HandOver => "hand_over",
            Self::Pouring => "pouring",
            Self::DishWashing => "dish_washing",
        }
    }
}

impl From<glance::task::features::Task> for Task {
    fn from(t: glance::task::features::Task) -> Self {
        match t {
            glance::task::features::Task::HandOver => Self::HandOver,
            glance::task::features::Task::Pouring => Self::Pouring,
            glance::task::features::Task::DishWashing => Self::DishWashing,
        }
    }
}

/// Thresholds of the constraints (see the module table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LabelParams {
    /// Handle clearance (m).
    pub handle_clearance: f64,
    /// Clearance (m) a surface sample needs to count as free for a regrasp.
    pub regrasp_clearance: f64,
    /// Fraction of the outer surface that must be free.
    pub free_fraction: f64,
    /// A top grasp: approach within this angle (deg) of straight down.
    pub top_angle_deg: f64,
    /// Opening clearance (m).
    pub opening_clearance: f64,
    /// Rim clearance (m).
    pub rim_clearance: f64,
    /// How far (m) the hand may reach beyond the rim plane when the mug is put down upside
    /// down (into a rack or the sink, which leave that much room beside the rim).
    pub rim_overhang: f64,
}

impl Default for LabelParams {
    fn default() -> Self {
        Self {
            handle_clearance: 0.015,
            regrasp_clearance: 0.025,
            free_fraction: 0.4,
            top_angle_deg: 45.0,
            // 5 mm: see the module documentation (a palm beside the rim is ≥ 7 mm away).
            opening_clearance: 0.005,
            rim_clearance: 0.005,
            rim_overhang: 0.10,
        }
    }
}

/// Distance (m) from `p` to the box (0 inside).
pub fn box_distance(b: &LinkBox, p: DVec3) -> f64 {
    let local = b.rotation.inverse() * (p - b.centre);
    (local.abs() - b.half_extents).max(DVec3::ZERO).length()
}

fn clear_of(points: &[DVec3], boxes: &[LinkBox], clearance: f64) -> bool {
    points
        .iter()
        .all(|p| boxes.iter().all(|b| box_distance(b, *p) > clearance))
}

/// T_sim per task for the planned grasp: hand pose and finger angles in the object frame.
pub fn geometric(
    object: &GraspObject,
    model: &HandModel,
    hand: &DAffine3,
    angles: [f64; 3],
    p: &LabelParams,
) -> [bool; 3] {
    let boxes = model.link_boxes(hand, angles);
    let handle = object.handle();
    let handle_free = !handle.is_empty() && clear_of(handle, &boxes, p.handle_clearance);
    let surface = object.outer_surface();
    let free = surface
        .iter()
        .filter(|s| {
            boxes
                .iter()
                .all(|b| box_distance(b, **s) > p.regrasp_clearance)
        })
        .count();
    let hand_over = handle_free || free as f64 >= p.free_fraction * surface.len() as f64;

    let approach = hand.transform_vector3(DVec3::Z).normalize();
    let top = approach.dot(-DVec3::Z) > p.top_angle_deg.to_radians().cos();
    let pouring = !top && clear_of(object.opening(), &boxes, p.opening_clearance);

    let rim_plane = object.size().z;
    let below_rim = boxes.iter().all(|b| {
        // Highest corner of the box.
        let r = b.rotation;
        let e = b.half_extents;
        let up = (r * DVec3::X).z.abs() * e.x
            + (r * DVec3::Y).z.abs() * e.y
            + (r * DVec3::Z).z.abs() * e.z;
        b.centre.z + up < rim_plane + p.rim_overhang
    });
    let dish = object.class() == ObjectClass::Mug
        && !top
        && below_rim
        && clear_of(object.rim(), &boxes, p.rim_clearance);
    [hand_over, pouring, dish]
}
