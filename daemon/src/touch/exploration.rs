//! One object's exploration by touch (paper A, Sections III-B–D): the model from the first
//! view, the registration of later views to it (ICP), touches integrated in the first
//! view's frame, and after each update the voxel mean, the descriptors and the predicted
//! value of every action. Pure: the touch daemon and the experiment both drive it.

use glam::{DQuat, DVec3};
use rand::Rng;

use super::TouchError;
use super::descriptor::{Describer, DescriptorParams, ShapeDescriptor};
use super::hand::{HandModel, TouchAction};
use super::icp::{IcpParams, IcpResult, KdTree, icp_to_tree};
use super::marching::ScalarGrid;
use super::planner::{ActionPrediction, Planner, PlannerParams, Strategy};
use super::surface::{ImplicitSurface, SurfaceParams};

/// Everything an exploration is configured by.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ExplorationParams {
    /// The implicit surface.
    pub surface: SurfaceParams,
    /// The action space.
    pub planner: PlannerParams,
    /// The descriptors.
    pub descriptor: DescriptorParams,
    /// Registration of later views.
    pub icp: IcpParams,
}

/// The model after an update.
#[derive(Debug, Clone)]
pub struct ModelState {
    /// The mean on the voxel grid.
    pub grid: ScalarGrid,
    /// Mesh, curvatures, Zernike moments.
    pub descriptor: ShapeDescriptor,
    /// Every action's prediction on this model.
    pub predictions: Vec<ActionPrediction>,
    /// Largest posterior variance over an even subsample of the surface mesh's vertices
    /// ([`VARIANCE_PROBES`] of them; every vertex costs an O(n²) solve).
    pub max_variance: f64,
    /// Time the update took, by stage.
    pub timing: UpdateTiming,
}

/// Points of a later view used to register it to the first (an even subsample).
pub const ICP_SOURCE_POINTS: usize = 1500;

/// Mesh vertices probed for [`ModelState::max_variance`].
pub const VARIANCE_PROBES: usize = 400;

/// Where an update's time went, s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UpdateTiming {
    /// Mean on the voxel grid.
    pub mean_grid: f64,
    /// Marching cubes, curvatures, Zernike moments.
    pub descriptors: f64,
    /// Action predictions (hand against the model, pad variances).
    pub planning: f64,
    /// Variance probes on the mesh.
    pub variance: f64,
}

/// The chosen next touch, in the world frame of the object's current pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NextTouch {
    /// Index into the action grid.
    pub index: usize,
    /// The action (angle turned with the object's registered rotation).
    pub action: TouchAction,
    /// The vertical axis to approach (the model centroid moved with the object), m.
    pub axis: [f64; 2],
    /// The selection score: largest predicted pad variance.
    pub predicted_variance: f64,
}

/// One object's exploration.
pub struct Exploration {
    params: ExplorationParams,
    model: ImplicitSurface,
    planner: Planner,
    describer: Describer,
    /// The first view's points, searched by every registration (built once).
    first_view_tree: KdTree,
    /// Maps the newest view's frame to the first view's: p₀ = q·p + t.
    registration: (DQuat, DVec3),
    last_registration: Option<IcpResult>,
    state: Option<ModelState>,
}

