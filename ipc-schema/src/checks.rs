//! [`Validate`] for every message type: what a receiver accepts. Outputs of glance may carry
//! NaN where a value does not exist (a stale margin, an empty surface), never an infinity, and
//! only where their flags say why.

use crate::validate::{
    InvalidSample, Validate, check_count, check_flags, check_header, check_optional, check_pose,
    check_positive, check_value,
};
use crate::{
    CameraPoseTruth, GraspQuery, GraspVerdict, HISTOGRAM_BINS, Header, JointState, LoopStatistics,
    MAX_CATEGORIES, MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, MAX_JOINTS, ObjectCloud, PoseEstimate,
    PoseStatus, ProcessHealth, RgbdFrame, ShapeStatus, ShapeSummary, SlipState, SlipStatus,
    TactileContacts, TouchAction, TouchActionStatus, TouchStrategy, ZERNIKE_NORMS,
    health::MAX_HEALTH_INPUTS,
};

const CAMERA_POSITION: [&str; 3] = [
    "camera_in_base.position.x",
    "camera_in_base.position.y",
    "camera_in_base.position.z",
];
const CAMERA_ORIENTATION: &str = "camera_in_base.orientation";

/// Joint positions beyond this (rad or m) are no robot's.
const JOINT_POSITION_LIMIT: f64 = 100.0;
/// Joint velocities beyond this (rad/s or m/s) are no robot's.
const JOINT_VELOCITY_LIMIT: f64 = 1000.0;
/// Focal lengths and principal points beyond this (px) are no camera's.
const PIXEL_LIMIT: f64 = 1e5;

impl Validate for JointState {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_count("n", self.n, MAX_JOINTS)?;
        let n = self.n as usize;
        for &v in &self.position[..n] {
            check_value("position", v, JOINT_POSITION_LIMIT)?;
        }
        for &v in &self.velocity[..n] {
            check_value("velocity", v, JOINT_VELOCITY_LIMIT)?;
        }
        Ok(())
    }
}

impl Validate for RgbdFrame {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        let k = &self.intrinsics;
        for (field, v, max) in [
            ("intrinsics.width", k.width, MAX_IMAGE_WIDTH),
            ("intrinsics.height", k.height, MAX_IMAGE_HEIGHT),
        ] {
            check_count(field, v, max)?;
            if v == 0 {
                return Err(InvalidSample::NotPositive { field, value: 0.0 });
            }
        }
        check_positive("intrinsics.fx", k.fx)?;
        check_positive("intrinsics.fy", k.fy)?;
        check_value("intrinsics.fx", k.fx, PIXEL_LIMIT)?;
        check_value("intrinsics.fy", k.fy, PIXEL_LIMIT)?;
        check_value("intrinsics.cx", k.cx, PIXEL_LIMIT)?;
        check_value("intrinsics.cy", k.cy, PIXEL_LIMIT)?;
        check_positive("depth_scale", self.depth_scale)?;
        // One depth unit of more than a metre is no depth camera's.
        check_value("depth_scale", self.depth_scale, 1.0)
    }
}

impl Validate for CameraPoseTruth {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_pose(
            &CAMERA_POSITION,
            CAMERA_ORIENTATION,
            &self.camera_in_base,
            100.0,
        )
    }
}

impl Validate for PoseEstimate {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_flags("status", self.status, PoseStatus::ALL)?;
        check_pose(
            &CAMERA_POSITION,
            CAMERA_ORIENTATION,
            &self.camera_in_base,
            100.0,
        )?;
        check_count("n_joints", self.n_joints, MAX_JOINTS)?;
        for &v in &self.joint_corrections[..self.n_joints as usize] {
            check_value("joint_corrections", v, JOINT_POSITION_LIMIT)?;
        }
        // −1: no residual was computed (see the pose loop).
        check_value("residual_px", self.residual_px, 1e6)?;
        if self.residual_px < -1.0 {
            return Err(InvalidSample::OutOfRange {
                field: "residual_px",
                value: self.residual_px,
                limit: 1e6,
            });
        }
        check_value("inlier_ratio", self.inlier_ratio, 1.0)?;
        if self.inlier_ratio < 0.0 {
            return Err(InvalidSample::OutOfRange {
                field: "inlier_ratio",
                value: self.inlier_ratio,
                limit: 1.0,
            });
        }
        Ok(())
    }
}

