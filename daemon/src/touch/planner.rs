//! Where to touch next (paper A, Section III-C): a discrete action space of approach angles
//! and heights around the current model's centroid; for each action the hand is moved and
//! closed against the current model to find where each tactile pad would meet the surface,
//! and the action whose pads meet the surface where the posterior variance is largest is
//! chosen ("ordered"). "Random" and the exhaustive grid are the paper's comparisons.

use glam::{DAffine3, DVec2, DVec3};
use rand::Rng;

use super::hand::{FINGERS, HandModel, LINKS_PER_FINGER, LinkBox, TouchAction};
use super::marching::{ScalarGrid, SurfaceMesh};
use super::surface::ImplicitSurface;

/// How the next action is chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// The untried action of maximum predicted variance (paper A: "ordered").
    Ordered,
    /// A uniformly random untried action (paper A: "random").
    Random,
    /// The untried actions in grid order (the paper's exhaustive reference).
    Exhaustive,
}

impl std::str::FromStr for Strategy {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "ordered" => Ok(Self::Ordered),
            "random" => Ok(Self::Random),
            "exhaustive" => Ok(Self::Exhaustive),
            other => Err(format!(
                "unknown strategy {other:?}: expected ordered, random or exhaustive"
            )),
        }
    }
}

/// The action space and the hand simulation against the model.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannerParams {
    /// Approach angles (paper A: 9).
    pub n_angles: usize,
    /// Angle between approaches, degrees (paper A: 22.5).
    pub angle_step_deg: f64,
    /// Heights (paper A: 6).
    pub n_heights: usize,
    /// Height step, m (paper A: 2 cm).
    pub height_step_m: f64,
    /// Table height, m.
    pub table_height_m: f64,
    /// Lowest palm height above the table, m (the lower finger must clear the table).
    pub min_palm_height_m: f64,
    /// The palm must stay this far below the model's top, m.
    pub top_margin_m: f64,
    /// The approach stops this far short of the first contact, m.
    pub approach_clearance_m: f64,
    /// Closing-angle step of the finger simulation, degrees.
    pub closing_step_deg: f64,
    /// A pad counts as touching if the surface comes this close to its centre, m.
    pub contact_distance_m: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            n_angles: 9,
            angle_step_deg: 22.5,
            n_heights: 6,
            height_step_m: 0.02,
            table_height_m: 0.0,
            min_palm_height_m: 0.015,
            top_margin_m: 0.005,
            approach_clearance_m: 0.005,
            closing_step_deg: 2.0,
            contact_distance_m: 0.012,
        }
    }
}

/// What the planner predicts for one action on the current model.
#[derive(Debug, Clone, PartialEq)]
pub struct ActionPrediction {
    /// Index into the action grid (angle-major).
    pub index: usize,
    /// The action.
    pub action: TouchAction,
    /// Whether the height fits the model (above the table, below the top).
    pub valid: bool,
    /// Palm distance from the axis where the approach stops, m.
    pub palm_distance: f64,
    /// Closing angle of each finger at predicted contact (the closed limit if none).
    pub finger_angles: [f64; FINGERS],
    /// Closest surface points of the pads that touch, world frame.
    pub pad_points: Vec<DVec3>,
    /// Largest posterior variance at `pad_points` (0 if none).
    pub variance: f64,
}

/// The planner: action grid, tried actions, hand model.
#[derive(Debug, Clone)]
pub struct Planner {
    hand: HandModel,
    params: PlannerParams,
    tried: Vec<bool>,
}

impl Planner {
    /// A planner with no action tried.
    pub fn new(hand: HandModel, params: PlannerParams) -> Self {
        let n = params.n_angles * params.n_heights;
        Self {
            hand,
            params,
            tried: vec![false; n],
        }
    }

    /// The hand model.
    pub fn hand(&self) -> &HandModel {
        &self.hand
    }

    /// The parameters.
    pub fn params(&self) -> &PlannerParams {
        &self.params
    }

    /// Actions in the grid.
    pub fn len(&self) -> usize {
        self.tried.len()
    }

    /// Whether the grid is empty (a zero count in the parameters).
    pub fn is_empty(&self) -> bool {
        self.tried.is_empty()
    }

    /// Which actions have been executed.
    pub fn tried(&self) -> &[bool] {
        &self.tried
    }

