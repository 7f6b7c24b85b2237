//! Simulated sensing of paper A: the Kinect's one-sided object cloud ([`camera_cloud`]) and
//! a tactile touch with the three-finger hand ([`TactileHand::touch`]); and paper D's grasp
//! from any direction ([`TactileHand::grasp`]), which shares the approach and closing code.
//!
//! A touch (paper A, Sec. IV: "the hand is set to a fixed initial joint configuration where
//! the thumb opposes the other two fingers, then fingers are closed until contact is
//! sensed"):
//!
//! 1. the hand starts in the preshape on the action's approach ray, clear of the object;
//! 2. it moves toward the object's axis (parry3d shape casts of the palm and the six links)
//!    until any part would touch, stopping 5 mm short, or until the palm reaches the axis;
//! 3. each finger closes on its own (conservative advancement by the link–object distance,
//!    then fine steps and bisection) until its links press `squeeze` into the object, or it
//!    reaches its closed limit (no contact);
//! 4. if any finger touched, the object is pushed by a random [`ShiftNoise`] ("the object may
//!    shift slightly when touched") and the fingers settle again on it, so the cells, and any
//!    later camera cloud, see the shifted pose;
//! 5. every cell whose point on the pad surface lies inside the object or within
//!    `contact_threshold` of it reports its world position (plus noise) and a pressure.
//!
//! The table is not an obstacle for the hand (at low heights the lower finger may dip below
//! z = 0; it then senses nothing) and fingers do not collide with each other (the thumb sits
//! between the two fingers, 1.1 cm clear of each).

mod camera;

pub use camera::{CloudNoise, camera_cloud};

use glam::{DAffine3, DVec2, DVec3, Vec3};
use parry3d::math::Pose;
use parry3d::query::details::{
    cast_shapes_composite_shape_shape, contact_composite_shape_shape,
    distance_composite_shape_shape,
};
use parry3d::query::{DefaultQueryDispatcher, PointQuery, ShapeCastOptions};
use parry3d::shape::{Cuboid, TriMesh as ParryMesh};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::touch::objects::TouchObject;
use glance::touch::hand::{FINGERS, HandModel, LinkBox, TouchAction};

/// How the object moves when it is touched: a planar push drawn once per touch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShiftNoise {
    /// σ of each horizontal translation component (m).
    pub translation_std: f64,
    /// σ of the yaw about the object's own axis (degrees).
    pub yaw_std_deg: f64,
}

impl ShiftNoise {
    /// The object stays put.
    pub const NONE: Self = Self {
        translation_std: 0.0,
        yaw_std_deg: 0.0,
    };
}

impl Default for ShiftNoise {
    /// 1 mm and 0.5° per touch: "slightly" (paper A, Sec. III-C), yet a random walk of
    /// several millimetres over a long sequence, so re-registration matters.
    fn default() -> Self {
        Self {
            translation_std: 0.001,
            yaw_std_deg: 0.5,
        }
    }
}

/// A touched tactile cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchedCell {
    /// Finger (0 thumb, 1 upper, 2 lower).
    pub finger: usize,
    /// Link (0 proximal, 1 distal).
    pub link: usize,
    /// Cell row (along the link, 0 at the joint end).
    pub row: usize,
    /// Cell column (across the link).
    pub col: usize,
    /// Measured contact position (world, m): the cell's point on the pad plus noise.
    pub position: Vec3,
    /// Normalised pressure in (0, 1]; 1 = sensor full scale.
    pub pressure: f32,
}

impl TouchOutcome {
    /// The touch as the wire message a tactile driver would publish: every touched cell
    /// (up to [`glance_ipc::MAX_TACTILE_CELLS`]) with the executed action; `header`, `touch`
    /// and `action_index` are the caller's.
    pub fn contacts_message(
        &self,
        header: glance_ipc::Header,
        touch: u32,
        action_index: i32,
        action: TouchAction,
    ) -> glance_ipc::TactileContacts {
        let mut msg = glance_ipc::TactileContacts {
            header,
            touch,
            action_index,
            angle: action.angle,
            height: action.height,
            count: self.cells.len().min(glance_ipc::MAX_TACTILE_CELLS) as u32,
            ..glance_ipc::TactileContacts::default()
        };
        for (o, c) in msg.cells.iter_mut().zip(&self.cells) {
            *o = glance_ipc::TactileCell {
                position: c.position.to_array(),
                pressure: c.pressure.clamp(0.0, 1.0),
                finger: c.finger as u8,
                link: c.link as u8,
                row: c.row as u8,
                col: c.col as u8,
            };
        }
        msg
    }
}

