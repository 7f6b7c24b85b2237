use crate::{GraspState, Header, Pose, SCHEMA_VERSION, WrenchSample};

/// A message that can check itself on receipt. Every glance consumer calls this on every
/// sample before using it: a sample that fails is counted and dropped, never passed on.
pub trait Validate {
    /// The message's header.
    fn header(&self) -> &Header;

    /// Checks schema version, finiteness, ranges, counts and flags.
    fn check(&self) -> Result<(), InvalidSample>;
}

/// Why a received message was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InvalidSample {
    /// The header carries another schema version.
    #[error("schema version {found}, expected {expected}")]
    SchemaVersion {
        /// Version in the message.
        found: u32,
        /// Version of this build.
        expected: u32,
    },
    /// A field is NaN or infinite.
    #[error("field {field} is not finite ({value})")]
    NotFinite {
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A field lies outside its allowed range.
    #[error("field {field} = {value} outside ±{limit}")]
    OutOfRange {
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
        /// The absolute limit.
        limit: f64,
    },
    /// A flags field has bits no glance version defines.
    #[error("field {field} = {value:#x} has unknown bits (known: {known:#x})")]
    UnknownFlags {
        /// Field name.
        field: &'static str,
        /// The value.
        value: u32,
        /// The defined bits.
        known: u32,
    },
    /// A field that must be positive is not (or is not finite).
    #[error("field {field} = {value} must be positive and finite")]
    NotPositive {
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A count field is larger than its array.
    #[error("field {field} = {value} exceeds {limit}")]
    BadCount {
        /// Field name.
        field: &'static str,
        /// The value.
        value: u32,
        /// The array length.
        limit: u32,
    },
}

/// Measurement range of a force/torque sensor; samples beyond it are rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchLimits {
    /// Largest accepted |force component|, N.
    pub force: [f64; 3],
    /// Largest accepted |torque component|, N·m.
    pub torque: [f64; 3],
}

impl WrenchLimits {
    /// The calibrated range of an ATI Mini45 (SI-580-20), the sensor of paper B.
    pub const ATI_MINI45: Self = Self {
        force: [580.0, 580.0, 1160.0],
        torque: [20.0, 20.0, 20.0],
    };
}

impl Default for WrenchLimits {
    fn default() -> Self {
        Self::ATI_MINI45
    }
}

pub(crate) fn check_header(h: &Header) -> Result<(), InvalidSample> {
    if h.schema_version != SCHEMA_VERSION {
        return Err(InvalidSample::SchemaVersion {
            found: h.schema_version,
            expected: SCHEMA_VERSION,
        });
    }
    Ok(())
}

pub(crate) fn check_value(
    field: &'static str,
    value: f64,
    limit: f64,
) -> Result<(), InvalidSample> {
    if !value.is_finite() {
        return Err(InvalidSample::NotFinite { field, value });
    }
    if value.abs() > limit {
        return Err(InvalidSample::OutOfRange {
            field,
            value,
            limit,
        });
    }
    Ok(())
}

/// A float that may be NaN (meaning "no value", e.g. a stale margin) but never infinite nor
/// beyond `limit`.
pub(crate) fn check_optional(
    field: &'static str,
    value: f64,
    limit: f64,
) -> Result<(), InvalidSample> {
    if value.is_nan() {
        Ok(())
    } else {
        check_value(field, value, limit)
    }
}

pub(crate) fn check_positive(field: &'static str, value: f64) -> Result<(), InvalidSample> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(InvalidSample::NotPositive { field, value })
    }
}

pub(crate) fn check_count(
    field: &'static str,
    value: u32,
    limit: usize,
) -> Result<(), InvalidSample> {
    if value as usize > limit {
        return Err(InvalidSample::BadCount {
            field,
            value,
            limit: limit as u32,
        });
    }
    Ok(())
}

pub(crate) fn check_flags(
    field: &'static str,
    value: u32,
    known: u32,
) -> Result<(), InvalidSample> {
    if value & !known != 0 {
        return Err(InvalidSample::UnknownFlags {
            field,
            value,
            known,
        });
    }
    Ok(())
}

