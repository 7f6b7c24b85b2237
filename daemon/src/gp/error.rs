/// Errors of GP construction and fitting.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GpError {
    /// No training data.
    #[error("a GP needs at least one training point")]
    Empty,
    /// Inputs and outputs disagree in count, or inputs in dimension.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// A training input or output is NaN or infinite.
    #[error("training point {index} is not finite")]
    NotFinite {
        /// Index of the offending point.
        index: usize,
    },
    /// A hyperparameter is not positive and finite.
    #[error("hyperparameter {name} = {value} must be positive and finite")]
    BadHyperparameter {
        /// Name of the hyperparameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// The covariance matrix is not numerically positive definite.
    #[error("covariance matrix is not positive definite (pivot {index}); increase the noise")]
    NotPositiveDefinite {
        /// Index of the failing pivot.
        index: usize,
    },
    /// No restart of the hyperparameter search produced a finite likelihood.
    #[error("hyperparameter optimisation failed from every start")]
    OptimisationFailed,
}
