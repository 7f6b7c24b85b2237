//! Gaussian-process regression core, shared by the slip boundary (paper B) and, later, the
//! touch planner's implicit surfaces (paper A).
//!
//! Exact inference by Cholesky factorisation (faer), log marginal likelihood with its analytic
//! gradient, hyperparameters by maximising it from several starts, and an allocation-free
//! predictive mean and variance for hot loops.

mod error;
mod hyper;
mod kernel;
mod optimize;
mod regression;

pub use error::GpError;
pub use hyper::{FitOptions, fit_hyperparameters};
pub use kernel::{Covariance, SquaredExponential, ThinPlate};
pub use optimize::{Minimizer, MinimizerReport};
pub use regression::{GpRegression, Prediction};
