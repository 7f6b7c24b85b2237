//! Stability of the manipulation each task needs (paper D, Sec. IV-A, Fig. 1–2): hand-over
//! transports the object horizontally (Tr), pouring turns it by 90° (R90), dish-washing by
//! 180° (R180). A grasp is stable for a manipulation when, in every state along it, the
//! contacts can hold the load within their friction limits and the hand's grip force.
//!
//! # Model
//!
//! - **Contacts.** One soft-finger contact per touched pad (paper D's tactile images come
//!   from six pads): at the pad's pressure centroid (the measured cell positions), pushing
//!   along the pad normal. Each finger can press with at most `grip_force` in total over its
//!   pads; the pressure decides how that splits (a pad's share `F_c`).
//! - **Friction** (paper B, Eqs. 2–4 and 10): a contact with normal force `f_n` holds a
//!   tangential force `f_t` and a torsion `τ_n` about its normal while
//!   `f_t/(μ f_n) + τ_n/(β f_n^{4/3}) ≤ 1`. The linear boundary is kept; `f_n^{4/3}` is
//!   linearised as `f_n·F_c^{1/3}` (exact at the pad's share of the grip) so the limit reads
//!   `f_t/μ + τ_n/β' ≤ f_n` with `β' = β F_c^{1/3}` (paper B, Eq. 4), and `f_t` is bounded
//!   by an inscribed 8-sided pyramid. The limit set per unit normal force is then the convex
//!   hull of 10 wrenches (8 edges `n + μ e_k`, and `n ± β' n` as torsion), and the contact
//!   wrench is a non-negative combination of them.
//! - **Load.** Gravity (and the liquid's centre of mass where gravity now points, for
//!   bottles) in the object frame: `F = k m (g ĝ − a)` at the centre of mass, for the
//!   object's pose in each state. Tr: lift with `lift_accel` upward, then `transport_accel`
//!   along ±2 horizontal directions of the hand (5 states, k = 1). R90 / R180: the hand and
//!   object turn about the horizontal axis nearest the approach direction (a wrist roll for
//!   side grasps; for steep top grasps the horizontal part of hand y) in steps of 30° / 45°
//!   from upright; `k = rotation_dynamic_factor` covers the angular acceleration.
//! - **LP.** Minimise `t` such that the contact wrenches balance `−F` (force and torque about
//!   the object centre) and each finger's total normal force is ≤ `t · grip_force`: `t` is
//!   the fraction of the grip the state needs. The margin of a state is `1 − t`; of a
//!   manipulation, the smallest over its states; stable iff the margin ≥ 0. When no forces
//!   can hold the load at all (one-sided contacts, a single pad) the margin is −1 (also the
//!   floor for very weak grasps).
//!
//! Quasi-static: the object's own angular inertia and contact compliance are left out.
//! Grasps far from the centre of mass need large friction couples to hold the gravity
//! torque, so they fail the rotations first; top grasps on the neck of a heavy bottle have
//! contacts a few centimetres apart and little torsional friction, so they fail even the
//! transport.

use glam::{DAffine3, DQuat, DVec3};

use super::lp::{LpResult, solve};
use super::objects::GraspObject;
use crate::touch::touch_sim::TouchOutcome;
use glance::touch::hand::{FINGERS, HandModel, LINKS_PER_FINGER};

/// Gravitational acceleration (m/s²).
const G: f64 = 9.81;
/// Length (m) that scales torque rows to force units in the LP.
const TORQUE_SCALE: f64 = 0.05;
/// Edges of the friction pyramid.
const EDGES: usize = 8;

/// The manipulations of paper D (Fig. 1), one per task.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Manipulation {
    /// Horizontal transport (hand-over).
    Transport,
    /// 90° rotation (pouring).
    Rotate90,
    /// 180° rotation (dish-washing: upside down).
    Rotate180,
}

impl Manipulation {
    /// The three, in task order.
    pub const ALL: [Self; 3] = [Self::Transport, Self::Rotate90, Self::Rotate180];
}