/// A pose: position within `reach` m, a unit quaternion.
pub(crate) fn check_pose(
    position: &'static [&'static str; 3],
    orientation: &'static str,
    pose: &Pose,
    reach: f64,
) -> Result<(), InvalidSample> {
    for (name, v) in position.iter().zip(pose.position) {
        check_value(name, v, reach)?;
    }
    let q = pose.orientation;
    for v in q {
        check_value(orientation, v, 1.0 + 1e-6)?;
    }
    let norm = (q.iter().map(|v| v * v).sum::<f64>()).sqrt();
    if (norm - 1.0).abs() > 1e-3 {
        return Err(InvalidSample::OutOfRange {
            field: orientation,
            value: norm,
            limit: 1.0,
        });
    }
    Ok(())
}

impl WrenchSample {
    /// Checks schema version, finiteness and sensor range.
    pub fn validate(&self, limits: &WrenchLimits) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        const F: [&str; 3] = ["force.x", "force.y", "force.z"];
        const T: [&str; 3] = ["torque.x", "torque.y", "torque.z"];
        for i in 0..3 {
            check_value(F[i], self.force[i], limits.force[i])?;
            check_value(T[i], self.torque[i], limits.torque[i])?;
        }
        Ok(())
    }
}

impl GraspState {
    /// Checks schema version, finiteness, a unit quaternion, and plausible magnitudes
    /// (positions within 10 m, grip force within 10 kN).
    pub fn validate(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        check_pose(
            &[
                "hand_in_object.position.x",
                "hand_in_object.position.y",
                "hand_in_object.position.z",
            ],
            "hand_in_object.orientation",
            &self.hand_in_object,
            10.0,
        )?;
        check_value("grip_force", self.grip_force, 10_000.0)?;
        check_count("n_extra", self.n_extra, self.extra.len())?;
        for v in &self.extra[..self.n_extra as usize] {
            check_value("extra", *v, 1e6)?;
        }
        Ok(())
    }
}

impl Validate for WrenchSample {
    fn header(&self) -> &Header {
        &self.header
    }

    /// With the default sensor range ([`WrenchLimits::ATI_MINI45`]); the slip loop uses the
    /// configured one.
    fn check(&self) -> Result<(), InvalidSample> {
        self.validate(&WrenchLimits::default())
    }
}

impl Validate for GraspState {
    fn header(&self) -> &Header {
        &self.header
    }

    fn check(&self) -> Result<(), InvalidSample> {
        self.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> WrenchSample {
        WrenchSample {
            header: Header::new(0, 1, 1),
            force: [1.0, 2.0, 3.0],
            torque: [0.1, 0.2, 0.3],
        }
    }

    #[test]
    fn accepts_a_valid_sample() {
        assert_eq!(sample().validate(&WrenchLimits::default()), Ok(()));
    }

    #[test]
    fn rejects_nan_inf_range_and_version() {
        let l = WrenchLimits::default();
        let mut s = sample();
        s.force[1] = f64::NAN;
        assert!(matches!(
            s.validate(&l),
            Err(InvalidSample::NotFinite {
                field: "force.y",
                ..
            })
        ));
        let mut s = sample();
        s.torque[2] = f64::INFINITY;
        assert!(matches!(
            s.validate(&l),
            Err(InvalidSample::NotFinite {
                field: "torque.z",
                ..
            })
        ));
        let mut s = sample();
        s.force[0] = 600.0;
        assert!(matches!(
            s.validate(&l),
            Err(InvalidSample::OutOfRange {
                field: "force.x",
                ..
            })
        ));
        let mut s = sample();
        s.header.schema_version = 99;
        assert!(matches!(
            s.validate(&l),
            Err(InvalidSample::SchemaVersion { found: 99, .. })
        ));
    }

    #[test]
    fn grasp_checks_quaternion_and_counts() {
        let mut g = GraspState {
            header: Header::new(0, 0, 0),
            ..Default::default()
        };
        assert_eq!(g.validate(), Ok(()));
        g.hand_in_object.orientation = [0.0, 0.0, 0.0, 2.0];
        assert!(g.validate().is_err());
        g.hand_in_object.orientation = [0.0, 0.0, 0.0, 1.0];
        g.n_extra = 9;
        assert!(matches!(g.validate(), Err(InvalidSample::BadCount { .. })));
    }
}
