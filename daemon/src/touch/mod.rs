//! Touch planning (paper A, Björkman et al., *Enhancing Visual Perception of Shape through
//! Tactile Glances*): a GP implicit surface of an unknown object from a one-sided point
//! cloud and tactile contacts, the touch of maximum variance, ICP re-registration, and
//! shape descriptors (curvatures with a kernel two-sample test, 3-D Zernike moments) that
//! group objects into categories by spectral embedding and k-means.

pub mod curvature;
pub mod descriptor;
mod error;
pub mod exploration;
pub mod export;
pub mod hand;
pub mod icp;
pub mod marching;
mod marching_tables;
pub mod metrics;
pub mod mmd;
pub mod planner;
pub mod references;
pub mod spectral;
pub mod surface;
#[cfg(test)]
mod test_rng;
pub mod zernike;

pub use error::TouchError;
pub use surface::{ImplicitSurface, SurfaceParams};
