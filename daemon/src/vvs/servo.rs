//! The servoing loop (paper C, Sections III-D and III-E): render at the estimate, match,
//! correct the camera-to-robot pose (and optionally the joint angles) by a damped
//! least-squares step with robust weights, repeat until the correction vanishes.

use glam::{DAffine3, DQuat, DVec3, Vec3};

use super::features::{PointKind, Sampling};
use super::keypoints::{
    DatabaseError, KeypointDatabase, KeypointLocaliser, KeypointParams, KeypointPose,
};
use super::{
    CannyParams, EdgeMap, GrayImage, ModelFeatures, OrientedDistance, PointGrid, VvsError,
};
use crate::model::RobotModel;
use crate::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};

/// The update law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Paper C, Eq. (III-D): δ = −λ·J⁺·e, unweighted.
    PseudoInverse {
        /// Gain λ (0 < λ ≤ 1).
        gain: f64,
    },
    /// Damped least squares with Huber weights (the default): a step is kept only when it
    /// lowers the weighted error for the current matches.
    LevenbergMarquardt,
}

/// How a model surface point finds the observed point its 3-D residual is measured to.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum DepthMatch {
    /// The nearest observed point in 3-D (paper C, Section III-C.2, a 3-D distance
    /// transform): a basin as wide as the search radius. But where the sensor's axial noise
    /// exceeds the spacing of its points (a Kinect at 2 m: σ ≈ 6 mm against 3.3 mm between
    /// pixels), the nearest point is the one whose noise happens to bring it closest, so an
    /// offset of the model shows as a smaller residual than it is (a quarter of it at σ = 6 mm
    /// in the test
    /// `nearest_depth_matches_shrink_an_offset_under_sensor_noise_and_same_pixel_matches_do_not`):
    /// the depth pulls less than its Jacobian says, and the edges' sub-pixel bias wins.
    Nearest,
    /// The observed point on the model point's own pixel (projective association, as dense
    /// RGB-D tracking does): unbiased under axial noise, but only meaningful once the model
    /// lies within a few millimetres of the data.
    SamePixel,
    /// [`Self::Nearest`] until the estimate first converges, then [`Self::SamePixel`] in the
    /// refinement (the default). In `glance experiment vvs` (seeds 1–3) this took Table I's
    /// rotation error from 0.46° / 0.40° to 0.34° / 0.28° (embedded / KUKA iiwa), and the
    /// joint study's observable successes from 42 / 52 to 58 / 60 of 60 (README).
    NearestThenSamePixel,
}

/// [`ServoParams::coarse_search`] for a start from a guess rather than from the last frame's
/// estimate (`glanced` after start-up and after a reset, `glance experiment vvs`): in the
/// convergence study it took 10° starts from 3–4 in 10 runs to 5–7.
pub const COARSE_SEARCH_FROM_GUESS: f32 = 5.0;

/// Settings of the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServoParams {
    /// Iterations at most per frame.
    pub max_iterations: u32,
    /// Edge points sampled per rendering.
    pub edge_points: usize,
    /// Surface (depth) points sampled per rendering; 0 uses 2-D features only.
    pub surface_points: usize,
    /// How the edge and surface points are spread over the links ([`Sampling::PerLink`] for
    /// joint estimation).
    pub sampling: Sampling,
    /// Estimate the joint angles too (one correction per joint).
    pub estimate_joints: bool,
    /// With `estimate_joints`: how many leading joints (e.g. the arm, not the fingers);
    /// `None` for all.
    pub estimated_joints: Option<usize>,
    /// Correct the camera-to-robot pose (off: the pose is known, only joints are estimated,
    /// as in paper C's joint experiment).
    pub estimate_pose: bool,
    /// Prior on the joint corrections: a correction of this many degrees costs as much as a
    /// one-pixel error on every match. Keeps joints the image cannot see (a roll about a
    /// symmetric link, aligned wrist axes) at their measured values.
    pub joint_prior_deg: f64,
    /// The prior's allowance in a frame's first iteration, degrees, doubling every iteration
    /// up to `joint_prior_deg` (∞: `joint_prior_deg` throughout). A start several degrees off
    /// matches partly the wrong edges, and the first Gauss–Newton steps turn those into
    /// jumps of 10–30° along what the image sees weakly (the embedded robot's wrist rolls,
    /// nearly coaxial), which take the rest of the iterations to undo; starting the prior at
    /// about the measured joints' own error holds them back while the matches are poor, and
    /// the allowance is wide again by the end, so the minimum is not moved. In `glance
    /// experiment vvs --seeds 10` (joints off by up to ±5°) 3° took the embedded robot's
    /// observable-joint successes from 184 to 195 of 200, the KUKA iiwa's from 192 to 194.
    pub joint_prior_start_deg: f64,
    /// Refinement: once converged with edges and depth, the estimate goes on with the edge
    /// residuals weighted by this (1: full weight; no refinement unless `depth_match` is
    /// [`DepthMatch::NearestThenSamePixel`]). The edges give the wide basin, but
    /// their minimum is off by a fraction of a pixel: under lighting a curved link darkens
    /// toward its outline and the edge detector's gradient peak moves inward (in the
    /// simulator +0.2 px on the embedded robot and +0.5 px on the KUKA iiwa on average, 0
    /// with flat shading; by how much varies from edge to edge, so no single outline offset
    /// removes it). Depth points have their minimum within 0.2° of the true joints. In
    /// `glance experiment vvs` 0.2 took the KUKA iiwa's rotation error from 0.63° to 0.50° in
    /// fewer iterations (the refinement takes over near the edges' minimum, in place of their
    /// stall iterations); 0.1 and 0.3 gave 0.49° and 0.52°. Without depth points there is
    /// nothing to refine with and the weight is not used.
    pub refine_edge_weight: f64,
    /// How surface points find their observed points ([`DepthMatch`]); with
    /// [`DepthMatch::NearestThenSamePixel`] the estimate is refined after converging even
    /// when `refine_edge_weight` is 1.
    pub depth_match: DepthMatch,
    /// Edge matches farther than this are ignored, px.
    pub edge_search_px: f32,
    /// Depth matches farther than this are ignored, m.
    pub depth_search_m: f32,
    /// Coarse to fine: the first iteration searches this many times farther for edge and
    /// depth matches, the factor shrinking by 0.6 per iteration down to 1 (1: off). For a
    /// start far from the truth, e.g. the configured guess: a rotation of 10° moves the image
    /// of a robot 1.7 m away by up to 90 px, beyond the normal search.
    pub coarse_search: f32,
    /// Weight of a 3-D residual (converted to pixels at its depth) against a 2-D one.
    pub depth_weight: f64,
    /// Huber threshold, px: larger residuals are down-weighted.
    pub huber_px: f64,
    /// Converged when a step rotates less than this, rad…
    pub tol_rotation: f64,
    /// …and translates less than this, m (and moves each joint less than `tol_rotation`).
    pub tol_translation: f64,
    /// The update law.
    pub solver: Solver,
    /// Image edge detector thresholds.
    pub canny: CannyParams,
}