    /// Records that action `index` was executed.
    pub fn mark_tried(&mut self, index: usize) {
        if let Some(t) = self.tried.get_mut(index) {
            *t = true;
        }
    }

    /// The action grid around `centroid` (paper A, Section III-C: "computed with respect
    /// to the centroid of the current model").
    pub fn actions(&self, centroid: DVec3) -> Vec<TouchAction> {
        HandModel::action_grid(
            centroid,
            self.params.n_angles,
            self.params.angle_step_deg.to_radians(),
            self.params.n_heights,
            self.params.height_step_m,
        )
    }

    /// Centroid of the interior (mean ≤ 0) voxels: the model's centroid.
    pub fn model_centroid(grid: &ScalarGrid) -> Option<DVec3> {
        let [nx, ny, _] = grid.dims;
        let (mut sum, mut n) = (DVec3::ZERO, 0usize);
        for (idx, &v) in grid.values.iter().enumerate() {
            if v <= 0.0 {
                let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
                sum += grid.origin + grid.spacing * DVec3::new(i as f64, j as f64, k as f64);
                n += 1;
            }
        }
        (n > 0).then(|| sum / n as f64)
    }

    /// Predicts every action of the grid on the current model: the hand approaches until
    /// it would touch the surface mesh, each finger closes until it would, each touching
    /// pad's closest surface point is found, and the posterior variance there is computed
    /// (paper A, Section III-C: "For each possible action, the closest point to each
    /// respective tactile sensor pad is found on the implicit surface").
    pub fn predict(
        &self,
        surface: &ImplicitSurface,
        grid: &ScalarGrid,
        mesh: &SurfaceMesh,
    ) -> Vec<ActionPrediction> {
        let Some(centroid) = Self::model_centroid(grid) else {
            return Vec::new();
        };
        let top = mesh
            .vertices
            .iter()
            .map(|v| v.z)
            .fold(f64::NEG_INFINITY, f64::max);
        let lo = self.params.table_height_m + self.params.min_palm_height_m;
        let hi = top - self.params.top_margin_m;
        let axis = DVec2::new(centroid.x, centroid.y);
        let mut preds: Vec<ActionPrediction> = self
            .actions(centroid)
            .into_iter()
            .enumerate()
            .map(|(index, action)| {
                let valid = action.height >= lo && action.height <= hi;
                self.simulate(index, action, valid, axis, mesh)
            })
            .collect();
        // One blocked variance solve for every predicted pad point.
        let points: Vec<DVec3> = preds.iter().flat_map(|p| p.pad_points.clone()).collect();
        let variances = surface.variances(&points);
        let mut k = 0;
        for p in &mut preds {
            let n = p.pad_points.len();
            p.variance = variances[k..k + n].iter().copied().fold(0.0, f64::max);
            k += n;
        }
        preds
    }

