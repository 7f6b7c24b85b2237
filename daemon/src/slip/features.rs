//! Grasp features: the GP inputs, taken from a [`GraspState`] (paper B, Eq. 7).

use glance_ipc::{GraspState, MAX_GRASP_FEATURES};

/// One input feature of the slip GPs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// x of the hand pose in the object frame, m — the paper's feature `^O x_H`.
    HandX,
    /// y of the hand pose in the object frame, m.
    HandY,
    /// z of the hand pose in the object frame, m.
    HandZ,
    /// Commanded grip force, N.
    GripForce,
    /// Extra feature `i` (finger joint, …) of the grasp state.
    Extra(usize),
}

/// A feature name that is not known.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown grasp feature {0:?} (known: hand_x, hand_y, hand_z, grip_force, extra0 … extra7)")]
pub struct FeatureError(pub String);

impl Feature {
    /// Parses the name used in model files and CSV headers.
    pub fn parse(name: &str) -> Result<Self, FeatureError> {
        Ok(match name {
            "hand_x" => Self::HandX,
            "hand_y" => Self::HandY,
            "hand_z" => Self::HandZ,
            "grip_force" => Self::GripForce,
            other => match other
                .strip_prefix("extra")
                .and_then(|i| i.parse::<usize>().ok())
            {
                Some(i) if i < MAX_GRASP_FEATURES => Self::Extra(i),
                _ => return Err(FeatureError(name.into())),
            },
        })
    }

    /// The name used in model files.
    pub fn name(self) -> String {
        match self {
            Self::HandX => "hand_x".into(),
            Self::HandY => "hand_y".into(),
            Self::HandZ => "hand_z".into(),
            Self::GripForce => "grip_force".into(),
            Self::Extra(i) => format!("extra{i}"),
        }
    }

    /// The value of this feature in `grasp`; `None` for an extra feature the grasp lacks.
    pub fn value(self, grasp: &GraspState) -> Option<f64> {
        match self {
            Self::HandX => Some(grasp.hand_in_object.position[0]),
            Self::HandY => Some(grasp.hand_in_object.position[1]),
            Self::HandZ => Some(grasp.hand_in_object.position[2]),
            Self::GripForce => Some(grasp.grip_force),
            Self::Extra(i) => (i < grasp.n_extra as usize).then(|| grasp.extra[i]),
        }
    }
}