/// Result of one touch.
#[derive(Debug, Clone, PartialEq)]
pub struct TouchOutcome {
    /// Touched cells (at most 486).
    pub cells: Vec<TouchedCell>,
    /// Final hand pose (hand frame to world).
    pub hand_pose: DAffine3,
    /// Final closing angles.
    pub finger_angles: [f64; FINGERS],
    /// Which fingers stopped on the object (the others reached their closed limit).
    pub finger_touched: [bool; FINGERS],
    /// How the object was pushed (dx, dy in m, dyaw in rad); zero when nothing touched.
    pub shift: (f32, f32, f32),
    /// Final horizontal distance of the palm centre from the approach axis (m).
    pub palm_distance: f64,
}

/// The tactile hand and its touch procedure.
#[derive(Debug, Clone, PartialEq)]
pub struct TactileHand {
    /// Geometry.
    pub model: HandModel,
    /// Penetration (m) at which a closing finger stops: the pads' compliance under the
    /// closing force.
    pub squeeze: f64,
    /// A cell within this distance (m) outside the surface still reads contact.
    pub contact_threshold: f64,
    /// σ of the reported cell position, per axis (m): cell size and calibration.
    pub position_noise: f64,
    /// How far (m) short of contact the approach stops.
    pub standoff: f64,
    /// Clearance (m) of the start pose beyond the object's reach.
    pub start_margin: f64,
    /// Object push per touch.
    pub shift: ShiftNoise,
}

impl Default for TactileHand {
    fn default() -> Self {
        Self {
            model: HandModel::sdh(),
            squeeze: 0.0015,
            contact_threshold: 0.0005,
            position_noise: 0.001,
            standoff: 0.005,
            start_margin: 0.02,
            shift: ShiftNoise::default(),
        }
    }
}

/// Finger closing: conservative advancement until this close (m), then fine steps.
const NEAR: f32 = 1.5e-3;
/// Fine closing step (rad): moves no finger point further than ≈ 1.4 mm (< NEAR) at the
/// SDH's 22.5 cm sweep radius, so it never skips through the object.
const FINE_STEP: f64 = 0.35 * std::f64::consts::PI / 180.0;
/// Bisection iterations on the stopping angle (FINE_STEP / 2¹⁰ ≈ 3.4 µrad).
const BISECT: usize = 10;
/// Safety cap on closing iterations.
const MAX_STEPS: usize = 2000;

/// The object as parry3d sees it.
struct Scene<'a> {
    collider: &'a ParryMesh,
    pose: Pose,
}

impl Scene<'_> {
    fn new(object: &TouchObject) -> Scene<'_> {
        Scene {
            collider: object.shape.collider(),
            pose: object.pose.to_parry(),
        }
    }

    /// The box's pose relative to the object, and its shape.
    fn relative(&self, b: &LinkBox) -> (Pose, Cuboid) {
        let world = Pose::from_parts(b.centre.as_vec3(), b.rotation.as_quat());
        (
            self.pose.inv_mul(&world),
            Cuboid::new(b.half_extents.as_vec3()),
        )
    }

    /// Separation of the box from the object surface (0 when touching or overlapping).
    fn distance(&self, b: &LinkBox) -> f32 {
        let (p, c) = self.relative(b);
        distance_composite_shape_shape(&DefaultQueryDispatcher, &p, self.collider, &c).distance
    }

    /// How deep the box is pushed into the object surface (0 when separate).
    fn depth(&self, b: &LinkBox) -> f32 {
        let (p, c) = self.relative(b);
        contact_composite_shape_shape(&DefaultQueryDispatcher, &p, self.collider, &c, 0.0)
            .map_or(0.0, |k| (-k.dist).max(0.0))
    }

    /// Travel (m) of the box along unit world direction `dir` before it touches, up to `max`.
    fn time_of_impact(&self, b: &LinkBox, dir: Vec3, max: f32) -> Option<f32> {
        let (p, c) = self.relative(b);
        let vel = self.pose.rotation.inverse() * dir;
        let options = ShapeCastOptions {
            max_time_of_impact: max,
            target_distance: 0.0,
            stop_at_penetration: true,
            compute_impact_geometry_on_penetration: false,
        };
        cast_shapes_composite_shape_shape(
            &DefaultQueryDispatcher,
            &p,
            vel,
            self.collider,
            &c,
            options,
        )
        .map(|hit| hit.time_of_impact)
    }

    /// Signed distance of a world point to the surface (negative inside).
    fn signed_distance(&self, p: Vec3) -> f32 {
        let proj = self.collider.project_point(&self.pose, p, false);
        let d = (proj.point - p).length();
        if proj.is_inside { -d } else { d }
    }
}