/// Parameters of the stability model (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityParams {
    /// Largest normal force (N) one finger can apply over its pads: the SDH's fingertip
    /// force at the closing torque used for grasping.
    pub grip_force: f64,
    /// Upward acceleration (m/s²) when lifting.
    pub lift_accel: f64,
    /// Horizontal acceleration (m/s²) of the transport.
    pub transport_accel: f64,
    /// Load factor for the rotations (angular acceleration allowance).
    pub rotation_dynamic_factor: f64,
}

impl Default for StabilityParams {
    fn default() -> Self {
        Self {
            grip_force: 20.0,
            lift_accel: 2.0,
            transport_accel: 3.0,
            rotation_dynamic_factor: 1.2,
        }
    }
}

/// A soft-finger contact, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Pressure centroid of the pad (m).
    pub position: DVec3,
    /// Unit pad normal: the direction the pad pushes the object.
    pub normal: DVec3,
    /// Finger (0 thumb).
    pub finger: usize,
    /// Sum of the pad's cell pressures (normalised units).
    pub pressure: f64,
}

/// Contacts of a grasp: one per touched pad, moved into the object frame by
/// `world_to_object`.
pub fn contacts(
    outcome: &TouchOutcome,
    model: &HandModel,
    world_to_object: &DAffine3,
) -> Vec<Contact> {
    let pads = model.pads(&outcome.hand_pose, outcome.finger_angles);
    let mut sums = [(DVec3::ZERO, 0.0f64); FINGERS * LINKS_PER_FINGER];
    for c in &outcome.cells {
        let s = &mut sums[c.finger * LINKS_PER_FINGER + c.link];
        let w = f64::from(c.pressure);
        s.0 += c.position.as_dvec3() * w;
        s.1 += w;
    }
    sums.iter()
        .zip(&pads)
        .filter(|(s, _)| s.1 > 0.0)
        .map(|(s, pad)| Contact {
            position: world_to_object.transform_point3(s.0 / s.1),
            normal: world_to_object.transform_vector3(pad.normal).normalize(),
            finger: pad.finger,
            pressure: s.1,
        })
        .collect()
}

/// Result for one manipulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stability {
    /// `1 − t` of the hardest state (≥ 0 stable), floored at −1.
    pub margin: f64,
}

impl Stability {
    /// Whether the object stays in the hand.
    pub fn stable(&self) -> bool {
        self.margin >= 0.0
    }
}

/// One quasi-static state: gravity direction and acceleration (object frame), load factor.
#[derive(Debug, Clone, Copy)]
struct LoadState {
    down: DVec3,
    accel: DVec3,
    factor: f64,
}

/// The states a manipulation passes through, for a hand at `hand` (object frame; the
/// object stands upright, so object-frame z is world-vertical).
fn states(m: Manipulation, hand: &DAffine3, p: &StabilityParams) -> Vec<LoadState> {
    let z = hand.transform_vector3(DVec3::Z);
    let y = hand.transform_vector3(DVec3::Y);
    let horizontal = |v: DVec3| DVec3::new(v.x, v.y, 0.0);
    let h1 = if horizontal(z).length() >= 0.5 {
        horizontal(z).normalize()
    } else {
        horizontal(y).normalize_or(DVec3::X)
    };
    let h2 = DVec3::Z.cross(h1);
    let down = -DVec3::Z;
    match m {
        Manipulation::Transport => {
            let mut out = vec![LoadState {
                down,
                accel: DVec3::Z * p.lift_accel,
                factor: 1.0,
            }];
            for d in [h1, -h1, h2, -h2] {
                out.push(LoadState {
                    down,
                    accel: d * p.transport_accel,
                    factor: 1.0,
                });
            }
            out
        }
        Manipulation::Rotate90 | Manipulation::Rotate180 => {
            let (steps, step) = if m == Manipulation::Rotate90 {
                (3, 30.0f64)
            } else {
                (4, 45.0f64)
            };
            (0..=steps)
                .map(|i| LoadState {
                    // The object turns by φ about h1; gravity turns by −φ in its frame.
                    down: DQuat::from_axis_angle(h1, -(step * i as f64).to_radians()) * down,
                    accel: DVec3::ZERO,
                    factor: p.rotation_dynamic_factor,
                })
                .collect()
        }
    }
}

