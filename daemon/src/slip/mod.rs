//! Slip boundary of paper B (Viña et al., *Predicting Slippage and Learning Manipulation
//! Affordances through Gaussian Process Regression*).
//!
//! - [`friction`]: the friction model (Eq. 1–4) and the linear boundary (Eq. 10);
//! - [`peak`]: f_slip / τ_slip from the F/T profile of a training action (Fig. 3, 7);
//! - [`episodes`]: grasp episodes of a recorded stream, one training example each;
//! - [`model`]: one GP for f_slip and one for τ_slip over the grasp features (Eq. 7–8), the
//!   versioned model file;
//! - [`monitor`]: the per-sample margin of the measured wrench to the boundary (Eq. 9–10) and
//!   the predicted slip mode (Section IV).

pub mod episodes;
pub mod features;
pub mod friction;
pub mod model;
pub mod monitor;
pub mod peak;
pub mod training;

pub use features::{Feature, FeatureError};
pub use model::{ModelError, SlipModel, TrainingAction, TrainingExample};
pub use monitor::{Boundary, SensorMount, SlipEvaluation, SlipMonitor};
pub use peak::{PeakError, PeakOptions, extract_peak};
