//! The simulated Kinect: the robot (with the simulator's own, finer meshes) at its simulated
//! joint state, a table and an object, rendered at 640×480 and passed through the depth noise
//! model; RGB with Lambert shading so an edge detector finds the robot's edges.

use glam::{DAffine3, DQuat, DVec3, Vec3};
use glance::model::{RobotModel, box_mesh, embedded_robot_fine};
use glance::render::{
    Part, PinholeCamera, Rasterizer, RenderScene, RenderTarget, lambert_shade, look_at,
};
use glance_ipc::{Pose, RgbdFrame};
use rand::{Rng, SeedableRng, rngs::SmallRng};

use crate::depth_noise::{DepthNoiseModel, DepthSensor};

/// A smooth scripted joint trajectory: each joint swings sinusoidally about a working pose,
/// inside its limits.
#[derive(Debug, Clone)]
pub struct ArmTrajectory {
    centre: Vec<f64>,
    amplitude: Vec<f64>,
    frequency: Vec<f64>,
    phase: Vec<f64>,
}

impl ArmTrajectory {
    /// A trajectory for `robot` that keeps the arm bent and in front of the camera.
    pub fn for_robot(robot: &RobotModel) -> Self {
        let n = robot.dof();
        let mut centre = robot.home();
        let (mut amplitude, mut frequency, mut phase) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, j) in robot.movable_joints().enumerate() {
            let arm = i < 7;
            if arm && i % 2 == 1 {
                centre[i] = 0.5; // bend the pitch joints
            }
            amplitude[i] = if arm { 0.35 } else { 0.3 };
            frequency[i] = 0.05 + 0.023 * i as f64;
            phase[i] = 1.3 * i as f64;
            if let Some((lo, hi)) = j.limits {
                centre[i] = centre[i]
                    .clamp(lo + amplitude[i], hi - amplitude[i])
                    .clamp(lo, hi);
            }
        }
        Self {
            centre,
            amplitude,
            frequency,
            phase,
        }
    }

    /// Joint positions at time `t`, s.
    pub fn position(&self, t: f64, out: &mut [f64]) {
        for (i, q) in out.iter_mut().enumerate() {
            *q = self.centre[i]
                + self.amplitude[i]
                    * (std::f64::consts::TAU * self.frequency[i] * t + self.phase[i]).sin();
        }
    }

    /// Joint velocities at time `t`, rad/s.
    pub fn velocity(&self, t: f64, out: &mut [f64]) {
        for (i, v) in out.iter_mut().enumerate() {
            let w = std::f64::consts::TAU * self.frequency[i];
            *v = self.amplitude[i] * w * (w * t + self.phase[i]).cos();
        }
    }
}

/// Colours of the scene's surfaces.
const ROBOT_RGB: [f32; 3] = [225.0, 130.0, 45.0];
const HAND_RGB: [f32; 3] = [70.0, 70.0, 78.0];
const TABLE_RGB: [f32; 3] = [150.0, 110.0, 70.0];
const OBJECT_RGB: [f32; 3] = [40.0, 95.0, 210.0];
const BACKGROUND_RGB: [f32; 3] = [95.0, 100.0, 108.0];

/// The camera, its scene and its buffers.
pub struct CameraSim {
    robot: RobotModel,
    scene: RenderScene,
    raster: Rasterizer,
    target: RenderTarget,
    camera: PinholeCamera,
    camera_from_world: DAffine3,
    poses: Vec<DAffine3>,
    sensor: DepthSensor,
    rng: SmallRng,
    /// Each robot link's colour: its URDF material's, else orange (a hand's dark grey).
    link_rgb: Vec<[f32; 3]>,
    shading: Shading,
}

/// How the simulated camera shades the robot, the table and the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Shading {
    /// Lambert shading with the light at the camera ([`lambert_shade`]): curved surfaces
    /// darken toward their outline, as under a real camera's lighting.
    #[default]
    Lambert,
    /// Each part in its flat colour: the outline is a clean colour step. For telling the
    /// edge localisation's errors from the shading's.
    Flat,
}

