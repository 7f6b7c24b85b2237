//! Discrete Bayesian networks (paper D, Sec. III-B, III-C): the network and dataset types,
//! CPT fitting with Dirichlet smoothing, the BIC score, a Chow–Liu maximum weight spanning
//! tree as the initial DAG, greedy hill climbing in DAG space, exact inference by the
//! junction tree algorithm, BIF and CSV input, forward sampling and structural Hamming
//! distances.

pub mod bif;
pub mod data;
pub mod error;
pub mod hill_climb;
pub mod junction_tree;
pub mod mwst;
pub mod network;
pub mod params;
pub mod potential;
pub mod sample;
pub mod score;
pub mod shd;
pub mod table;
#[cfg(test)]
mod testgen;
pub mod tree;
pub mod triangulate;

pub use bif::{parse_bif, read_bif, write_bif};
pub use data::DiscreteData;
pub use error::BnError;
pub use hill_climb::{AppliedMove, HillClimbOptions, HillClimbResult, Move, hill_climb, learn_dag};
pub use junction_tree::JunctionTree;
pub use mwst::{chow_liu, maximum_spanning_tree, mutual_information_matrix};
pub use network::{Network, Variable};
pub use params::{family_counts, fit_cpts};
pub use sample::sample;
pub use score::{BicScorer, bic, bic_local, log_likelihood};
pub use shd::{Pdag, cpdag, shd_cpdag, shd_dag};
pub use table::Table;

/// An invalid numeric option (negative pseudo-count, out-of-range root, ...), reported
/// through [`BnError::Parse`] with the option's name as the location.
pub(crate) fn invalid_option(name: &str, message: String) -> BnError {
    BnError::Parse {
        location: format!("option '{name}'"),
        message,
    }
}
