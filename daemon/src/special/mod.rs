//! Special functions shared by the statistical tests: ln Γ and the regularised incomplete
//! gamma (χ² p-values of the HITON G² test and of the touch planner's MMD test), and the
//! regularised incomplete beta (Student-t p-values of the gate experiment's t-tests).

pub mod beta;
pub mod gamma;
