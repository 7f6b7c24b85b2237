//! Errors of the feature-processing code.

use thiserror::Error;

/// What went wrong fitting or applying a feature model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FeatureError {
    /// No rows (or no columns) to work with.
    #[error("empty input: {0}")]
    Empty(String),
    /// A buffer has the wrong length for the declared dimensions.
    #[error("{what}: expected {expected} values, got {got}")]
    Shape {
        /// Which buffer.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A NaN or infinite value in the input, at this flat index.
    #[error("non-finite input value at index {0}")]
    NonFinite(usize),
    /// A parameter outside its valid range.
    #[error("invalid parameter: {0}")]
    Parameter(String),
    /// Fewer distinct points than requested mixture components.
    #[error("only {distinct} distinct points, cannot place {k} mixture components")]
    TooFewDistinct {
        /// Distinct points found.
        distinct: usize,
        /// Components requested.
        k: usize,
    },
    /// A factorisation failed (e.g. a covariance that is not positive definite).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Check that `x` holds whole rows of width `d` with finite values; returns the row count.
pub(crate) fn check_rows(x: &[f64], d: usize, what: &'static str) -> Result<usize, FeatureError> {
    if d == 0 {
        return Err(FeatureError::Parameter(format!(
            "{what}: dimension must be positive"
        )));
    }
    if x.is_empty() {
        return Err(FeatureError::Empty(format!("{what} has no rows")));
    }
    if !x.len().is_multiple_of(d) {
        return Err(FeatureError::Shape {
            what,
            expected: x.len().div_ceil(d) * d,
            got: x.len(),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(FeatureError::NonFinite(i));
    }
    Ok(x.len() / d)
}

/// Check that a single point has length `d` and finite coordinates.
pub(crate) fn check_point(x: &[f64], d: usize) -> Result<(), FeatureError> {
    if x.len() != d {
        return Err(FeatureError::Shape {
            what: "point",
            expected: d,
            got: x.len(),
        });
    }
    if let Some(i) = x.iter().position(|v| !v.is_finite()) {
        return Err(FeatureError::NonFinite(i));
    }
    Ok(())
}