impl Validate for SlipState {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_flags("status", self.status.0, SlipStatus::ALL)?;
        check_count("mode", self.mode, 2)?;
        // Forces within 10 kN and torques within 1 kN·m: beyond any wrist sensor.
        for (field, v, limit) in [
            ("f_slip_mean", self.f_slip_mean, 1e4),
            ("f_slip_lower", self.f_slip_lower, 1e4),
            ("tau_slip_mean", self.tau_slip_mean, 1e3),
            ("tau_slip_lower", self.tau_slip_lower, 1e3),
            ("f_t", self.f_t, 1e4),
            ("tau_n", self.tau_n, 1e3),
            // Very negative when the model is uncertain (a bound near zero): conservative.
            ("margin", self.margin, 1e12),
        ] {
            check_optional(field, v, limit)?;
        }
        // A margin exists only with the fresh wrench it was computed from.
        if !self.margin.is_nan() {
            if self.status.has(SlipStatus::STALE_WRENCH) {
                return Err(InvalidSample::UnknownFlags {
                    field: "margin with status STALE",
                    value: self.status.0,
                    known: SlipStatus::ALL & !SlipStatus::STALE_WRENCH,
                });
            }
            check_value("f_t", self.f_t, 1e4)?;
            check_value("tau_n", self.tau_n, 1e3)?;
        }
        Ok(())
    }
}

impl Validate for LoopStatistics {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        if self.period_ns == 0 {
            return Err(InvalidSample::NotPositive {
                field: "period_ns",
                value: 0.0,
            });
        }
        let h = &self.lateness;
        let binned = h.bins.iter().try_fold(0u64, |a, &b| a.checked_add(b));
        if binned != Some(h.count) {
            return Err(InvalidSample::BadCount {
                field: "lateness.count (≠ sum of bins)",
                value: h.count.min(u32::MAX as u64) as u32,
                limit: HISTOGRAM_BINS as u32,
            });
        }
        Ok(())
    }
}

impl Validate for TouchAction {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_flags("status", self.status, TouchActionStatus::ALL)?;
        check_count("strategy", self.strategy, TouchStrategy::RANDOM as usize)?;
        check_value("angle", self.angle, 10.0)?;
        check_value("height", self.height, 100.0)?;
        for v in self.axis {
            check_value("axis", v, 100.0)?;
        }
        check_value("predicted_variance", self.predicted_variance, 1e6)?;
        if self.predicted_variance < 0.0 {
            return Err(InvalidSample::NotPositive {
                field: "predicted_variance",
                value: self.predicted_variance,
            });
        }
        Ok(())
    }
}

impl Validate for ShapeSummary {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_flags("status", self.status, ShapeStatus::ALL)?;
        check_count("n_categories", self.n_categories, MAX_CATEGORIES)?;
        if self.n_categories > 0 && self.best_category >= self.n_categories {
            return Err(InvalidSample::BadCount {
                field: "best_category",
                value: self.best_category,
                limit: self.n_categories,
            });
        }
        let scalars = [
            ("max_variance", self.max_variance),
            ("volume", self.volume),
            ("area", self.area),
        ];
        for (field, v) in scalars {
            check_value(field, v, 1e6)?;
        }
        for v in self.centre.iter().chain(&self.bounds) {
            check_value("centre/bounds", *v, 100.0)?;
        }
        let vectors: [(&'static str, &[f64]); 3] = [
            ("zernike", &self.zernike[..ZERNIKE_NORMS]),
            ("median_curvature", &self.median_curvature),
            (
                "category_scores",
                &self.category_scores[..self.n_categories as usize],
            ),
        ];
        for (field, vs) in vectors {
            for &v in vs {
                check_value(field, v, 1e6)?;
            }
        }
        Ok(())
    }
}

impl Validate for ProcessHealth {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_count("n_inputs", self.n_inputs, MAX_HEALTH_INPUTS)?;
        if self.period_ns == 0 {
            return Err(InvalidSample::NotPositive {
                field: "period_ns",
                value: 0.0,
            });
        }
        for input in self.inputs() {
            if input.rejected > input.received {
                return Err(InvalidSample::BadCount {
                    field: "inputs.rejected (> received)",
                    value: input.rejected.min(u32::MAX as u64) as u32,
                    limit: input.received.min(u32::MAX as u64) as u32,
                });
            }
        }
        Ok(())
    }
}

impl Validate for ObjectCloud {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        self.validate()
    }
}

impl Validate for TactileContacts {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        self.validate()
    }
}

impl Validate for GraspQuery {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        self.validate()
    }
}

impl Validate for GraspVerdict {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        self.validate()
    }
}

#[cfg(test)]
mod tests;
