//! The one-sided Kinect view of the object: the segmented object point cloud of paper A,
//! Sec. III-A (segmentation is taken as perfect: every returned point is an object point
//! and no object point visible to the camera is lost).

use glam::Vec3;
use glance::render::PinholeCamera;
use parry3d::query::{Ray, RayCast};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::touch::objects::TouchObject;

/// Depth noise of the simulated Kinect.
///
/// Axial noise σ(z) = k·z² with k = 2.85 × 10⁻³ m⁻¹ (Khoshelham & Elberink 2012 report the
/// quadratic growth; 2.85 mm at 1 m is also the 1/8-px disparity step of f = 580 px,
/// b = 7.5 cm), then quantisation of the depth through the disparity in 1/8-px steps.
/// Lateral noise and edge dropout are not modelled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CloudNoise {
    /// k of σ(z) = k·z² (m⁻¹).
    pub sigma_k: f32,
    /// Focal length × baseline of the disparity (px·m).
    pub focal_baseline: f32,
    /// Disparity quantisation step (px); 0 for none.
    pub disparity_step: f32,
    /// Nearest depth returned (m).
    pub min_range: f32,
    /// Farthest depth returned (m).
    pub max_range: f32,
}

impl CloudNoise {
    /// Kinect v1.
    pub const KINECT: Self = Self {
        sigma_k: 2.85e-3,
        focal_baseline: 580.0 * 0.075,
        disparity_step: 0.125,
        min_range: 0.5,
        max_range: 4.0,
    };

    /// Exact depths (for tests and ground truth), any range.
    pub const NONE: Self = Self {
        sigma_k: 0.0,
        focal_baseline: 580.0 * 0.075,
        disparity_step: 0.0,
        min_range: 0.0,
        max_range: f32::MAX,
    };

    /// σ of the axial noise at depth `z` (m).
    pub fn sigma(&self, z: f32) -> f32 {
        self.sigma_k * z * z
    }

    /// `z` quantised through the disparity.
    pub fn quantise(&self, z: f32) -> f32 {
        if self.disparity_step <= 0.0 || z <= 0.0 {
            return z;
        }
        let d = self.focal_baseline / z;
        let dq = (d / self.disparity_step).round().max(1.0) * self.disparity_step;
        self.focal_baseline / dq
    }
}

/// Camera axes (right, down, forward) looking from `eye` at `target`, world z up.
fn camera_axes(eye: Vec3, target: Vec3) -> (Vec3, Vec3, Vec3) {
    let f = (target - eye).normalize_or(Vec3::X);
    let up = if f.cross(Vec3::Z).length_squared() > 1e-8 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    let r = f.cross(up).normalize();
    (r, f.cross(r), f)
}

/// The object's points seen by a depth camera at `eye` looking at `target`, in the world
/// frame, with Kinect depth noise.
///
/// Only pixels inside the projection of the object's bounding box are cast (the rest cannot
/// hit it). A hit counts if the table plane z = 0 does not come first along the ray (for an
/// eye above the table: if the hit is not below z = 0). The
/// noisy depth keeps the point on its pixel's ray.
pub fn camera_cloud<R: Rng + ?Sized>(
    object: &TouchObject,
    eye: Vec3,
    target: Vec3,
    k: &PinholeCamera,
    noise: &CloudNoise,
    rng: &mut R,
) -> Vec<Vec3> {
    if eye.z <= 0.0 {
        return Vec::new(); // under the table: it hides everything on it
    }
    let (right, down, fwd) = camera_axes(eye, target);
    let (lo, hi) = object.world_bounds();
    // Pixel window of the bounding box; the whole image if a corner is behind the camera.
    let (mut u0, mut u1, mut v0, mut v1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    let mut behind = false;
    for i in 0..8 {
        let c = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        ) - eye;
        let z = c.dot(fwd);
        if z <= 1e-3 {
            behind = true;
            break;
        }
        let (u, v) = (
            k.fx * c.dot(right) / z + k.cx,
            k.fy * c.dot(down) / z + k.cy,
        );
        (u0, u1, v0, v1) = (u0.min(u), u1.max(u), v0.min(v), v1.max(v));
    }
    let (w, h) = (k.width as f32, k.height as f32);
    let (u_range, v_range) = if behind {
        (0..k.width, 0..k.height)
    } else {
        let clamp = |a: f32, n: f32| a.clamp(0.0, n) as u32;
        (
            clamp(u0.floor() - 1.0, w)..clamp(u1.ceil() + 2.0, w),
            clamp(v0.floor() - 1.0, h)..clamp(v1.ceil() + 2.0, h),
        )
    };
    let pose = object.pose.to_parry();
    let collider = object.shape.collider();
    let max_t = noise.max_range.min(1e4);
    let mut out = Vec::new();
    for v in v_range {
        for u in u_range.clone() {
            // Unnormalised ray with unit forward component: its parameter is the depth.
            let dir = fwd + right * ((u as f32 - k.cx) / k.fx) + down * ((v as f32 - k.cy) / k.fy);
            let Some(z) = collider.cast_ray(&pose, &Ray::new(eye, dir), max_t, true) else {
                continue;
            };
            if eye.z + dir.z * z < 0.0 {
                continue; // below the table top: the table is in front
            }
            let noisy = if noise.sigma_k > 0.0 {
                let n: f32 = StandardNormal.sample(rng);
                z + noise.sigma(z) * n
            } else {
                z
            };
            let zq = noise.quantise(noisy);
            if zq < noise.min_range || zq > noise.max_range {
                continue;
            }
            out.push(eye + dir * zq);
        }
    }
    out
}