impl TactileHand {
    /// Perform `action` on `object` around the vertical axis through `axis_xy` (the touch
    /// planner's estimate of the object centroid). The object may be pushed (see the module
    /// documentation); it is left where the touch put it.
    pub fn touch<R: Rng + ?Sized>(
        &self,
        object: &mut TouchObject,
        action: TouchAction,
        axis_xy: DVec2,
        rng: &mut R,
    ) -> TouchOutcome {
        let m = &self.model;
        // Start clear: every hand point is at most `reach` ahead of the palm along the approach.
        let offset = (object.pose.translation.truncate().as_dvec2() - axis_xy).length();
        let start = offset + f64::from(object.shape.radius()) + m.reach() + self.start_margin;
        let start_pose = m.approach_pose(action, axis_xy, start);
        let dir = start_pose.transform_vector3(DVec3::Z).as_vec3();

        let scene = Scene::new(object);
        let travel = self.approach_travel(&scene, &start_pose, dir, start);
        let palm_distance = start - travel;
        let hand_pose = m.approach_pose(action, axis_xy, palm_distance);

        let (mut angles, mut touched) = self.close_all(&scene, &hand_pose, m.preshape());
        let mut shift = (0.0, 0.0, 0.0);
        if touched.iter().any(|&t| t) {
            let n = |rng: &mut R| -> f64 { StandardNormal.sample(rng) };
            let yaw_std = self.shift.yaw_std_deg.to_radians();
            shift = (
                (self.shift.translation_std * n(rng)) as f32,
                (self.shift.translation_std * n(rng)) as f32,
                (yaw_std * n(rng)) as f32,
            );
            if shift != (0.0, 0.0, 0.0) {
                object.move_by(shift.0, shift.1, shift.2);
                // The fingers follow the pushed object and settle on it again.
                (angles, touched) = self.close_all(&Scene::new(object), &hand_pose, angles);
            }
        }

        let cells = self.read_cells(&Scene::new(object), &hand_pose, angles, rng);
        TouchOutcome {
            cells,
            hand_pose,
            finger_angles: angles,
            finger_touched: touched,
            shift,
            palm_distance,
        }
    }

    /// A grasp (paper D, Sec. IV-A: the hand goes to the planned pose and closes): from
    /// `start_pose` (the preshape, clear of the object) the hand moves along its own +z until
    /// any part would touch, stopping `standoff` short, or until it has travelled
    /// `max_travel` (m); then every finger closes until contact, and the cells are read.
    ///
    /// Unlike [`Self::touch`] the approach may come from any direction (side, top, oblique)
    /// and the object is never pushed (paper D's object is fixed during the grasp): no
    /// [`ShiftNoise`] is drawn, `shift` is zero and `palm_distance` is the part of
    /// `max_travel` left unused (0 when the hand went all the way).
    pub fn grasp<R: Rng + ?Sized>(
        &self,
        object: &TouchObject,
        start_pose: DAffine3,
        max_travel: f64,
        rng: &mut R,
    ) -> TouchOutcome {
        let m = &self.model;
        let dir = start_pose.transform_vector3(DVec3::Z).normalize();
        let scene = Scene::new(object);
        let travel = self.approach_travel(&scene, &start_pose, dir.as_vec3(), max_travel);
        let hand_pose = DAffine3::from_translation(dir * travel) * start_pose;
        let (angles, touched) = self.close_all(&scene, &hand_pose, m.preshape());
        let cells = self.read_cells(&scene, &hand_pose, angles, rng);
        TouchOutcome {
            cells,
            hand_pose,
            finger_angles: angles,
            finger_touched: touched,
            shift: (0.0, 0.0, 0.0),
            palm_distance: max_travel - travel,
        }
    }

    /// How far (m) the preshaped hand at `start_pose` may move along unit world `dir`: to
    /// `standoff` short of the first contact of the palm or any link, at most `max_travel`.
    fn approach_travel(
        &self,
        scene: &Scene,
        start_pose: &DAffine3,
        dir: Vec3,
        max_travel: f64,
    ) -> f64 {
        let m = &self.model;
        let toi = m
            .link_boxes(start_pose, m.preshape())
            .iter()
            .filter_map(|b| scene.time_of_impact(b, dir, max_travel as f32))
            .fold(None, |acc: Option<f32>, t| {
                Some(acc.map_or(t, |a| a.min(t)))
            });
        toi.map_or(max_travel, |t| (f64::from(t) - self.standoff).max(0.0))
    }