    /// The hand on the model for one action.
    fn simulate(
        &self,
        index: usize,
        action: TouchAction,
        valid: bool,
        axis: DVec2,
        mesh: &SurfaceMesh,
    ) -> ActionPrediction {
        let hand = &self.hand;
        // Mesh in the hand frame with the palm on the axis; at distance d it is p + d·ẑ.
        let at_axis = hand.approach_pose(action, axis, 0.0);
        let to_hand = at_axis.inverse();
        let local: Vec<DVec3> = mesh
            .vertices
            .iter()
            .map(|v| to_hand.transform_point3(*v))
            .collect();
        let preshape = hand.preshape();
        let boxes: Vec<BoxFrame> = hand
            .link_boxes(&DAffine3::IDENTITY, preshape)
            .iter()
            .map(BoxFrame::new)
            .collect();
        // Approach: the largest d at which some vertex enters some box of the preshape.
        let first_contact = local
            .iter()
            .filter_map(|p| {
                boxes
                    .iter()
                    .filter_map(|b| b.entry_distance(*p))
                    .reduce(f64::max)
            })
            .reduce(f64::max);
        let palm_distance = first_contact
            .map_or(0.0, |d| d + self.params.approach_clearance_m)
            .max(0.0);
        let shifted: Vec<DVec3> = local
            .iter()
            .map(|p| *p + DVec3::new(0.0, 0.0, palm_distance))
            .collect();
        let step = self.params.closing_step_deg.to_radians().max(1e-3);
        let mut finger_angles = [hand.closed_angle; FINGERS];
        let mut touching = [false; FINGERS];
        for f in 0..FINGERS {
            let base = hand.finger_base(f);
            let slab = 0.5 * hand.link_width + 0.005;
            let near: Vec<DVec3> = shifted
                .iter()
                .copied()
                .filter(|p| (p.y - base.y).abs() <= slab)
                .collect();
            if near.is_empty() {
                continue;
            }
            let mut theta = hand.open_angle;
            while theta <= hand.closed_angle {
                let hit = hand
                    .finger_boxes(&DAffine3::IDENTITY, f, theta)
                    .iter()
                    .map(BoxFrame::new)
                    .any(|b| near.iter().any(|p| b.contains(*p)));
                if hit {
                    finger_angles[f] = (theta - 0.5 * step).max(hand.open_angle);
                    touching[f] = true;
                    break;
                }
                theta += step;
            }
        }
        let pads = hand.pads(&DAffine3::IDENTITY, finger_angles);
        // `shifted` is in the frame of the hand at `palm_distance`.
        let back = hand.approach_pose(action, axis, palm_distance);
        let mut pad_points = Vec::new();
        for pad in pads.iter().filter(|p| touching[p.finger]) {
            let closest = shifted.iter().min_by(|a, b| {
                a.distance_squared(pad.centre)
                    .total_cmp(&b.distance_squared(pad.centre))
            });
            if let Some(c) = closest
                && c.distance(pad.centre) <= self.params.contact_distance_m
            {
                pad_points.push(back.transform_point3(*c));
            }
        }
        debug_assert!(pad_points.len() <= FINGERS * LINKS_PER_FINGER);
        ActionPrediction {
            index,
            action,
            valid,
            palm_distance,
            finger_angles,
            pad_points,
            variance: 0.0,
        }
    }

    /// Chooses the next action among the valid untried ones; `None` when none is left.
    pub fn choose<R: Rng + ?Sized>(
        &self,
        preds: &[ActionPrediction],
        strategy: Strategy,
        rng: &mut R,
    ) -> Option<usize> {
        let open: Vec<&ActionPrediction> = preds
            .iter()
            .filter(|p| p.valid && !self.tried.get(p.index).copied().unwrap_or(true))
            .collect();
        if open.is_empty() {
            return None;
        }
        match strategy {
            Strategy::Ordered => open
                .iter()
                .max_by(|a, b| {
                    a.variance
                        .total_cmp(&b.variance)
                        .then(b.index.cmp(&a.index))
                })
                .map(|p| p.index),
            Strategy::Random => Some(open[rng.random_range(0..open.len())].index),
            Strategy::Exhaustive => open.iter().map(|p| p.index).min(),
        }
    }
}

/// A hand box with the transform into its frame computed once (it is applied to every
/// mesh vertex).
struct BoxFrame {
    to_box: DAffine3,
    half: DVec3,
}

impl BoxFrame {
    fn new(b: &LinkBox) -> Self {
        Self {
            to_box: DAffine3::from_rotation_translation(b.rotation, b.centre).inverse(),
            half: b.half_extents,
        }
    }

    /// Whether `p` lies inside the box.
    fn contains(&self, p: DVec3) -> bool {
        self.to_box.transform_point3(p).abs().cmple(self.half).all()
    }