impl CameraSim {
    /// The Kinect 1.5 m from the robot, looking at its workspace; `seed` drives the noise.
    pub fn new(seed: u64) -> Self {
        let camera_from_world = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55))
            .expect("distinct points");
        Self::with_robot(embedded_robot_fine(), camera_from_world, seed)
    }

    /// Any robot (e.g. a URDF's) on the same table with the same object, seen by a Kinect at
    /// `camera_from_world` (the robot base is the world frame).
    pub fn with_robot(robot: RobotModel, camera_from_world: DAffine3, seed: u64) -> Self {
        Self::with_camera(
            robot,
            PinholeCamera::kinect_640x480(),
            camera_from_world,
            seed,
        )
    }

    /// The simulator's own robot seen by a camera with intrinsics `camera` (at most 640×480,
    /// the size of an [`RgbdFrame`]) from `eye` looking at `target` (robot base frame, m);
    /// `None` if the two points coincide.
    pub fn with_mount(camera: PinholeCamera, eye: DVec3, target: DVec3, seed: u64) -> Option<Self> {
        let camera_from_world = look_at(eye, target)?;
        Some(Self::with_camera(
            embedded_robot_fine(),
            camera,
            camera_from_world,
            seed,
        ))
    }

    /// Any robot on the same table with the same object, seen by a camera with intrinsics
    /// `camera` (at most 640×480) at `camera_from_world`. The depth noise stays the Kinect's.
    pub fn with_camera(
        robot: RobotModel,
        camera: PinholeCamera,
        camera_from_world: DAffine3,
        seed: u64,
    ) -> Self {
        assert!(
            camera.width as usize <= glance_ipc::MAX_IMAGE_WIDTH
                && camera.height as usize <= glance_ipc::MAX_IMAGE_HEIGHT,
            "a {}×{} camera does not fit an RgbdFrame",
            camera.width,
            camera.height
        );
        let mut scene = RenderScene::from_robot(&robot);
        let n = robot.links.len();
        // Table (its top at the robot base, z = 0) and a box-shaped object on it.
        let table = scene.add_mesh(box_mesh(Vec3::new(1.4, 1.0, 0.05)));
        scene.parts.push(Part {
            link: n,
            origin: glam::Affine3A::IDENTITY,
            mesh: table,
        });
        let object = scene.add_mesh(box_mesh(Vec3::new(0.07, 0.07, 0.22)));
        scene.parts.push(Part {
            link: n + 1,
            origin: glam::Affine3A::IDENTITY,
            mesh: object,
        });
        let mut poses = vec![DAffine3::IDENTITY; n + 2];
        poses[n] = DAffine3::from_translation(DVec3::new(0.3, 0.0, -0.025));
        poses[n + 1] = DAffine3::from_rotation_translation(
            DQuat::from_rotation_z(0.4),
            DVec3::new(0.55, -0.25, 0.11),
        );
        let link_rgb = (0..n)
            .map(|l| match robot.link_colour(l) {
                Some(c) => c.map(|x| 255.0 * x),
                None => {
                    let name = &robot.links[l].name;
                    if name == "hand" || name.contains("finger") || name.contains("thumb") {
                        HAND_RGB
                    } else {
                        ROBOT_RGB
                    }
                }
            })
            .collect();
        Self {
            raster: Rasterizer::new(&scene),
            target: RenderTarget::new(&camera),
            robot,
            scene,
            camera,
            camera_from_world,
            poses,
            sensor: DepthSensor::new(DepthNoiseModel::KINECT, seed),
            rng: SmallRng::seed_from_u64(seed ^ 0x5eed),
            link_rgb,
            shading: Shading::default(),
        }
    }

    /// Sets how the following frames are shaded.
    pub fn set_shading(&mut self, shading: Shading) {
        self.shading = shading;
    }

    /// The simulated robot.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }

    /// The intrinsics.
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// True camera pose in the robot base frame (ground truth).
    pub fn camera_in_base(&self) -> Pose {
        let t = self.camera_from_world.inverse();
        let (_, r, p) = t.to_scale_rotation_translation();
        Pose {
            position: p.to_array(),
            orientation: [r.x, r.y, r.z, r.w],
        }
    }

    /// Renders the scene at joint vector `q` into `frame`.
    pub fn render_into(&mut self, q: &[f64], frame: &mut RgbdFrame) {
        let n = self.robot.links.len();
        self.robot
            .forward_kinematics_into(q, DAffine3::IDENTITY, &mut self.poses[..n]);
        self.raster.render(
            &self.scene,
            &self.poses,
            &self.camera_from_world,
            &self.camera,
            &mut self.target,
        );
        self.target.compute_edges(0.03);
        let c = self.camera;
        frame.intrinsics = c.intrinsics();
        frame.depth_scale = 0.001;
        let (w, h) = (c.width, c.height);
        self.sensor.begin_frame();
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                let z = self.target.depth(u, v).map(f64::from);
                frame.depth[i] = self.sensor.measure_mm(z, self.target.edges[i] != 0, i);
                let rgb = match self.target.link_at(u, v) {
                    None => BACKGROUND_RGB.map(|x| x * (0.85 + 0.15 * v as f32 / h as f32)),
                    Some(l) => {
                        let base = if l == n {
                            TABLE_RGB
                        } else if l == n + 1 {
                            OBJECT_RGB
                        } else {
                            self.link_rgb[l]
                        };
                        let shade = match self.shading {
                            Shading::Lambert => lambert_shade(&self.target, &self.camera, u, v),
                            Shading::Flat => 1.0,
                        };
                        base.map(|x| x * shade)
                    }
                };
                for (out, c) in frame.rgb[3 * i..3 * i + 3].iter_mut().zip(rgb) {
                    *out = (c + self.rng.random_range(-3.0f32..3.0)).clamp(0.0, 255.0) as u8;
                }
            }
        }
    }
}
