//! Keypoints in the role SURF plays in paper C (Section III-C.3): ORB features detected on
//! shaded renders of the model from many viewpoints, stored with their 3-D position in the
//! link, the viewpoint and the scale; matched online against the camera image, filtered for
//! viewpoint and scale consistency, and turned into a pose by RANSAC PnP and into residuals
//! of the servoing.
//!
//! ORB (Rublee et al. 2011) rather than SURF: it is free of patents, fast on one core, binary
//! (Hamming matching), and needs nothing beyond stable Rust; it is written here because no
//! maintained Rust crate offers ORB without an image-processing stack much larger than the
//! detector.

mod database;
mod localiser;
mod matching;
mod orb;
mod pnp;

pub use database::{
    DatabaseError, DatabaseParams, DescriptorKind, KeypointDatabase, ModelKeypoint,
    sample_configurations, shade_into,
};
pub use localiser::{Correspondence, KeypointLocaliser, KeypointParams, KeypointPose};
pub use matching::{KeypointMatch, MatchParams, Matcher};
pub use orb::{Keypoint, OrbDetector, OrbParams, hamming, pattern_fingerprint};
pub use pnp::{PnpParams, PnpResult, solve_pnp_ransac};
