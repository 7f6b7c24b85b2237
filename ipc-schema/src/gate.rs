//! Task gating (paper D): a grasp hypothesis in, p(task succeeds) and a verdict out, over
//! iceoryx2 request–response (service [`crate::ServiceNames::gate`]).
//!
//! A query carries the grasp's raw Table I features in the fixed order of
//! [`GRASP_FEATURE_LAYOUT`]; the gating process applies its trained model's projections and
//! discretisation itself, so a client needs no model.

use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

use crate::Header;
use crate::validate::{InvalidSample, check_header, check_value};

/// Values in a grasp feature vector (paper D, Table I, high-dimensional forms).
pub const GRASP_FEATURES: usize = 77;

/// Table I's feature groups: `(name, offset, dimension)` in a grasp feature vector. The first
/// [`PLANNED_GROUPS`] groups (O and A₁₋₃) are known before a grasp is executed; A₄ (`fcon`)
/// and H only after.
pub const GRASP_FEATURE_LAYOUT: [(&str, usize, usize); 12] = [
    ("obcl", 0, 1),
    ("size", 1, 3),
    ("cvox", 4, 1),
    ("dir", 5, 4),
    ("npos", 9, 3),
    ("rad", 12, 1),
    ("fcon", 13, 7),
    ("iG", 20, 30),
    ("iC", 50, 12),
    ("pG", 62, 9),
    ("pC", 71, 3),
    ("aNV", 74, 3),
];

/// Groups of [`GRASP_FEATURE_LAYOUT`] observed at the PLANNED stage.
pub const PLANNED_GROUPS: usize = 6;
/// Values of a feature vector observed at the PLANNED stage.
pub const PLANNED_FEATURES: usize = 13;

/// The tasks of paper D.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GateTask;

impl GateTask {
    /// Hand-over: horizontal transport, leaves a surface or handle free.
    pub const HAND_OVER: u32 = 0;
    /// Pouring: 90° rotation, leaves the opening free.
    pub const POURING: u32 = 1;
    /// Dish-washing: 180° rotation, mugs only, placeable upside down.
    pub const DISH_WASHING: u32 = 2;
    /// Number of tasks.
    pub const COUNT: u32 = 3;
}

/// The stage a grasp hypothesis is at (paper D, Fig. 7).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GateStage;

impl GateStage {
    /// Planned, not executed: O and A₁₋₃ observed (partial observation).
    pub const PLANNED: u32 = 1;
    /// Executed, before lifting: also A₄ and H (full observation).
    pub const EXECUTED: u32 = 2;
}

/// Outcome of a [`GraspQuery`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GateVerdict;

impl GateVerdict {
    /// p(success) reached the model's threshold for the task.
    pub const ACCEPTED: u32 = 1;
    /// p(success) below the threshold.
    pub const REJECTED: u32 = 2;
    /// The query failed validation (counted by the gate); `p_success` is NaN.
    pub const INVALID: u32 = 3;
    /// The loaded model has no network for this task; `p_success` is NaN.
    pub const NO_MODEL: u32 = 4;
}

/// A grasp hypothesis to gate.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[type_name("glance::GraspQuery")]
pub struct GraspQuery {
    /// Common header.
    pub header: Header,
    /// The client's id of the hypothesis, echoed in the answer.
    pub hypothesis: u64,
    /// [`GateTask`].
    pub task: u32,
    /// [`GateStage`].
    pub stage: u32,
    /// Raw features in [`GRASP_FEATURE_LAYOUT`] order (object frame, m, rad, normalised
    /// pressures); beyond [`PLANNED_FEATURES`] ignored at the PLANNED stage.
    pub features: [f64; GRASP_FEATURES],
}

impl Default for GraspQuery {
    fn default() -> Self {
        Self {
            header: Header::default(),
            hypothesis: 0,
            task: 0,
            stage: GateStage::PLANNED,
            features: [0.0; GRASP_FEATURES],
        }
    }
}

impl GraspQuery {
    /// The features the stage observes.
    pub fn observed(&self) -> &[f64] {
        if self.stage == GateStage::EXECUTED {
            &self.features
        } else {
            &self.features[..PLANNED_FEATURES]
        }
    }

    /// Checks the header, task, stage and that every observed feature is finite and within
    /// ±1000.
    pub fn validate(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        if self.task >= GateTask::COUNT {
            return Err(InvalidSample::BadCount {
                field: "task",
                value: self.task,
                limit: GateTask::COUNT - 1,
            });
        }
        if self.stage != GateStage::PLANNED && self.stage != GateStage::EXECUTED {
            return Err(InvalidSample::BadCount {
                field: "stage",
                value: self.stage,
                limit: GateStage::EXECUTED,
            });
        }
        for &v in self.observed() {
            check_value("features", v, 1000.0)?;
        }
        Ok(())
    }
}

/// The gate's answer to one [`GraspQuery`].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, PlacementDefault)]
#[type_name("glance::GraspVerdict")]
pub struct GraspVerdict {
    /// Common header; `source_stamp_ns` is the query's `stamp_ns`.
    pub header: Header,
    /// The query's hypothesis id.
    pub hypothesis: u64,
    /// The query's task.
    pub task: u32,
    /// The query's stage.
    pub stage: u32,
    /// [`GateVerdict`].
    pub verdict: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// p(task succeeds | observed features) from the task's Bayesian network.
    pub p_success: f64,
    /// The acceptance threshold used.
    pub threshold: f64,
}

impl GraspVerdict {
    /// Checks the header and that a decided verdict carries a probability in 0…1.
    pub fn validate(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        if self.verdict == GateVerdict::ACCEPTED || self.verdict == GateVerdict::REJECTED {
            check_value("p_success", self.p_success, 1.0)?;
            if self.p_success < 0.0 {
                return Err(InvalidSample::OutOfRange {
                    field: "p_success",
                    value: self.p_success,
                    limit: 1.0,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SCHEMA_VERSION;

    #[test]
    fn layout_is_contiguous_and_complete() {
        let mut next = 0;
        for (i, (_, offset, dim)) in GRASP_FEATURE_LAYOUT.iter().enumerate() {
            assert_eq!(*offset, next);
            next += dim;
            if i + 1 == PLANNED_GROUPS {
                assert_eq!(next, PLANNED_FEATURES);
            }
        }
        assert_eq!(next, GRASP_FEATURES);
    }

    #[test]
    fn query_validation() {
        let mut q = GraspQuery {
            header: Header::new(0, 1, 1),
            ..Default::default()
        };
        assert_eq!(q.header.schema_version, SCHEMA_VERSION);
        assert!(q.validate().is_ok());
        // Executed-stage fields are not read at the planned stage.
        q.features[PLANNED_FEATURES] = f64::NAN;
        assert!(q.validate().is_ok());
        q.stage = GateStage::EXECUTED;
        assert!(matches!(q.validate(), Err(InvalidSample::NotFinite { .. })));
        q.features[PLANNED_FEATURES] = 0.0;
        q.task = 3;
        assert!(matches!(
            q.validate(),
            Err(InvalidSample::BadCount { field: "task", .. })
        ));
        q.task = 0;
        q.stage = 0;
        assert!(matches!(
            q.validate(),
            Err(InvalidSample::BadCount { field: "stage", .. })
        ));
    }
}
