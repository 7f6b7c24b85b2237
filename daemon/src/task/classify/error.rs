//! Error type shared by all learners in this crate.

use thiserror::Error;

/// Why a learner or statistic could not be computed from the given data.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LearnerError {
    /// The input had no rows (or a required group was empty).
    #[error("empty input: {0}")]
    Empty(&'static str),
    /// Row lengths, label counts or vector lengths do not agree.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// A NaN or infinite value was found where finite numbers are required.
    #[error("non-finite value in {0}")]
    NotFinite(&'static str),
    /// Training labels (or a CV fold) contain only one class.
    #[error("both classes are required: {0}")]
    SingleClass(&'static str),
    /// A hyper-parameter is out of its valid range.
    #[error("invalid parameter: {0}")]
    InvalidParameter(String),
    /// A statistic is undefined for these data (e.g. zero variance in a t-test).
    #[error("degenerate data: {0}")]
    Degenerate(String),
    /// A linear-algebra step failed (should not happen for valid inputs).
    #[error("numerical failure: {0}")]
    Numerical(String),
}

/// Checks that `x` is a non-empty rectangular table of finite numbers matching
/// `labels` in length; returns the number of columns.
pub(crate) fn check_table(x: &[Vec<f64>], n_labels: usize) -> Result<usize, LearnerError> {
    let first = x.first().ok_or(LearnerError::Empty("feature rows"))?;
    let d = first.len();
    if d == 0 {
        return Err(LearnerError::Empty("feature columns"));
    }
    if x.len() != n_labels {
        return Err(LearnerError::Shape(format!(
            "{} rows but {} labels",
            x.len(),
            n_labels
        )));
    }
    for (i, row) in x.iter().enumerate() {
        if row.len() != d {
            return Err(LearnerError::Shape(format!(
                "row {i} has {} columns, expected {d}",
                row.len()
            )));
        }
        if row.iter().any(|v| !v.is_finite()) {
            return Err(LearnerError::NotFinite("feature rows"));
        }
    }
    Ok(d)
}

/// Checks that both classes occur in `y`.
pub(crate) fn check_two_classes(y: &[bool], what: &'static str) -> Result<(), LearnerError> {
    let pos = y.iter().filter(|&&v| v).count();
    if pos == 0 || pos == y.len() {
        return Err(LearnerError::SingleClass(what));
    }
    Ok(())
}