    /// For a point moving along −z as the hand advances (p + t·ẑ, t decreasing from +∞),
    /// the largest t at which it is inside the box: the hand distance of first contact.
    fn entry_distance(&self, p: DVec3) -> Option<f64> {
        // Slab test of the line p + t·ẑ in the box frame.
        let o = self.to_box.transform_point3(p);
        let d = self.to_box.transform_vector3(DVec3::Z);
        let (mut t0, mut t1) = (f64::NEG_INFINITY, f64::INFINITY);
        for k in 0..3 {
            let (ok, dk, h) = (o[k], d[k], self.half[k]);
            if dk.abs() < 1e-12 {
                if ok.abs() > h {
                    return None;
                }
            } else {
                let (a, c) = ((-h - ok) / dk, (h - ok) / dk);
                t0 = t0.max(a.min(c));
                t1 = t1.min(a.max(c));
            }
        }
        // Inside for t in [t0, t1]; the hand at distance d sees the vertex at p + dẑ, so
        // first contact is at d = t1.
        (t0 <= t1).then_some(t1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::touch::surface::SurfaceParams;
    use rand::SeedableRng;

    /// A cylinder (radius 4 cm, 15 cm tall) on the table at (0.8, 0): its full surface as
    /// the "visual" cloud, so the model is the cylinder all round.
    fn cylinder_model() -> (ImplicitSurface, ScalarGrid, SurfaceMesh) {
        let mut cloud = Vec::new();
        for i in 0..48 {
            for j in 0..30 {
                let a = std::f64::consts::TAU * i as f64 / 48.0;
                let z = 0.15 * j as f64 / 29.0;
                cloud.push(DVec3::new(0.8 + 0.04 * a.cos(), 0.04 * a.sin(), z));
            }
        }
        for r in 1..6 {
            for i in 0..(8 * r) {
                let a = std::f64::consts::TAU * i as f64 / (8 * r) as f64;
                let rr = 0.04 * r as f64 / 6.0;
                cloud.push(DVec3::new(0.8 + rr * a.cos(), rr * a.sin(), 0.15));
            }
        }
        let s =
            ImplicitSurface::from_visual(&cloud, DVec3::NEG_X, SurfaceParams::default()).unwrap();
        let grid = s.mean_grid();
        let mesh = crate::touch::marching::marching_cubes(&grid, 0.0);
        (s, grid, mesh)
    }

    #[test]
    fn predictions_touch_the_model_where_the_hand_would() {
        let (s, grid, mesh) = cylinder_model();
        let planner = Planner::new(HandModel::sdh(), PlannerParams::default());
        let preds = planner.predict(&s, &grid, &mesh);
        assert_eq!(preds.len(), 54);
        let centroid = Planner::model_centroid(&grid).unwrap();
        assert!((centroid.truncate() - glam::DVec2::new(0.8, 0.0)).length() < 0.01);
        for p in &preds {
            // The splayed proximal links catch the 8 cm cylinder in their V before the
            // palm reaches it, at the same distance for every approach of a round object.
            assert!(
                p.palm_distance > 0.05 && p.palm_distance < 0.09,
                "action {}: palm at {}",
                p.index,
                p.palm_distance
            );
            assert!((p.palm_distance - preds[0].palm_distance).abs() < 0.003);
            if p.valid {
                assert!(
                    p.pad_points.len() >= 2,
                    "action {} touches {:?}",
                    p.index,
                    p.pad_points
                );
                for q in &p.pad_points {
                    // On the side or the top cap, or on the unobserved bottom (the model
                    // bulges below the table there, and the planner ignores the table).
                    let r = (q.truncate() - glam::DVec2::new(0.8, 0.0)).length();
                    let side = (r - 0.04).abs();
                    let cap = if r <= 0.04 {
                        (q.z - 0.15).abs()
                    } else {
                        f64::INFINITY
                    };
                    assert!(
                        side.min(cap) < 0.006 || q.z < 0.01,
                        "pad point at r {r}, z {}",
                        q.z
                    );
                }
                assert!(p.variance > 0.0);
            }
        }
        // Heights: centroid ± 1, 3, 5 cm all fit a 15 cm cylinder.
        assert!(preds.iter().all(|p| p.valid));
    }

    #[test]
    fn strategies_pick_untried_valid_actions() {
        let (s, grid, mesh) = cylinder_model();
        let mut planner = Planner::new(HandModel::sdh(), PlannerParams::default());
        let preds = planner.predict(&s, &grid, &mesh);
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        let best = planner.choose(&preds, Strategy::Ordered, &mut rng).unwrap();
        let max = preds.iter().map(|p| p.variance).fold(0.0, f64::max);
        assert_eq!(preds[best].variance, max);
        assert_eq!(
            planner.choose(&preds, Strategy::Exhaustive, &mut rng),
            Some(0)
        );
        for i in 0..54 {
            planner.mark_tried(i);
            if i < 53 {
                let r = planner.choose(&preds, Strategy::Random, &mut rng).unwrap();
                assert!(r > i);
            }
        }
        assert_eq!(planner.choose(&preds, Strategy::Ordered, &mut rng), None);
        assert_eq!("random".parse::<Strategy>(), Ok(Strategy::Random));
        assert!("best".parse::<Strategy>().is_err());
    }
}