    /// Close every finger from `start` (see [`Self::close_finger`]).
    fn close_all(
        &self,
        scene: &Scene,
        hand_pose: &DAffine3,
        start: [f64; FINGERS],
    ) -> ([f64; FINGERS], [bool; FINGERS]) {
        let mut angles = [0.0; FINGERS];
        let mut touched = [false; FINGERS];
        for f in 0..FINGERS {
            (angles[f], touched[f]) = self.close_finger(scene, hand_pose, f, start[f]);
        }
        (angles, touched)
    }

    /// Close finger `f` from angle `start` until its links press `squeeze` into the object:
    /// (final angle, whether it stopped on the object). If it is pressed in deeper than that
    /// already (the object was pushed into it), it opens until it is not.
    fn close_finger(
        &self,
        scene: &Scene,
        hand_pose: &DAffine3,
        f: usize,
        start: f64,
    ) -> (f64, bool) {
        let m = &self.model;
        let radii = m.link_sweep_radii();
        let squeeze = self.squeeze as f32;
        let boxes = |t: f64| m.finger_boxes(hand_pose, f, t);
        let depth = |t: f64| {
            boxes(t)
                .iter()
                .map(|b| scene.depth(b))
                .fold(0.0f32, f32::max)
        };
        // Nearest link distance, and the largest step that cannot close it (no point of a
        // link moves further than its sweep radius per radian).
        let clearance = |t: f64| {
            boxes(t)
                .iter()
                .zip(radii)
                .fold((f32::MAX, f64::MAX), |(d, step), (b, r)| {
                    let db = scene.distance(b);
                    (d.min(db), step.min(f64::from(db - 0.5 * NEAR) / r))
                })
        };
        // Stopping angle between `lo` (shallower than squeeze) and `hi` (not).
        let bisect = |mut lo: f64, mut hi: f64| {
            for _ in 0..BISECT {
                let mid = 0.5 * (lo + hi);
                if depth(mid) >= squeeze {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };

        let mut theta = start.clamp(m.open_angle, m.closed_angle);
        if depth(theta) >= squeeze {
            let mut hi = theta;
            while hi > m.open_angle {
                let lo = (hi - FINE_STEP).max(m.open_angle);
                if depth(lo) < squeeze {
                    return (bisect(lo, hi), true);
                }
                hi = lo;
            }
            return (m.open_angle, true);
        }
        // Invariant: depth(theta) < squeeze.
        for _ in 0..MAX_STEPS {
            if theta >= m.closed_angle {
                break;
            }
            let (d, safe) = clearance(theta);
            if d > NEAR {
                // A fine step moves no point further than NEAR: it cannot reach the object.
                theta = (theta + safe.max(FINE_STEP)).min(m.closed_angle);
                continue;
            }
            let next = (theta + FINE_STEP).min(m.closed_angle);
            if depth(next) >= squeeze {
                return (bisect(theta, next), true);
            }
            theta = next;
        }
        (m.closed_angle, false)
    }

    /// Cells on or inside the surface: position (plus noise) and pressure.
    ///
    /// Pressure model: linear stiffness in the cell's depth δ = `contact_threshold` − signed
    /// distance, saturating at full scale (1) for δ ≥ `squeeze` + `contact_threshold`.
    fn read_cells<R: Rng + ?Sized>(
        &self,
        scene: &Scene,
        hand_pose: &DAffine3,
        angles: [f64; FINGERS],
        rng: &mut R,
    ) -> Vec<TouchedCell> {
        let m = &self.model;
        let boxes = m.link_boxes(hand_pose, angles);
        let threshold = self.contact_threshold as f32;
        let full = (self.squeeze + self.contact_threshold) as f32;
        let mut cells = Vec::new();
        for (pad, b) in m.pads(hand_pose, angles).iter().zip(&boxes[1..]) {
            if scene.distance(b) > threshold {
                continue; // the whole link is clear
            }
            for row in 0..pad.rows {
                for col in 0..pad.cols {
                    let p = pad.cell_position(row, col).as_vec3();
                    let sd = scene.signed_distance(p);
                    if sd > threshold {
                        continue;
                    }
                    let noise = DVec3::new(
                        StandardNormal.sample(rng),
                        StandardNormal.sample(rng),
                        StandardNormal.sample(rng),
                    ) * self.position_noise;
                    cells.push(TouchedCell {
                        finger: pad.finger,
                        link: pad.link,
                        row,
                        col,
                        position: p + noise.as_vec3(),
                        pressure: ((threshold - sd) / full).clamp(f32::MIN_POSITIVE, 1.0),
                    });
                }
            }
        }
        cells
    }
}

#[cfg(test)]
mod tests;