impl Default for ServoParams {
    fn default() -> Self {
        Self {
            max_iterations: 30,
            edge_points: 400,
            surface_points: 400,
            sampling: Sampling::Even,
            estimate_joints: false,
            estimated_joints: None,
            estimate_pose: true,
            joint_prior_deg: 10.0,
            joint_prior_start_deg: 3.0,
            refine_edge_weight: 0.2,
            depth_match: DepthMatch::NearestThenSamePixel,
            edge_search_px: 40.0,
            depth_search_m: 0.08,
            coarse_search: 1.0,
            depth_weight: 1.0,
            huber_px: 3.0,
            tol_rotation: 5e-4,
            tol_translation: 5e-4,
            solver: Solver::LevenbergMarquardt,
            canny: CannyParams::default(),
        }
    }
}

/// One frame's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// Camera-from-robot-base transform.
    pub camera_from_base: DAffine3,
    /// Joint angles used (measured + corrections), rad or m.
    pub joints: Vec<f64>,
    /// Corrections added to the measured joints.
    pub joint_corrections: Vec<f64>,
    /// RMS of the robust-weighted residuals at the end, px.
    pub residual_px: f64,
    /// Iterations run.
    pub iterations: u32,
    /// The last step was below the tolerances, with enough matches.
    pub converged: bool,
    /// Matches with a residual within the Huber threshold over all matches.
    pub inlier_ratio: f64,
    /// Edge and depth matches in the last iteration.
    pub matches: (usize, usize),
    /// Information of the pose (JᵀWJ of the last iteration's matches for the six pose
    /// parameters: rotation vector, then translation, a small motion left-multiplied in the
    /// camera frame as the steps are; row-major, px² per unit²); zero unless converged. What
    /// the frame says about each direction: near zero along a motion the image cannot see.
    pub information: [f64; 36],
}

impl Estimate {
    /// An estimate with room for `dof` joints, for [`Tracker::estimate_into`].
    pub fn with_joints(dof: usize) -> Self {
        Self {
            camera_from_base: DAffine3::IDENTITY,
            joints: vec![0.0; dof],
            joint_corrections: vec![0.0; dof],
            residual_px: f64::INFINITY,
            iterations: 0,
            converged: false,
            inlier_ratio: 0.0,
            matches: (0, 0),
            information: [0.0; 36],
        }
    }
}

/// One match of [`Tracker::residuals_at`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchResidual {
    /// An edge match (else a depth match).
    pub edge: bool,
    /// The residual, px: along the model edge's outward normal (positive: the model's
    /// outline lies outside the image edge), or point to plane at the point's depth.
    pub residual_px: f64,
    /// Where the model point projects, px.
    pub pixel: [f64; 2],
}

/// The estimator's working buffers, sized on the first frame and reused after it, so that a
/// frame allocates nothing once the match count has been seen.
#[derive(Debug, Clone, Default)]
struct Scratch {
    /// Residuals at the current estimate.
    r: Vec<f64>,
    /// Residuals after a trial step, or the + side of a central difference.
    trial: Vec<f64>,
    /// The − side of a central difference.
    minus: Vec<f64>,
    /// Huber weights of `r`.
    weights: Vec<f64>,
    /// Jacobian, column-major (m × np).
    jac: Vec<f64>,
    /// Parameter step of a difference.
    step: Vec<f64>,
    /// Joint angles a residual evaluation uses.
    joints: Vec<f64>,
    /// Joint corrections of the current estimate.
    dq: Vec<f64>,
    /// Normal matrix (np × np, row-major) and right-hand side; the solution goes into `x`.
    a: Vec<f64>,
    b: Vec<f64>,
    x: Vec<f64>,
}

/// A match of the last rendering: the model point, and its target.
#[derive(Debug, Clone, Copy)]
enum Target {
    /// Image edge pixel centre and the rendered edge's normal.
    Edge {
        at: [f64; 2],
        normal: [f64; 2],
        offset: [f64; 2],
    },
    /// Observed point (camera frame) and the model normal (link frame).
    Point(DVec3, DVec3),
}

/// The real image's features and the estimator's buffers; one per camera stream.
#[derive(Debug, Clone)]
pub struct Tracker {
    robot: RobotModel,
    scene: RenderScene,
    camera: PinholeCamera,
    params: ServoParams,
    /// This iteration's factor on the search radii ([`ServoParams::coarse_search`]).
    search_scale: f32,
    raster: Rasterizer,
    target: RenderTarget,
    /// The real image's colour channels.
    channels: [GrayImage; 3],
    edges: EdgeMap,
    distance: OrientedDistance,
    distance_valid: bool,
    grid: PointGrid,
    /// The region `grid` holds this image's points for (camera frame), if it is current.
    grid_region: Option<(Vec3, Vec3)>,
    depth: Vec<u16>,
    depth_scale: f32,
    features: ModelFeatures,
    poses: Vec<DAffine3>,
    camera_from_link: Vec<DAffine3>,
    matches: Vec<(usize, usize, Target)>,
    moved: Vec<DVec3>,
    moved_normals: Vec<DVec3>,
    /// Camera-from-link transforms after a trial step, per link.
    moved_links: Vec<DAffine3>,
    /// The joint angles `poses` was computed for (empty: unknown).
    fk_joints: Vec<f64>,
    scratch: Scratch,
    /// Model keypoints, if a database was given ([`Self::set_keypoints`]).
    keypoints: Option<Box<KeypointLocaliser>>,
    /// The real image's grey levels, for keypoints.
    luma: GrayImage,
    /// This iteration's weight of the keypoint residuals (0: none).
    keypoint_weight: f64,
    /// Whether this iteration is in the refinement (after the first convergence).
    refining: bool,
    /// The second estimate of [`Self::estimate_from_guess`].
    alternative: Estimate,
}

/// The real image a frame is matched against.
#[derive(Debug, Clone, Copy)]
pub struct TrackerInput<'a> {
    /// Interleaved RGB, width × height × 3.
    pub rgb: &'a [u8],
    /// Depth, width × height, in units of `depth_scale` metres, 0 = missing.
    pub depth: &'a [u16],
    /// Metres per depth unit.
    pub depth_scale: f32,
}

impl Tracker {
    /// A tracker of `robot` drawn as `scene` (e.g. its tracking mesh) by `camera`.
    pub fn new(
        robot: RobotModel,
        scene: RenderScene,
        camera: PinholeCamera,
        params: ServoParams,
    ) -> Self {
        let (w, h) = (camera.width, camera.height);
        let n = robot.links.len();
        let mut t = Self {
            raster: Rasterizer::new(&scene),
            target: RenderTarget::new(&camera),
            channels: std::array::from_fn(|_| GrayImage::new(w, h)),
            edges: EdgeMap::new(w, h),
            distance: OrientedDistance::new(w, h),
            distance_valid: false,
            grid: PointGrid::new(),
            grid_region: None,
            depth: vec![0; (w * h) as usize],
            depth_scale: 0.001,
            features: ModelFeatures::default(),
            poses: vec![DAffine3::IDENTITY; n],
            camera_from_link: vec![DAffine3::IDENTITY; n],
            matches: Vec::new(),
            moved: Vec::new(),
            moved_normals: Vec::new(),
            moved_links: vec![DAffine3::IDENTITY; n],
            fk_joints: Vec::with_capacity(robot.dof()),
            scratch: Scratch::default(),
            keypoints: None,
            luma: GrayImage::new(1, 1),
            keypoint_weight: 0.0,
            refining: false,
            alternative: Estimate::with_joints(0),
            search_scale: 1.0,
            robot,
            scene,
            camera,
            params,
        };
        t.reserve();
        t
    }

