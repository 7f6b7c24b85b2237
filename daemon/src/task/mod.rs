//! Task gating (paper D): whether a grasp will serve a task (hand-over, pouring,
//! dish-washing), before it is executed (object and planned action features) and after
//! (with the final hand configuration and tactile features), from one Bayesian network per
//! task.
//!
//! - [`features`]: the tasks and Table I's feature groups;
//! - [`bn`]: discrete Bayesian networks — learning (BIC, spanning tree, hill climbing) and
//!   exact inference (junction tree);
//! - [`classify`]: kernel logistic regression (the discriminative baseline), the RBF SVM
//!   of the variable-selection wrapper, ROC/AUC and t-tests.

pub mod bn;
pub mod classify;
pub mod features;
