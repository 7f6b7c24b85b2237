//! Errors of the touch-planning algorithms.

use crate::gp::GpError;

/// Errors of building or updating an object model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TouchError {
    /// Too few visual points to start a model.
    #[error("the point cloud has {got} usable points; at least {need} are needed")]
    TooFewPoints {
        /// Usable (finite) points given.
        got: usize,
        /// Points needed.
        need: usize,
    },
    /// A parameter is out of range.
    #[error("parameter {name} = {value} is out of range: {why}")]
    BadParameter {
        /// Name of the parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What the range is.
        why: &'static str,
    },
    /// The GP could not be fitted or updated.
    #[error("GP implicit surface: {0}")]
    Gp(#[from] GpError),
    /// A view could not be registered to the first one.
    #[error("ICP registration of the view after touch {touch}: {source}")]
    Registration {
        /// Touches completed when the view was taken.
        touch: u32,
        /// What went wrong.
        source: super::icp::IcpError,
    },
    /// The model has no surface (the mean is positive everywhere on the grid).
    #[error("the implicit surface is empty: no voxel has a mean ≤ 0")]
    EmptySurface,
}
