//! Fusion of the per-frame estimates of a camera that does not move relative to the robot
//! base (a mounted Kinect, as in paper C).
//!
//! One frame constrains the camera pose unevenly: with the arm in some configurations a
//! small orbit of the camera about the robot (a few degrees with the matching translation)
//! changes the rendering by less than the image noise, and a tracker that starts each frame
//! from the last estimate random-walks along that valley. Each frame's estimate comes with its
//! information (JᵀWJ, [`Estimate::information`]); the filter keeps the information-weighted
//! mean of the recent frames (a Kalman update with a static state and a forgetting factor,
//! so that a camera that is moved is followed within a few time constants): frames with the
//! arm in an informative configuration pin the directions the others cannot see.

use glam::{DAffine3, DQuat};

use super::servo::{Estimate, apply_pose_step, cholesky_solve};

/// The fused camera-from-base pose and its information.
#[derive(Debug, Clone)]
pub struct StaticCameraFilter {
    time_constant_s: f64,
    pose: Option<DAffine3>,
    information: [f64; 36],
}

impl StaticCameraFilter {
    /// A filter forgetting with time constant `time_constant_s` (s); 0 passes every frame's
    /// estimate through unchanged.
    pub fn new(time_constant_s: f64) -> Self {
        Self {
            time_constant_s: time_constant_s.max(0.0),
            pose: None,
            information: [0.0; 36],
        }
    }

    /// The fused pose, if a frame has been fused since the last reset.
    pub fn pose(&self) -> Option<DAffine3> {
        self.pose
    }

    /// Forgets everything (after the tracker was lost and re-initialised).
    pub fn reset(&mut self) {
        self.pose = None;
        self.information = [0.0; 36];
    }

    /// Fuses a converged frame estimate taken `dt_s` after the previous one; returns the
    /// fused pose.
    pub fn update(&mut self, estimate: &Estimate, dt_s: f64) -> DAffine3 {
        let measured = estimate.camera_from_base;
        let h = &estimate.information;
        let prior = match self.pose {
            Some(p) if self.time_constant_s > 0.0 => p,
            _ => {
                self.pose = Some(measured);
                self.information = *h;
                return measured;
            }
        };
        let keep = (-dt_s.max(0.0) / self.time_constant_s).exp();
        // The difference as the tracker's small motion: measured = [R|t] · prior.
        let delta = measured * prior.inverse();
        let omega = DQuat::from_mat3(&delta.matrix3)
            .normalize()
            .to_scaled_axis();
        let d = [
            omega.x,
            omega.y,
            omega.z,
            delta.translation.x,
            delta.translation.y,
            delta.translation.z,
        ];
        // (κΛ + H) δ = H d, then Λ ← κΛ + H.
        let mut a = [0.0; 36];
        let mut x = [0.0; 6];
        for p in 0..6 {
            for q in 0..6 {
                a[p * 6 + q] = keep * self.information[p * 6 + q] + h[p * 6 + q];
                x[p] += h[p * 6 + q] * d[q];
            }
        }
        let fused_info = a;
        // A ridge far below any frame's information keeps the solve defined before the
        // first informative frame.
        let scale = (0..6).map(|p| a[p * 6 + p]).fold(0.0f64, f64::max);
        for p in 0..6 {
            a[p * 6 + p] += 1e-9 * scale + 1e-12;
        }
        if !cholesky_solve(&mut a, 6, &mut x) || x.iter().any(|v| !v.is_finite()) {
            // Not positive definite (a frame without information): keep the measurement.
            self.pose = Some(measured);
            self.information = *h;
            return measured;
        }
        let fused = apply_pose_step(&x, prior);
        self.pose = Some(fused);
        self.information = fused_info;
        fused
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::*;

    fn estimate(pose: DAffine3, info_diag: [f64; 6]) -> Estimate {
        let mut e = Estimate::with_joints(0);
        e.camera_from_base = pose;
        e.converged = true;
        for (p, v) in info_diag.iter().enumerate() {
            e.information[p * 6 + p] = *v;
        }
        e
    }

    fn step(x: [f64; 6]) -> DAffine3 {
        apply_pose_step(&x, DAffine3::IDENTITY)
    }

    #[test]
    fn the_first_frame_passes_through_and_equal_frames_average() {
        let mut f = StaticCameraFilter::new(1e9);
        let a = step([0.0, 0.0, 0.0, 0.1, 0.0, 0.0]);
        assert_eq!(f.update(&estimate(a, [1.0; 6]), 0.03), a);
        let b = step([0.0, 0.0, 0.0, 0.2, 0.0, 0.0]);
        let fused = f.update(&estimate(b, [1.0; 6]), 0.03);
        assert!((fused.translation - DVec3::new(0.15, 0.0, 0.0)).length() < 1e-9);
    }

    #[test]
    fn a_direction_a_frame_cannot_see_keeps_the_earlier_frames_value() {
        let mut f = StaticCameraFilter::new(1e9);
        f.update(&estimate(DAffine3::IDENTITY, [1.0; 6]), 0.03);
        // The next frame moved 5 cm along x but says nothing about x.
        let moved = step([0.0, 0.0, 0.0, 0.05, 0.02, 0.0]);
        let fused = f.update(&estimate(moved, [1.0, 1.0, 1.0, 1e-8, 1.0, 1.0]), 0.03);
        assert!(fused.translation.x.abs() < 1e-6, "{}", fused.translation);
        assert!((fused.translation.y - 0.01).abs() < 1e-9);
    }

    #[test]
    fn an_old_estimate_is_forgotten_and_zero_time_constant_passes_through() {
        let mut f = StaticCameraFilter::new(0.1);
        f.update(&estimate(DAffine3::IDENTITY, [1.0; 6]), 0.03);
        let moved = step([0.02, 0.0, 0.0, 0.1, 0.0, 0.0]);
        // 3 s later (30 time constants): the new frame alone.
        let fused = f.update(&estimate(moved, [1.0; 6]), 3.0);
        assert!((fused.translation - moved.translation).length() < 1e-9);
        let mut off = StaticCameraFilter::new(0.0);
        off.update(&estimate(DAffine3::IDENTITY, [1.0; 6]), 0.03);
        assert_eq!(off.update(&estimate(moved, [1.0; 6]), 0.03), moved);
        f.reset();
        assert!(f.pose().is_none());
    }
}
