//! Robot pose by virtual visual servoing (paper C, Gratal et al.): the robot's CAD model is
//! rendered at the current estimate, its edges and surface points are matched against the
//! camera's edges (Canny, eight orientation-binned distance transforms, Section III-C.1) and
//! depth points (a grid of the observed cloud, III-C.2), and the camera-to-robot pose (and
//! optionally the joint angles) is corrected by damped least squares with robust weights
//! (III-D), the Jacobian by numeric differentiation through the back-projected model points
//! (III-E). Plain Rust, no IPC.

mod cloud;
mod distance;
mod edges;
mod error;
mod features;
mod fusion;
mod image;
pub mod keypoints;
mod servo;

pub use cloud::PointGrid;
pub use distance::OrientedDistance;
pub use edges::{CannyParams, EdgeMap, ORIENTATION_BINS};
pub use error::VvsError;
pub use features::{ModelFeatures, ModelPoint, Sampling};
pub use fusion::StaticCameraFilter;
pub use image::{GrayImage, luma};
pub use servo::{
    COARSE_SEARCH_FROM_GUESS, DepthMatch, Estimate, MatchResidual, ServoParams, Solver, Tracker,
    TrackerInput,
};
