//! Task gating (paper D): whether a grasp will serve a task (hand-over, pouring,
//! dish-washing), before it is executed (object and planned action features) and after
//! (with the final hand configuration and tactile features), from one Bayesian network per
//! task.
//!
//! - [`features`]: the tasks and Table I's feature groups;
//! - [`bn`]: discrete Bayesian networks — learning (BIC, spanning tree, hill climbing) and
//!   exact inference (junction tree);
//! - [`classify`]: kernel logistic regression (the discriminative baseline), the RBF SVM
//!   of the variable-selection wrapper, ROC/AUC and t-tests;
//! - [`select`]: kernel PCA, Gaussian-mixture discretisation, HITON Markov blankets;
//! - [`representation`], [`selection`]: paper D's model selection for one task;
//! - [`gate`]: the trained model file and the engine that answers both guards;
//! - [`evaluation`]: the 50 hold-out trials of Table II and Fig. 5;
//! - [`table_model`]: a network learned from any table (`glance bn learn`).

pub mod bn;
pub mod classify;
pub mod evaluation;
pub mod features;
pub mod gate;
pub mod representation;
pub mod select;
pub mod selection;
pub mod table_model;
