//! A touch-exploration scene: one object on the table, a fixed camera and the tactile hand,
//! with one random stream, so a run is reproducible from its seed.

use glam::{DVec2, DVec3, Vec3};
use rand::SeedableRng;
use rand::rngs::SmallRng;

use super::objects::{ObjectPose, TouchObject, TouchObjectShape};
use super::touch_sim::{CloudNoise, ShiftNoise, TactileHand, TouchOutcome, camera_cloud};
use glance::touch::hand::TouchAction;

/// Where the object and the camera are.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneLayout {
    /// Object position on the table (x, y), m.
    pub object_xy: [f32; 2],
    /// Object yaw, rad.
    pub object_yaw: f32,
    /// Camera position, m.
    pub eye: Vec3,
    /// Point the camera looks at, m.
    pub target: Vec3,
}

impl Default for SceneLayout {
    /// The object 0.8 m in front of the robot base; a Kinect 1 m away from it, 0.6 m above
    /// the table, looking down at it from one side (paper A, Fig. 1).
    fn default() -> Self {
        Self {
            object_xy: [0.8, 0.0],
            object_yaw: 0.3,
            eye: Vec3::new(-0.1, -0.35, 0.6),
            target: Vec3::new(0.8, 0.0, 0.07),
        }
    }
}

/// The scene and its sensors.
pub struct TouchWorld {
    /// The object (its pose changes when touched).
    pub object: TouchObject,
    /// The hand.
    pub hand: TactileHand,
    /// Camera placement.
    pub layout: SceneLayout,
    /// Camera intrinsics.
    pub intrinsics: glance::render::PinholeCamera,
    /// Depth noise.
    pub noise: CloudNoise,
    rng: SmallRng,
}

impl TouchWorld {
    /// `shape` on the table at `layout`, a Kinect and the SDH-like hand, all noise on.
    pub fn new(shape: TouchObjectShape, layout: SceneLayout, seed: u64) -> Self {
        let pose = ObjectPose::new(layout.object_xy[0], layout.object_xy[1], layout.object_yaw);
        Self {
            object: TouchObject::new(shape, pose),
            hand: TactileHand::default(),
            layout,
            intrinsics: glance::render::PinholeCamera::kinect_640x480(),
            noise: CloudNoise::KINECT,
            rng: SmallRng::seed_from_u64(seed),
        }
    }

    /// The same without the object moving when touched.
    pub fn without_shift(mut self) -> Self {
        self.hand.shift = ShiftNoise::NONE;
        self
    }

    /// Camera position, m.
    pub fn eye(&self) -> DVec3 {
        self.layout.eye.as_dvec3()
    }

    /// A segmented view of the object as it is now, world frame.
    pub fn view(&mut self) -> Vec<DVec3> {
        camera_cloud(
            &self.object,
            self.layout.eye,
            self.layout.target,
            &self.intrinsics,
            &self.noise,
            &mut self.rng,
        )
        .into_iter()
        .map(Vec3::as_dvec3)
        .collect()
    }

    /// Executes a touch around the vertical axis through `axis`.
    pub fn touch(&mut self, action: TouchAction, axis: [f64; 2]) -> TouchOutcome {
        self.hand.touch(
            &mut self.object,
            action,
            DVec2::from_array(axis),
            &mut self.rng,
        )
    }
}