    /// Sizes every per-frame buffer for the largest frame the settings allow: a contour
    /// candidate and an observed point per pixel, `edge_points + surface_points` matches,
    /// 6 + dof parameters.
    fn reserve(&mut self) {
        let pixels = (self.camera.width * self.camera.height) as usize;
        let m = self.params.edge_points + self.params.surface_points;
        let np = 6 + self.robot.dof();
        self.grid.reserve(pixels);
        self.features.reserve(pixels, m, self.robot.links.len());
        let grow = |v: &mut Vec<f64>, n: usize| v.reserve(n.saturating_sub(v.len()));
        let s = &mut self.scratch;
        for v in [&mut s.r, &mut s.trial, &mut s.minus, &mut s.weights] {
            grow(v, m);
        }
        grow(&mut s.jac, m * np);
        for v in [&mut s.step, &mut s.b, &mut s.x, &mut s.joints, &mut s.dq] {
            grow(v, np);
        }
        grow(&mut s.a, np * np);
        self.matches.reserve(m.saturating_sub(self.matches.len()));
        self.moved.reserve(m.saturating_sub(self.moved.len()));
        self.moved_normals
            .reserve(m.saturating_sub(self.moved_normals.len()));
    }

    /// Gives the tracker a keypoint database of its robot: [`Self::locate_from_keypoints`]
    /// then finds the pose far from the truth, and the next estimate on the same image
    /// uses the keypoint matches as residuals too.
    /// An error when the database is another robot's or its descriptors are not those of
    /// `params`' detector.
    pub fn set_keypoints(
        &mut self,
        db: KeypointDatabase,
        params: KeypointParams,
    ) -> Result<(), DatabaseError> {
        if db.robot != self.robot.name || db.links != self.robot.links.len() {
            return Err(DatabaseError::WrongRobot {
                path: "the keypoint database given".into(),
                built_for: db.robot,
                built_links: db.links,
                robot: self.robot.name.clone(),
                links: self.robot.links.len(),
            });
        }
        let loc = KeypointLocaliser::new(db, &self.camera, params)?;
        self.luma = GrayImage::new(self.camera.width, self.camera.height);
        self.keypoints = Some(Box::new(loc));
        Ok(())
    }

    /// Whether a keypoint database was given.
    pub fn has_keypoints(&self) -> bool {
        self.keypoints.is_some()
    }

    /// The camera pose from the image's keypoints matched at the rough estimate `guess`
    /// with joints `q` (RANSAC PnP; paper C, Section III-C.3); its inlier matches become
    /// residuals of the later estimates on this image (until [`Self::set_image`]), and
    /// [`Self::rendering`] is left at `guess`. `None` without a database or when too few matches agree.
    pub fn locate_from_keypoints(&mut self, guess: DAffine3, q: &[f64]) -> Option<KeypointPose> {
        let loc = self.keypoints.as_mut()?;
        if q.len() != self.robot.dof() {
            return None;
        }
        let [r, g, b] = &self.channels;
        self.luma.set_luma_from_channels([r, g, b]);
        self.robot
            .forward_kinematics_into(q, DAffine3::IDENTITY, &mut self.poses);
        self.fk_joints.clear();
        self.fk_joints.extend_from_slice(q);
        // Only round the robot as drawn at the guess, grown by the matcher's reach: the
        // table, the object and the background give no matches, only work.
        self.raster.render(
            &self.scene,
            &self.poses,
            &guess,
            &self.camera,
            &mut self.target,
        );
        let reach = (loc.params().matching.max_pixel_distance.ceil() as u32).saturating_add(16);
        let (w, h) = (self.camera.width, self.camera.height);
        let region = self.target.drawn_bounds().map(|[u0, u1, v0, v1]| {
            [
                u0.saturating_sub(reach),
                u1.saturating_add(reach).min(w.saturating_sub(1)),
                v0.saturating_sub(reach),
                v1.saturating_add(reach).min(h.saturating_sub(1)),
            ]
        });
        loc.locate(&self.luma, region, &self.poses, guess, &self.camera)
    }

    /// An estimate from a rough guess (start-up, a lost track): servoing from `guess`, and,
    /// with a keypoint database, from the keypoints' pose too ([`Self::locate_from_keypoints`]);
    /// the better of the two ends in `out` (converged first, then the lower residual with at
    /// least 80 % of the other's matches). Returns the keypoints' pose if there was one, and
    /// whether the estimate came from it.
    pub fn estimate_from_guess(
        &mut self,
        guess: DAffine3,
        q: &[f64],
        out: &mut Estimate,
    ) -> Result<Option<(KeypointPose, bool)>, VvsError> {
        if let Some(k) = &mut self.keypoints {
            k.clear();
        }
        self.estimate_into(guess, q, out)?;
        let Some(kp) = self.locate_from_keypoints(guess, q) else {
            if self.keypoints.is_some() {
                self.render_estimate(out);
            }
            return Ok(None);
        };
        let mut other = std::mem::replace(&mut self.alternative, Estimate::with_joints(0));
        if other.joints.len() != q.len() {
            other = Estimate::with_joints(q.len());
        }
        self.estimate_into(kp.camera_from_base, q, &mut other)?;
        let matches = |e: &Estimate| (e.matches.0 + e.matches.1) as f64;
        let better = match (other.converged, out.converged) {
            (true, false) => true,
            (false, true) => false,
            _ => other.residual_px < out.residual_px && matches(&other) >= 0.8 * matches(out),
        };
        if better {
            std::mem::swap(out, &mut other);
        } else {
            self.render_estimate(out);
        }
        self.alternative = other;
        Ok(Some((kp, better)))
    }

    /// Renders at `e`, so that [`Self::rendering`] shows the estimate returned, not the last
    /// one tried.
    fn render_estimate(&mut self, e: &Estimate) {
        self.robot
            .forward_kinematics_into(&e.joints, DAffine3::IDENTITY, &mut self.poses);
        self.fk_joints.clear();
        self.fk_joints.extend_from_slice(&e.joints);
        self.raster.render(
            &self.scene,
            &self.poses,
            &e.camera_from_base,
            &self.camera,
            &mut self.target,
        );
    }

    /// The settings.
    pub fn params(&self) -> &ServoParams {
        &self.params
    }

    /// Changes the settings.
    pub fn set_params(&mut self, params: ServoParams) {
        self.params = params;
        self.reserve();
    }

    /// The image edges of the last frame, in the region round the robot of its last
    /// estimate (none before its first estimate).
    pub fn edge_map(&self) -> &EdgeMap {
        &self.edges
    }

    /// The rendering at the last estimate.
    pub fn rendering(&self) -> &RenderTarget {
        &self.target
    }

    /// The camera.
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// The robot.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }

    /// Takes the real image: its colour channels (whose Canny edges and eight distance
    /// transforms the first rendering computes, over the region round the robot) and the
    /// depth image for the 3-D matches.
    pub fn set_image(&mut self, input: TrackerInput<'_>) -> Result<(), VvsError> {
        let n = (self.camera.width * self.camera.height) as usize;
        if input.rgb.len() != 3 * n || input.depth.len() != n {
            let got_w = (input.depth.len() as u32)
                .checked_div(self.camera.height)
                .unwrap_or(0);
            return Err(VvsError::WrongSize {
                got_w,
                got_h: self.camera.height,
                want_w: self.camera.width,
                want_h: self.camera.height,
            });
        }
        for (c, image) in self.channels.iter_mut().enumerate() {
            image.set_channel_from_rgb(input.rgb, c);
        }
        // The edges and their distance transforms wait for the first rendering, which says
        // where to look: only round the robot, a fraction of the frame.
        self.distance_valid = false;
        self.grid_region = None;
        if let Some(k) = &mut self.keypoints {
            k.clear();
        }
        self.depth.copy_from_slice(input.depth);
        self.depth_scale = input.depth_scale;
        Ok(())
    }

    /// Parameters: the pose twist (6), then the estimated joints.
    fn parameter_count(&self) -> usize {
        6 + self.estimated_joint_count()
    }

    /// Joints with a correction among the parameters.
    fn estimated_joint_count(&self) -> usize {
        let dof = self.robot.dof();
        if self.params.estimate_joints {
            self.params.estimated_joints.unwrap_or(dof).min(dof)
        } else {
            0
        }
    }

    /// Estimates the pose for the image given by [`Self::set_image`], starting from
    /// `camera_from_base` with the measured joint angles `q`.
    pub fn estimate(
        &mut self,
        camera_from_base: DAffine3,
        q: &[f64],
    ) -> Result<Estimate, VvsError> {
        let mut out = Estimate::with_joints(q.len());
        self.estimate_into(camera_from_base, q, &mut out)?;
        Ok(out)
    }

    /// [`Self::estimate`] into `out`, reusing its joint vectors: after the first frames have
    /// sized the buffers, a frame allocates nothing (the tracker's hot path).
    pub fn estimate_into(
        &mut self,
        camera_from_base: DAffine3,
        q: &[f64],
        out: &mut Estimate,
    ) -> Result<(), VvsError> {
        if q.len() != self.robot.dof() {
            return Err(VvsError::WrongJointCount {
                got: q.len(),
                want: self.robot.dof(),
            });
        }
        // The buffers leave `self` for the frame so that `&mut self` methods can fill them.
        let mut s = std::mem::take(&mut self.scratch);
        self.servo(camera_from_base, q, out, &mut s);
        self.scratch = s;
        Ok(())
    }

    fn servo(
        &mut self,
        camera_from_base: DAffine3,
        q: &[f64],
        out: &mut Estimate,
        s: &mut Scratch,
    ) {
        let np = self.parameter_count();
        let nj = self.estimated_joint_count();
        let mut pose = camera_from_base;
        self.refining = false;
        let refine = self.params.surface_points > 0
            && (self.params.refine_edge_weight < 1.0
                || self.params.depth_match == DepthMatch::NearestThenSamePixel);
        s.dq.clear();
        s.dq.resize(q.len(), 0.0);
        out.joints.clear();
        out.joints.extend_from_slice(q);
        out.camera_from_base = pose;
        out.residual_px = f64::INFINITY;
        out.iterations = 0;
        out.converged = false;
        out.inlier_ratio = 0.0;
        out.matches = (0, 0);
        out.information = [0.0; 36];
        self.build_grid(pose, q);
        let mut lambda = 1e-3;
        // With noisy data the matches shift by a pixel from one rendering to the next, and the
        // steps stay small without falling below tolerance, the residual going up and down
        // by several per cent round the noise floor as edge matches come and go: count the
        // iterations that take small steps without bettering the best residual so far.
        let mut stalled = 0;
        // Keypoints guide the first iterations only: once the estimate settles with them, it
        // goes on without (their model positions, from renders, are less exact than edges).
        let mut keypoints_done = false;
        let mut best_residual = f64::INFINITY;
        let k_huber = self.params.huber_px;
        let cost = |res: &[f64]| -> f64 { res.iter().map(|&e| huber_rho(e, k_huber)).sum() };
        for it in 0..self.params.max_iterations {
            out.iterations = it + 1;
            self.search_scale = (self.params.coarse_search * 0.6f32.powi(it as i32)).max(1.0);
            self.keypoint_weight = match &self.keypoints {
                // Never in the last iteration: the estimate returned is the edges' and depth's.
                Some(k)
                    if !keypoints_done
                        && it + 1 < self.params.max_iterations
                        && !k.correspondences().is_empty() =>
                {
                    let w = k.params().weight * 0.5f64.powi(it as i32);
                    if w >= 0.1 { w } else { 0.0 }
                }
                _ => 0.0,
            };
            for (j, d) in out.joints.iter_mut().zip(q.iter().zip(&s.dq)) {
                *j = d.0 + d.1;
            }
            self.render_and_match(pose, &out.joints);
            let m = self.residual_count();
            out.matches = self.match_counts();
            if m < 3 * np {
                out.converged = false;
                break; // too few matches: the estimate is lost
            }
            // Residuals and the numeric Jacobian (central differences) with the matches fixed.
            self.residuals_into(pose, q, &s.dq, &NO_STEP, &mut s.joints, &mut s.r);
            self.jacobian_into(pose, q, np, s);
            s.weights.clear();
            s.weights
                .extend(s.r.iter().map(|&e| huber_weight(e, self.params.huber_px)));
            let c0 = cost(&s.r);
            out.residual_px =
                (s.r.iter()
                    .zip(&s.weights)
                    .map(|(e, w)| w * e * e)
                    .sum::<f64>()
                    / m as f64)
                    .sqrt();
            let bettered = out.residual_px < 0.95 * best_residual;
            best_residual = best_residual.min(out.residual_px);
            out.inlier_ratio =
                s.r.iter()
                    .filter(|e| e.abs() <= self.params.huber_px)
                    .count() as f64
                    / m as f64;
            let pose_fixed = !self.params.estimate_pose;
            let accepted = match self.params.solver {
                Solver::PseudoInverse { gain } => {
                    s.weights.fill(1.0);
                    let ok = solve_normal(s, m, np, 0.0, pose_fixed, 0.0);
                    if ok {
                        s.x.iter_mut().for_each(|x| *x *= gain);
                    }
                    ok
                }
                Solver::LevenbergMarquardt => {
                    // μ: one pixel² per match for a correction of the prior's allowance
                    // this iteration (`joint_prior_start_deg`, doubling to `joint_prior_deg`).
                    let allowance = self
                        .params
                        .joint_prior_deg
                        .min(self.params.joint_prior_start_deg * 2f64.powi(it.min(60) as i32));
                    let weight = m as f64 / allowance.to_radians().powi(2);
                    let c0 = c0 + prior_cost(weight, &s.dq, &[]);
                    let mut accepted = false;
                    for _ in 0..6 {
                        if !solve_normal(s, m, np, lambda, pose_fixed, weight) {
                            lambda *= 10.0;
                            continue;
                        }
                        self.residuals_into(pose, q, &s.dq, &s.x, &mut s.joints, &mut s.trial);
                        if cost(&s.trial) + prior_cost(weight, &s.dq, &s.x[6..]) < c0 {
                            lambda = (lambda / 3.0).max(1e-7);
                            accepted = true;
                            break;
                        }
                        lambda *= 4.0;
                    }
                    accepted
                }
            };
            if !accepted {
                if self.keypoint_weight > 0.0 {
                    keypoints_done = true;
                    lambda = 1e-3; // a new cost: the damping starts afresh
                    continue;
                }
                // No step lowers the error for these matches: at a minimum.
                if refine && !self.refining {
                    self.start_refinement();
                    stalled = 0;
                    best_residual = f64::INFINITY; // a new cost: edges weighted down
                    lambda = 1e-3;
                    continue;
                }
                out.converged = true;
                break;
            }
            let delta = &s.x;
            pose = apply_pose_step(delta, pose);
            for (d, st) in s.dq.iter_mut().zip(&delta[6..6 + nj]) {
                *d += st;
            }
            let rot = DVec3::new(delta[0], delta[1], delta[2]).length();
            let tr = DVec3::new(delta[3], delta[4], delta[5]).length();
            let jmax = delta[6..6 + nj].iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let small = |k: f64| {
                rot < k * self.params.tol_rotation
                    && tr < k * self.params.tol_translation
                    && jmax < k * self.params.tol_rotation
            };
            // Three small steps in a row that do not better the best residual by 5 %:
            // converged to the noise level of the data.
            stalled = if small(10.0) && !bettered {
                stalled + 1
            } else {
                0
            };
            tracing::debug!(
                iteration = it,
                residual_px = out.residual_px,
                rotation = rot,
                translation = tr,
                edges = out.matches.0,
                depth = out.matches.1,
                "vvs step"
            );
            // Near the edges' minimum (a step within ten times the tolerance) the refinement
            // takes over: the edges' own stall iterations would be spent on a minimum that the
            // refinement leaves anyway. (Every stop below needs such a step, so the refinement
            // always starts here, or above when no step is accepted.)
            if refine && !self.refining && self.keypoint_weight == 0.0 && small(10.0) {
                self.start_refinement();
                stalled = 0;
                best_residual = f64::INFINITY; // a new cost: edges weighted down
                lambda = 1e-3;
                continue;
            }
            // The refinement starts near its own minimum: one step within four times the
            // tolerance ends it. (Depth on the model points' own pixels shows the sensor's
            // noise in full, so its steps jitter more than the nearest points' did; in
            // `glance experiment vvs --seeds 3` 4× against 2× cost 1–1.5 fewer iterations per
            // run for the same errors, 0.34° / 0.28°, and the same joint study.)
            let refined = self.refining && small(4.0);
            if small(1.0) || stalled >= 3 || refined {
                if self.keypoint_weight > 0.0 {
                    keypoints_done = true;
                    stalled = 0;
                    best_residual = f64::INFINITY; // a new cost, without the keypoints
                    lambda = 1e-3;
                    continue;
                }
                out.converged = true;
                break;
            }
        }
        for (j, d) in out.joints.iter_mut().zip(q.iter().zip(&s.dq)) {
            *j = d.0 + d.1;
        }
        self.search_scale = 1.0;
        self.keypoint_weight = 0.0;
        out.camera_from_base = pose;
        out.joint_corrections.clear();
        out.joint_corrections.extend_from_slice(&s.dq);
        self.refining = false;
        if !out.residual_px.is_finite() {
            out.converged = false;
        }
        if out.converged && self.params.estimate_pose {
            let m = s.weights.len();
            for p in 0..6 {
                for q in 0..=p {
                    let (jp, jq) = (&s.jac[p * m..(p + 1) * m], &s.jac[q * m..(q + 1) * m]);
                    let h = (0..m).map(|i| jp[i] * s.weights[i] * jq[i]).sum::<f64>();
                    out.information[p * 6 + q] = h;
                    out.information[q * 6 + p] = h;
                }
            }
        }
    }

