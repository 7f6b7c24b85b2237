use glam::{DAffine3, DMat3, DVec3, Vec2, Vec3};

/// A pinhole camera: intrinsics in pixels, image size, clipping planes in metres. The camera
/// frame has x right, y down, z forward (OpenCV / ROS optical frame).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PinholeCamera {
    /// Focal length in x, px.
    pub fx: f32,
    /// Focal length in y, px.
    pub fy: f32,
    /// Principal point x, px.
    pub cx: f32,
    /// Principal point y, px.
    pub cy: f32,
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Near clipping distance, m.
    pub near: f32,
    /// Far clipping distance, m.
    pub far: f32,
}

/// An invalid camera.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("camera: {0}")]
pub struct CameraError(pub String);

impl PinholeCamera {
    /// The Kinect v1 colour camera at 640×480 (fx = fy = 525 px, centred), near 0.1 m, far 10 m.
    pub fn kinect_640x480() -> Self {
        Self {
            fx: 525.0,
            fy: 525.0,
            cx: 319.5,
            cy: 239.5,
            width: 640,
            height: 480,
            near: 0.1,
            far: 10.0,
        }
    }

    /// The camera of a glance frame's intrinsics, with the Kinect's near and far planes.
    pub fn from_intrinsics(k: &glance_ipc::CameraIntrinsics) -> Self {
        Self {
            fx: k.fx as f32,
            fy: k.fy as f32,
            cx: k.cx as f32,
            cy: k.cy as f32,
            width: k.width,
            height: k.height,
            ..Self::kinect_640x480()
        }
    }

    /// The intrinsics as glance frames carry them.
    pub fn intrinsics(&self) -> glance_ipc::CameraIntrinsics {
        glance_ipc::CameraIntrinsics {
            fx: self.fx as f64,
            fy: self.fy as f64,
            cx: self.cx as f64,
            cy: self.cy as f64,
            width: self.width,
            height: self.height,
        }
    }

    /// The same camera at another resolution (intrinsics scaled).
    pub fn scaled(&self, width: u32, height: u32) -> Self {
        let (sx, sy) = (
            width as f32 / self.width as f32,
            height as f32 / self.height as f32,
        );
        Self {
            fx: self.fx * sx,
            fy: self.fy * sy,
            cx: (self.cx + 0.5) * sx - 0.5,
            cy: (self.cy + 0.5) * sy - 0.5,
            width,
            height,
            ..*self
        }
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<(), CameraError> {
        let ok = |v: f32| v.is_finite() && v > 0.0;
        if !(ok(self.fx) && ok(self.fy)) {
            return Err(CameraError(format!(
                "focal lengths must be positive, got fx = {}, fy = {}",
                self.fx, self.fy
            )));
        }
        if !(self.cx.is_finite() && self.cy.is_finite()) {
            return Err(CameraError("principal point must be finite".into()));
        }
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return Err(CameraError(format!(
                "image size {}×{} must be 1..=8192",
                self.width, self.height
            )));
        }
        if !(ok(self.near) && self.far > self.near && self.far.is_finite()) {
            return Err(CameraError(format!(
                "need 0 < near < far, got near = {}, far = {}",
                self.near, self.far
            )));
        }
        Ok(())
    }

    /// Pixel coordinates (continuous; pixel (u, v) has its centre at (u + 0.5, v + 0.5)) of a
    /// camera-frame point in front of the camera.
    pub fn project(&self, p: Vec3) -> Vec2 {
        Vec2::new(
            self.fx * p.x / p.z + self.cx + 0.5,
            self.fy * p.y / p.z + self.cy + 0.5,
        )
    }

    /// The camera-frame point at depth `z` seen through the centre of pixel (u, v).
    pub fn back_project(&self, u: u32, v: u32, z: f32) -> Vec3 {
        Vec3::new(
            (u as f32 - self.cx) * z / self.fx,
            (v as f32 - self.cy) * z / self.fy,
            z,
        )
    }
}

/// The transform from world to the optical frame of a camera at `eye` looking at `target`,
/// with the world's z up (image y down); `None` when the two points coincide.
pub fn look_at(eye: DVec3, target: DVec3) -> Option<DAffine3> {
    let z = (target - eye).normalize_or_zero();
    if z == DVec3::ZERO {
        return None;
    }
    let up = if z.cross(DVec3::Z).length() < 1e-6 {
        DVec3::X
    } else {
        DVec3::Z
    };
    let x = z.cross(up).normalize();
    let y = z.cross(x);
    Some(DAffine3::from_mat3_translation(DMat3::from_cols(x, y, z), eye).inverse())
}
