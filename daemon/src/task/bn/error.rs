//! Errors of the Bayesian-network code.

use thiserror::Error;

/// What went wrong building, learning or querying a Bayesian network.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BnError {
    /// The parent sets contain a directed cycle through this variable.
    #[error("the graph has a directed cycle through variable '{0}'")]
    Cycle(String),
    /// A table or list has the wrong length.
    #[error("variable '{variable}': {what} has {got} entries, expected {expected}")]
    Shape {
        /// Variable concerned.
        variable: String,
        /// Which table or list.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A CPT row does not sum to one or holds a negative / non-finite entry.
    #[error("variable '{variable}': CPT row {row} is not a distribution (sum {sum})")]
    NotNormalised {
        /// Variable concerned.
        variable: String,
        /// Parent configuration index.
        row: usize,
        /// Row sum.
        sum: f64,
    },
    /// A name that is not a variable of the network or dataset.
    #[error("unknown variable '{0}'")]
    UnknownVariable(String),
    /// A state that the variable does not have (e.g. never seen in training).
    #[error("variable '{variable}' has no state '{state}' (known states: {known})")]
    UnknownState {
        /// Variable concerned.
        variable: String,
        /// The state asked for.
        state: String,
        /// The states it has, comma separated.
        known: String,
    },
    /// A state index outside a variable's cardinality.
    #[error("variable '{variable}': state index {index} out of range (cardinality {cardinality})")]
    StateIndex {
        /// Variable concerned.
        variable: String,
        /// The index.
        index: usize,
        /// The variable's number of states.
        cardinality: usize,
    },
    /// Two variables share a name, or a variable lists a state twice.
    #[error("duplicate name '{0}'")]
    Duplicate(String),
    /// The evidence has probability zero under the model.
    #[error("the evidence has probability zero under the model")]
    ImpossibleEvidence,
    /// No rows, or a variable with no states.
    #[error("empty input: {0}")]
    Empty(String),
    /// A malformed input file: where (file and line or row) and what.
    #[error("{location}: {message}")]
    Parse {
        /// File name and line / row, e.g. `grasps.csv row 12`.
        location: String,
        /// What is wrong there.
        message: String,
    },
}