impl Exploration {
    /// Starts from the first (segmented, one-sided) view, camera at `eye`.
    pub fn start(
        cloud: &[DVec3],
        eye: DVec3,
        hand: HandModel,
        params: ExplorationParams,
    ) -> Result<Self, TouchError> {
        let finite: Vec<DVec3> = cloud.iter().copied().filter(|p| p.is_finite()).collect();
        if finite.is_empty() {
            return Err(TouchError::TooFewPoints { got: 0, need: 10 });
        }
        let centroid = finite.iter().sum::<DVec3>() / finite.len() as f64;
        let model = ImplicitSurface::from_visual(&finite, centroid - eye, params.surface.clone())?;
        Ok(Self {
            planner: Planner::new(hand, params.planner.clone()),
            describer: Describer::new(params.descriptor.clone()),
            model,
            first_view_tree: KdTree::new(&finite),
            registration: (DQuat::IDENTITY, DVec3::ZERO),
            last_registration: None,
            state: None,
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ExplorationParams {
        &self.params
    }

    /// The implicit surface.
    pub fn model(&self) -> &ImplicitSurface {
        &self.model
    }

    /// The planner (action grid, tried actions).
    pub fn planner(&self) -> &Planner {
        &self.planner
    }

    /// The describer (for distances between descriptors).
    pub fn describer(&self) -> &Describer {
        &self.describer
    }

    /// The model after the last [`Self::update`].
    pub fn state(&self) -> Option<&ModelState> {
        self.state.as_ref()
    }

    /// The last registration result.
    pub fn last_registration(&self) -> Option<&IcpResult> {
        self.last_registration.as_ref()
    }

    /// Registers a later view (taken after `touch` touches) to the first one by trimmed ICP,
    /// starting from the previous registration (paper A, Section III-C: "registering the
    /// stereo vision point clouds … before and after a touch using the Iterative Closest
    /// Point algorithm and transforming new measurements back to the original frame").
    pub fn register_view(&mut self, cloud: &[DVec3], touch: u32) -> Result<&IcpResult, TouchError> {
        let finite: Vec<DVec3> = cloud.iter().copied().filter(|p| p.is_finite()).collect();
        // A rigid motion is over-determined by far fewer points than a view has: an even
        // subsample of the source keeps ICP's cost per view small.
        let stride = finite.len().div_ceil(ICP_SOURCE_POINTS).max(1);
        let source: Vec<DVec3> = finite.iter().step_by(stride).copied().collect();
        let result = icp_to_tree(
            &source,
            &self.first_view_tree,
            self.registration,
            &self.params.icp,
        )
        .map_err(|source| TouchError::Registration { touch, source })?;
        self.registration = (result.rotation, result.translation);
        Ok(self.last_registration.insert(result))
    }

    /// Maps a point of the newest view's frame into the model frame.
    pub fn to_model_frame(&self, p: DVec3) -> DVec3 {
        self.registration.0 * p + self.registration.1
    }

    /// Maps a point of the model frame into the newest view's frame (where the object is).
    pub fn to_world_frame(&self, p: DVec3) -> DVec3 {
        self.registration.0.inverse() * (p - self.registration.1)
    }

    /// Integrates one touch: its contacts (world frame, the object where the newest view
    /// saw it) are brought to the model frame and appended incrementally. `action` marks
    /// the grid action as tried. Returns the points added after thinning.
    pub fn add_touch(
        &mut self,
        action: Option<usize>,
        contacts: &[DVec3],
    ) -> Result<usize, TouchError> {
        if let Some(i) = action {
            self.planner.mark_tried(i);
        }
        let mapped: Vec<DVec3> = contacts.iter().map(|p| self.to_model_frame(*p)).collect();
        self.model.add_touch(&mapped)
    }

    /// Recomputes the voxel mean, the descriptors, the vertex variances and every
    /// action's prediction.
    pub fn update(&mut self) -> Result<&ModelState, TouchError> {
        self.update_with(true)
    }

    /// As [`Self::update`] without the action predictions and the variance probes (for
    /// runs that choose touches without the model: `max_variance` is NaN, and
    /// [`Self::next_touch`] has nothing to choose from; use [`Self::touch_at`]).
    pub fn update_descriptors(&mut self) -> Result<&ModelState, TouchError> {
        self.update_with(false)
    }

    fn update_with(&mut self, plan: bool) -> Result<&ModelState, TouchError> {
        let clock = std::time::Instant::now();
        let grid = self.model.mean_grid();
        let t_grid = clock.elapsed().as_secs_f64();
        let descriptor = self.describer.describe(&grid)?;
        let t_desc = clock.elapsed().as_secs_f64();
        let predictions = if plan {
            self.planner.predict(&self.model, &grid, &descriptor.mesh)
        } else {
            Vec::new()
        };
        let t_plan = clock.elapsed().as_secs_f64();
        let max_variance = if plan {
            let verts = &descriptor.mesh.vertices;
            let stride = verts.len().div_ceil(VARIANCE_PROBES).max(1);
            let probes: Vec<DVec3> = verts.iter().step_by(stride).copied().collect();
            self.model
                .variances(&probes)
                .into_iter()
                .chain(predictions.iter().map(|p| p.variance))
                .fold(0.0, f64::max)
        } else {
            f64::NAN
        };
        let t_var = clock.elapsed().as_secs_f64();
        Ok(self.state.insert(ModelState {
            grid,
            descriptor,
            predictions,
            max_variance,
            timing: UpdateTiming {
                mean_grid: t_grid,
                descriptors: t_desc - t_grid,
                planning: t_plan - t_desc,
                variance: t_var - t_plan,
            },
        }))
    }

    /// Posterior variance at every vertex of the last update's mesh (for pictures like
    /// paper A, Fig. 2; O(n²) per vertex).
    pub fn vertex_variances(&self) -> Vec<f64> {
        self.state
            .as_ref()
            .map(|s| self.model.variances(&s.descriptor.mesh.vertices))
            .unwrap_or_default()
    }

    /// The next touch by `strategy` on the last update's predictions, mapped to where the
    /// object is now; `None` when no valid action is left (or before the first update).
    pub fn next_touch<R: Rng + ?Sized>(
        &self,
        strategy: Strategy,
        rng: &mut R,
    ) -> Option<NextTouch> {
        let state = self.state.as_ref()?;
        let index = self.planner.choose(&state.predictions, strategy, rng)?;
        let mut next = self.touch_at(index)?;
        next.predicted_variance = state.predictions[index].variance;
        Some(next)
    }

    /// Action `index` of the grid around the last update's model centroid, mapped to where
    /// the object is now (`predicted_variance` NaN).
    pub fn touch_at(&self, index: usize) -> Option<NextTouch> {
        let state = self.state.as_ref()?;
        let centroid = Planner::model_centroid(&state.grid)?;
        let planned = *self.planner.actions(centroid).get(index)?;
        let axis = self.to_world_frame(centroid);
        // The object turned by the inverse of the registration's rotation about z.
        let (yaw_axis, yaw) = self.registration.0.inverse().to_axis_angle();
        let turn = if yaw_axis.z >= 0.0 { yaw } else { -yaw };
        Some(NextTouch {
            index,
            action: TouchAction {
                angle: planned.angle + turn,
                height: planned.height,
            },
            axis: [axis.x, axis.y],
            predicted_variance: f64::NAN,
        })
    }
}