/// Stability of `manipulation` for `contacts` (object frame) with the hand at `hand`
/// (object frame).
pub fn assess(
    object: &GraspObject,
    contacts: &[Contact],
    hand: &DAffine3,
    manipulation: Manipulation,
    params: &StabilityParams,
) -> Stability {
    let margin = states(manipulation, hand, params)
        .iter()
        .map(|s| state_margin(object, contacts, s, params))
        .fold(1.0f64, f64::min);
    Stability {
        margin: margin.max(-1.0),
    }
}

/// `1 − t` for one state (−1 when infeasible).
fn state_margin(
    object: &GraspObject,
    contacts: &[Contact],
    s: &LoadState,
    p: &StabilityParams,
) -> f64 {
    if contacts.is_empty() {
        return -1.0;
    }
    let (mass, com) = object.load(s.down);
    let origin = object.centre();
    let force = (s.down * G - s.accel) * (s.factor * mass);
    let torque = (com - origin).cross(force);
    let friction = object.friction();
    let fingers: Vec<usize> = {
        let mut f: Vec<usize> = contacts.iter().map(|c| c.finger).collect();
        f.sort_unstable();
        f.dedup();
        f
    };
    let mut pressure_per_finger = [0.0; FINGERS];
    for c in contacts {
        pressure_per_finger[c.finger] += c.pressure;
    }
    // Columns: generators, t, one slack per finger. Rows: 6 wrench rows, one per finger.
    let n_gen = contacts.len() * (EDGES + 2);
    let n = n_gen + 1 + fingers.len();
    let m = 6 + fingers.len();
    let mut a = vec![0.0; m * n];
    let mut col = 0;
    for c in contacts {
        let share =
            p.grip_force * c.pressure / pressure_per_finger[c.finger].max(f64::MIN_POSITIVE);
        let beta = friction.beta * share.cbrt(); // β' = β F_c^{1/3} (paper B, Eq. 4)
        let (e1, e2) = c.normal.any_orthonormal_pair();
        let r = c.position - origin;
        let frow = 6 + fingers.iter().position(|&f| f == c.finger).unwrap_or(0);
        let mut push = |f: DVec3, tau: DVec3, a: &mut Vec<f64>| {
            for k in 0..3 {
                a[k * n + col] = f[k];
                a[(3 + k) * n + col] = tau[k] / TORQUE_SCALE;
            }
            a[frow * n + col] = 1.0;
            col += 1;
        };
        for k in 0..EDGES {
            let phi = std::f64::consts::TAU * k as f64 / EDGES as f64;
            let f = c.normal + (e1 * phi.cos() + e2 * phi.sin()) * friction.mu;
            push(f, r.cross(f), &mut a);
        }
        for sign in [1.0, -1.0] {
            let f = c.normal;
            push(f, r.cross(f) + c.normal * (sign * beta), &mut a);
        }
    }
    let t_col = n_gen;
    for (i, _) in fingers.iter().enumerate() {
        a[(6 + i) * n + t_col] = -p.grip_force;
        a[(6 + i) * n + t_col + 1 + i] = 1.0;
    }
    let mut b = vec![0.0; m];
    for k in 0..3 {
        b[k] = -force[k];
        b[3 + k] = -torque[k] / TORQUE_SCALE;
    }
    let mut cost = vec![0.0; n];
    cost[t_col] = 1.0;
    match solve(&a, &b, &cost) {
        LpResult::Optimal(t, _) => 1.0 - t,
        _ => -1.0,
    }
}