    /// Enters the refinement: edges weighted down, and surface points matched on their own
    /// pixel where [`ServoParams::depth_match`] says so.
    fn start_refinement(&mut self) {
        self.refining = true;
    }

    /// This iteration's weight of the edge residuals (1 but in the refinement).
    fn edge_weight(&self) -> f64 {
        if self.refining {
            self.params.refine_edge_weight.clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// The depth association of this iteration.
    fn depth_match(&self) -> DepthMatch {
        match self.params.depth_match {
            DepthMatch::NearestThenSamePixel if self.refining => DepthMatch::SamePixel,
            DepthMatch::NearestThenSamePixel => DepthMatch::Nearest,
            m => m,
        }
    }

    /// The observed point on the pixel that `x` (camera frame) projects to, if that pixel has
    /// depth.
    fn observed_on_pixel(&self, x: DVec3) -> Option<DVec3> {
        let (u, v) = project(&self.camera, x);
        if u < 0.0 || v < 0.0 || u >= self.camera.width as f64 || v >= self.camera.height as f64 {
            return None;
        }
        let (u, v) = (u as u32, v as u32);
        let d = self.depth[(v * self.camera.width + u) as usize];
        (d != 0).then(|| {
            self.camera
                .back_project(u, v, d as f32 * self.depth_scale)
                .as_dvec3()
        })
    }

    /// The numeric Jacobian (central differences, paper C Section III-E) of the current
    /// matches' residuals with respect to the pose twist and the joint corrections, into
    /// `s.jac` (column-major, m × np), at joints `q + s.dq`.
    fn jacobian_into(&mut self, pose: DAffine3, q: &[f64], np: usize, s: &mut Scratch) {
        let m = self.residual_count();
        let h = 1e-4;
        s.jac.clear();
        s.jac.resize(m * np, 0.0);
        s.step.clear();
        s.step.resize(np, 0.0);
        for k in 0..np {
            s.step[k] = h;
            self.residuals_into(pose, q, &s.dq, &s.step, &mut s.joints, &mut s.trial);
            s.step[k] = -h;
            self.residuals_into(pose, q, &s.dq, &s.step, &mut s.joints, &mut s.minus);
            s.step[k] = 0.0;
            for (i, col) in s.jac[k * m..(k + 1) * m].iter_mut().enumerate() {
                *col = (s.trial[i] - s.minus[i]) / (2.0 * h);
            }
        }
    }

    /// One iteration's linearisation at `camera_from_base` and joints `q`, for checks and
    /// tuning: renders and matches there, and returns the robust cost ½Σρ(r) per match and
    /// its gradient with respect to the parameters (pose twist in the camera frame, then
    /// joints if estimated), from the numeric Jacobian with the matches fixed. `None` with too
    /// few matches. Call [`Self::set_image`] first.
    pub fn cost_gradient(
        &mut self,
        camera_from_base: DAffine3,
        q: &[f64],
    ) -> Option<(f64, Vec<f64>)> {
        let (s, m, np) = self.linearised(camera_from_base, q)?;
        let k = self.params.huber_px;
        let r = &s.r;
        let cost = r.iter().map(|&e| huber_rho(e, k)).sum::<f64>() / m as f64;
        // dρ/dr = w(r)·r for the Huber function.
        let grad = (0..np)
            .map(|p| {
                (0..m)
                    .map(|i| huber_weight(r[i], k) * r[i] * s.jac[p * m + i])
                    .sum::<f64>()
                    / m as f64
            })
            .collect();
        self.scratch = s;
        Some((cost, grad))
    }

    /// How well this image fixes each estimated joint at `camera_from_base` and joints `q`
    /// (e.g. the truth, in an experiment): the Cramér–Rao bound, in radians, of each joint's
    /// correction for matches with one pixel of noise — √((JᵀJ)⁻¹)ⱼⱼ, the pose free or fixed as
    /// the parameters say. A joint seen only through a symmetric link (a flange roll) or one
    /// coaxial with another (a wrist or shoulder near its singularity) has a bound of degrees
    /// or infinity: no estimator can fix it from this image. `None` with too few matches or
    /// without joint estimation. Allocates; call [`Self::set_image`] first.
    pub fn joint_bounds(&mut self, camera_from_base: DAffine3, q: &[f64]) -> Option<Vec<f64>> {
        if self.parameter_count() == 6 {
            return None;
        }
        let (s, m, np) = self.linearised(camera_from_base, q)?;
        // The parameters the estimator corrects: the joints, and the pose unless it is fixed.
        let first = if self.params.estimate_pose { 0 } else { 6 };
        let n = np - first;
        let col = |p: usize| &s.jac[(first + p) * m..(first + p + 1) * m];
        let mut info = vec![0.0; n * n];
        for p in 0..n {
            for r in 0..n {
                info[p * n + r] = col(p).iter().zip(col(r)).map(|(a, b)| a * b).sum();
            }
        }
        self.scratch = s;
        // A joint the image does not see at all (its links hidden or out of view) leaves the
        // information singular; a ridge far below any seen joint's information keeps the
        // others' bounds (the hidden joint's comes out as thousands of degrees).
        let ridge = 1e-12 * (0..n).map(|p| info[p * n + p]).fold(0.0, f64::max);
        for p in 0..n {
            info[p * n + p] += ridge;
        }
        // Diagonal of the inverse, one unit column at a time (n ≤ 22).
        let bounds = (0..n)
            .map(|k| {
                let mut a = info.clone();
                let mut x = vec![0.0; n];
                x[k] = 1.0;
                if cholesky_solve(&mut a, n, &mut x) && x[k] > 0.0 {
                    x[k].sqrt()
                } else {
                    f64::INFINITY
                }
            })
            .skip(6 - first)
            .take(self.estimated_joint_count())
            .collect();
        Some(bounds)
    }

    /// Renders and matches at `camera_from_base` and joints `q` and linearises there: the
    /// scratch (taken out of the tracker; the caller puts it back) with the residuals and the
    /// numeric Jacobian, the residual count m and the parameter count. `None` with too few
    /// matches.
    fn linearised(
        &mut self,
        camera_from_base: DAffine3,
        q: &[f64],
    ) -> Option<(Scratch, usize, usize)> {
        let np = self.parameter_count();
        self.build_grid(camera_from_base, q);
        self.render_and_match(camera_from_base, q);
        let m = self.residual_count();
        if m < 3 * np {
            return None;
        }
        let mut s = std::mem::take(&mut self.scratch);
        self.uncorrected_residuals(camera_from_base, q, &mut s);
        self.jacobian_into(camera_from_base, q, np, &mut s);
        Some((s, m, np))
    }

    /// Residuals of the current matches at `camera_from_base` and the measured joints `q`
    /// (no correction) into `s.r`; `s.dq` is reset to zero.
    fn uncorrected_residuals(&mut self, camera_from_base: DAffine3, q: &[f64], s: &mut Scratch) {
        s.dq.clear();
        s.dq.resize(q.len(), 0.0);
        self.residuals_into(
            camera_from_base,
            q,
            &s.dq,
            &NO_STEP,
            &mut s.joints,
            &mut s.r,
        );
    }

    /// The robust cost ½Σρ(r) after rendering and matching afresh at `camera_from_base`,
    /// normalised per match (so that it does not jump when a match appears or goes).
    pub fn cost_at(&mut self, camera_from_base: DAffine3, q: &[f64]) -> Option<f64> {
        self.build_grid(camera_from_base, q);
        self.render_and_match(camera_from_base, q);
        let m = self.residual_count();
        if m == 0 {
            return None;
        }
        let mut s = std::mem::take(&mut self.scratch);
        self.uncorrected_residuals(camera_from_base, q, &mut s);
        let k = self.params.huber_px;
        let cost = s.r.iter().map(|&e| huber_rho(e, k)).sum::<f64>() / m as f64;
        self.scratch = s;
        Some(cost)
    }

    /// Every match's residual after rendering and matching afresh at `camera_from_base` with
    /// joints `q` (no step): for checking a model and an image against each other, e.g. that
    /// the edges at the true pose are unbiased. Allocates; not for the per-frame path.
    pub fn residuals_at(&mut self, camera_from_base: DAffine3, q: &[f64]) -> Vec<MatchResidual> {
        self.build_grid(camera_from_base, q);
        self.render_and_match(camera_from_base, q);
        let mut s = std::mem::take(&mut self.scratch);
        self.uncorrected_residuals(camera_from_base, q, &mut s);
        let out =
            s.r.iter()
                .zip(&self.matches)
                .map(|(&residual_px, m)| {
                    let f = &self.features.points[m.0];
                    let x = self.camera_from_link[f.link].transform_point3(f.in_link.as_dvec3());
                    let (u, v) = project(&self.camera, x);
                    MatchResidual {
                        edge: matches!(m.2, Target::Edge { .. }),
                        residual_px,
                        pixel: [u, v],
                    }
                })
                .collect();
        self.scratch = s;
        out
    }

    /// The observed cloud around the robot as rendered at the starting estimate (its camera
    /// frame bounding box grown by the widest depth search plus 4 cm, at least 12 cm). Kept
    /// for further estimates on the same image whose region it covers (a retry, a cost
    /// probe): points outside a region are farther from the robot than any depth search
    /// reaches, so the matches are the same as with a grid built afresh.
    fn build_grid(&mut self, pose: DAffine3, q: &[f64]) {
        self.robot
            .forward_kinematics_into(q, DAffine3::IDENTITY, &mut self.poses);
        self.fk_joints.clear();
        self.fk_joints.extend_from_slice(q);
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for part in &self.scene.parts {
            let m = pose * self.poses[part.link];
            if let Some((a, b)) = self.scene.meshes()[part.mesh].bounds() {
                for k in 0..8 {
                    let c = Vec3::new(
                        if k & 1 == 0 { a.x } else { b.x },
                        if k & 2 == 0 { a.y } else { b.y },
                        if k & 4 == 0 { a.z } else { b.z },
                    );
                    let p = m.transform_point3(part.origin.transform_point3(c).as_dvec3());
                    lo = lo.min(p.as_vec3());
                    hi = hi.max(p.as_vec3());
                }
            }
        }
        // Room for the widest depth search of the frame.
        let margin = Vec3::splat(
            0.12f32.max(self.params.depth_search_m * self.params.coarse_search.max(1.0) + 0.04),
        );
        let needed = (lo - margin, hi + margin);
        if let Some((a, b)) = self.grid_region
            && needed.0.cmpge(a).all()
            && needed.1.cmple(b).all()
        {
            return;
        }
        // A little more than needed, so that an estimate starting a few centimetres away
        // on the same image finds its region covered.
        let region = (needed.0 - Vec3::splat(0.03), needed.1 + Vec3::splat(0.03));
        self.grid.build(
            &self.camera,
            &self.depth,
            self.depth_scale,
            1,
            region,
            0.015,
        );
        self.grid_region = Some(region);
    }

    fn render_and_match(&mut self, pose: DAffine3, q: &[f64]) {
        self.robot
            .forward_kinematics_into(q, DAffine3::IDENTITY, &mut self.poses);
        self.fk_joints.clear();
        self.fk_joints.extend_from_slice(q);
        for (c, p) in self.camera_from_link.iter_mut().zip(&self.poses) {
            *c = pose * *p;
        }
        self.raster.render(
            &self.scene,
            &self.poses,
            &pose,
            &self.camera,
            &mut self.target,
        );
        self.update_distance();
        let surface = self.params.surface_points;
        self.features.sample(
            &self.target,
            &self.camera,
            &self.camera_from_link,
            self.params.edge_points,
            surface,
            self.params.sampling,
        );
        self.matches.clear();
        let depth_match = self.depth_match();
        let (w, h) = (self.camera.width as f64, self.camera.height as f64);
        for (k, f) in self.features.points.iter().enumerate() {
            let x = self.camera_from_link[f.link].transform_point3(f.in_link.as_dvec3());
            if x.z <= self.camera.near as f64 {
                continue;
            }
            match f.kind {
                PointKind::Edge {
                    bin,
                    normal,
                    offset,
                } => {
                    let (u, v) = project(&self.camera, x);
                    if u < 0.0 || v < 0.0 || u >= w || v >= h {
                        continue;
                    }
                    if let Some((eu, ev)) = self.distance.nearest(bin as usize, u as u32, v as u32)
                    {
                        let sp = self.edges.subpixel[(ev * self.camera.width + eu) as usize];
                        let at = [
                            eu as f64 + 0.5 + sp[0] as f64,
                            ev as f64 + 0.5 + sp[1] as f64,
                        ];
                        let d = ((at[0] - u).powi(2) + (at[1] - v).powi(2)).sqrt();
                        if d <= (self.params.edge_search_px * self.search_scale) as f64 {
                            let normal = [normal.x as f64, normal.y as f64];
                            let offset = [offset.x as f64, offset.y as f64];
                            self.matches
                                .push((k, 1, Target::Edge { at, normal, offset }));
                        }
                    }
                }
                PointKind::Surface { normal } => {
                    if surface == 0 {
                        continue;
                    }
                    let radius = self.params.depth_search_m * self.search_scale;
                    let observed = match depth_match {
                        DepthMatch::SamePixel => self
                            .observed_on_pixel(x)
                            .filter(|p| (*p - x).length() <= radius as f64),
                        _ => self.grid.nearest(x.as_vec3(), radius).map(Vec3::as_dvec3),
                    };
                    if let Some(p) = observed {
                        let n = normal.as_dvec3();
                        self.matches.push((k, 1, Target::Point(p, n)));
                    }
                }
            }
        }
    }

    /// Computes the distance transforms over the rendered robot's box grown by the search
    /// radius and a margin for motion, reaching as far as the search radius, unless the
    /// current ones already cover it.
    fn update_distance(&mut self) {
        let Some([u0, u1, v0, v1]) = self.target.drawn_bounds() else {
            return;
        };
        let r = (self.params.edge_search_px * self.search_scale).ceil() as u32 + 2;
        let (w, h) = (self.camera.width - 1, self.camera.height - 1);
        let [a0, a1, b0, b1] = self.distance.region();
        // Whether the region already holds the box grown by the search radius (clamped to
        // the image, as the region is).
        let covered = self.distance_valid
            && self.distance.reach() >= r
            && u0.saturating_sub(r) >= a0
            && (u1 + r).min(w) <= a1
            && v0.saturating_sub(r) >= b0
            && (v1 + r).min(h) <= b1;
        if covered {
            return;
        }
        let m = r + 16; // room for the estimate to move before recomputing
        let region = [
            u0.saturating_sub(m),
            (u1 + m).min(w),
            v0.saturating_sub(m),
            (v1 + m).min(h),
        ];
        let [cr, cg, cb] = &self.channels;
        self.edges
            .detect_colour_in([cr, cg, cb], self.params.canny, region);
        // Exact within the search radius (and the pixel of slack above), which is all a
        // match may use: the row passes skip the farther seeds.
        self.distance.compute_near(&self.edges, region, r);
        self.distance_valid = true;
    }

    fn residual_count(&self) -> usize {
        self.matches.iter().map(|m| m.1).sum::<usize>() + 2 * self.keypoint_count()
    }

    /// Keypoint correspondences in this iteration's residuals.
    fn keypoint_count(&self) -> usize {
        match &self.keypoints {
            Some(k) if self.keypoint_weight > 0.0 => k.correspondences().len(),
            _ => 0,
        }
    }

    fn match_counts(&self) -> (usize, usize) {
        let e = self
            .matches
            .iter()
            .filter(|m| matches!(m.2, Target::Edge { .. }))
            .count();
        (e, self.matches.len() - e)
    }

    /// Residuals of the current matches after a parameter step `step` (pose twist, then
    /// joint corrections; [`NO_STEP`] for none) from `pose` and joints `q + dq`, into `out`
    /// (`joints` is the buffer for the joint vector).
    fn residuals_into(
        &mut self,
        pose: DAffine3,
        q: &[f64],
        dq: &[f64],
        step: &[f64],
        joints: &mut Vec<f64>,
        out: &mut Vec<f64>,
    ) {
        let moved_pose = apply_pose_step(step, pose);
        let nj = self.estimated_joint_count();
        joints.clear();
        joints.extend((0..q.len()).map(|j| {
            q[j] + dq[j]
                + if j < nj {
                    step.get(6 + j).copied().unwrap_or(0.0)
                } else {
                    0.0
                }
        }));
        // A pose step leaves the joints alone: the link poses of the last evaluation hold
        // (most of the Jacobian's 2·np evaluations are pose steps).
        if self.fk_joints != *joints {
            self.robot
                .forward_kinematics_into(joints, DAffine3::IDENTITY, &mut self.poses);
            self.fk_joints.clear();
            self.fk_joints.extend_from_slice(joints);
        }
        // Each link's camera transform once, not once per point.
        for (c, p) in self.moved_links.iter_mut().zip(&self.poses) {
            *c = moved_pose * *p;
        }
        self.moved.clear();
        self.moved_normals.clear();
        for &(k, _, ref t) in &self.matches {
            let f = &self.features.points[k];
            let m = self.moved_links[f.link];
            self.moved.push(m.transform_point3(f.in_link.as_dvec3()));
            if let Target::Point(_, n) = t {
                self.moved_normals.push(m.transform_vector3(*n));
            }
        }
        out.clear();
        let moved = std::mem::take(&mut self.moved);
        self.push_residuals(&moved, out);
        self.moved = moved;
        // Keypoints (paper C, III-C.3): the detection's distance to the projection of its
        // model point, weighted by this iteration's keypoint weight.
        if let Some(k) = &self.keypoints
            && self.keypoint_weight > 0.0
        {
            let w = self.keypoint_weight.sqrt();
            for c in k.correspondences() {
                let x = self.moved_links[c.link].transform_point3(c.in_link);
                if x.z <= self.camera.near as f64 {
                    out.extend([0.0, 0.0]); // behind the camera: no information
                    continue;
                }
                let (u, v) = project(&self.camera, x);
                out.push(w * (u - c.pixel[0]));
                out.push(w * (v - c.pixel[1]));
            }
        }
    }

    /// The matches' residuals for their model points moved to `points` (the edge residuals
    /// weighted by this iteration's edge weight).
    fn push_residuals(&self, points: &[DVec3], out: &mut Vec<f64>) {
        let mut normals = self.moved_normals.iter();
        let edge_scale = self.edge_weight().sqrt();
        for (x, m) in points.iter().zip(&self.matches) {
            match m.2 {
                Target::Edge { at, normal, offset } => {
                    let (u, v) = project(&self.camera, *x);
                    let (u, v) = (u + offset[0], v + offset[1]);
                    let e = normal[0] * (u - at[0]) + normal[1] * (v - at[1]);
                    out.push(e * edge_scale);
                }
                Target::Point(p, _) => {
                    // Point to plane along the model normal, metres to pixels at the point's
                    // depth so that both kinds weigh alike.
                    let n = normals.next().copied().unwrap_or(DVec3::ZERO);
                    let s = self.params.depth_weight * self.camera.fx as f64 / x.z.max(1e-3);
                    out.push(n.dot(*x - p) * s);
                }
            }
        }
    }
}

/// A parameter step that moves nothing.
const NO_STEP: [f64; 6] = [0.0; 6];

/// Pixel coordinates (continuous) of a camera-frame point.
fn project(c: &PinholeCamera, x: DVec3) -> (f64, f64) {
    (
        c.fx as f64 * x.x / x.z + c.cx as f64 + 0.5,
        c.fy as f64 * x.y / x.z + c.cy as f64 + 0.5,
    )
}

/// Left-multiplies `pose` by the small motion (rotation vector, translation) `step[..6]`,
/// expressed in the camera frame.
pub(super) fn apply_pose_step(step: &[f64], pose: DAffine3) -> DAffine3 {
    let r = DQuat::from_scaled_axis(DVec3::new(step[0], step[1], step[2]));
    DAffine3::from_rotation_translation(r, DVec3::new(step[3], step[4], step[5])) * pose
}

fn huber_weight(e: f64, k: f64) -> f64 {
    let a = e.abs();
    if a <= k { 1.0 } else { k / a }
}

fn huber_rho(e: f64, k: f64) -> f64 {
    let a = e.abs();
    if a <= k {
        0.5 * e * e
    } else {
        k * (a - 0.5 * k)
    }
}

/// The quadratic prior ½μ·|dq + δ|² on the joint corrections after the joint steps `step`
/// (empty: none).
fn prior_cost(weight: f64, dq: &[f64], step: &[f64]) -> f64 {
    let s = |j: usize| dq.get(j).copied().unwrap_or(0.0) + step.get(j).copied().unwrap_or(0.0);
    let n = step.len().max(dq.len());
    0.5 * weight * (0..n).map(|j| s(j).powi(2)).sum::<f64>()
}

/// Solves (JᵀWJ + μI_q + λ·diag(JᵀWJ)) δ = −JᵀW r − μ·dq (the joint prior `mu` on the joint
/// parameters) for `s.jac` (m × n), `s.r`, `s.weights` and `s.dq`, into `s.x`; with
/// `pose_fixed`, the six pose parameters are held at zero. False when the system is singular
/// or the solution not finite.
fn solve_normal(
    s: &mut Scratch,
    m: usize,
    n: usize,
    lambda: f64,
    pose_fixed: bool,
    mu: f64,
) -> bool {
    let (j, r, w) = (&s.jac, &s.r, &s.weights);
    s.a.clear();
    s.a.resize(n * n, 0.0);
    s.b.clear();
    s.b.resize(n, 0.0);
    let a = &mut s.a;
    let b = &mut s.b;
    for p in 0..n {
        let jp = &j[p * m..(p + 1) * m];
        b[p] = -(0..m).map(|i| jp[i] * w[i] * r[i]).sum::<f64>();
        for q in 0..=p {
            let jq = &j[q * m..(q + 1) * m];
            a[p * n + q] = (0..m).map(|i| jp[i] * w[i] * jq[i]).sum::<f64>();
        }
    }
    for p in 6..n {
        a[p * n + p] += mu;
        b[p] -= mu * s.dq.get(p - 6).copied().unwrap_or(0.0);
    }
    for p in 0..n {
        for q in 0..p {
            a[q * n + p] = a[p * n + q];
        }
        a[p * n + p] += lambda * a[p * n + p].max(1e-9) + 1e-12;
    }
    if pose_fixed {
        for p in 0..6.min(n) {
            for q in 0..n {
                a[p * n + q] = 0.0;
                a[q * n + p] = 0.0;
            }
            a[p * n + p] = 1.0;
            b[p] = 0.0;
        }
    }
    s.x.clear();
    s.x.extend_from_slice(b);
    cholesky_solve(a, n, &mut s.x) && s.x.iter().all(|v| v.is_finite())
}

/// Solves `a x = b` in place (`x` holds b on entry) for a symmetric positive definite `a`
/// (n × n, row-major, overwritten by its Cholesky factor). Hand-written rather than faer's
/// solver: the system has at most 6 + 16 unknowns, and faer's factorisation allocates its
/// factor on every call, which the tracker's per-frame path must not. False when `a` is not
/// positive definite.
pub(super) fn cholesky_solve(a: &mut [f64], n: usize, x: &mut [f64]) -> bool {
    for k in 0..n {
        let d = a[k * n + k] - (0..k).map(|i| a[k * n + i].powi(2)).sum::<f64>();
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[k * n + k] = d;
        for i in k + 1..n {
            let v = a[i * n + k] - (0..k).map(|t| a[i * n + t] * a[k * n + t]).sum::<f64>();
            a[i * n + k] = v / d;
        }
    }
    // L y = b, then Lᵀ x = y.
    for i in 0..n {
        let v = x[i] - (0..i).map(|t| a[i * n + t] * x[t]).sum::<f64>();
        x[i] = v / a[i * n + i];
    }
    for i in (0..n).rev() {
        let v = x[i] - (i + 1..n).map(|t| a[t * n + i] * x[t]).sum::<f64>();
        x[i] = v / a[i * n + i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solve_matches_a_known_system_and_refuses_an_indefinite_one() {
        // A = M Mᵀ + I for a fixed M; x known.
        let n = 5;
        let m: Vec<f64> = (0..n * n)
            .map(|i| ((i * 7 % 11) as f64 - 5.0) / 3.0)
            .collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| m[i * n + k] * m[j * n + k]).sum::<f64>()
                    + if i == j { 1.0 } else { 0.0 };
            }
        }
        let x_true = [1.0, -2.0, 0.5, 3.0, -0.25];
        let mut x: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| a[i * n + j] * x_true[j]).sum())
            .collect();
        assert!(cholesky_solve(&mut a, n, &mut x));
        for (g, t) in x.iter().zip(x_true) {
            assert!((g - t).abs() < 1e-10, "{g} vs {t}");
        }
        let mut indefinite = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut indefinite, 2, &mut [1.0, 1.0]));
    }
}
