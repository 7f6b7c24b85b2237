//! Discriminative learners and evaluation statistics for paper D's comparison
//! ("A Probabilistic Framework for Task-Oriented Grasp Stability Assessment",
//! Bekiroglu et al.): Kernel Logistic Regression (paper D, Section II-A, Eq. 1–2),
//! an RBF C-SVM used as the wrapper classifier of HITON variable selection
//! (paper D, Section V-2), ROC/AUC evaluation (paper D, Fig. 5 and Tab. II) and the
//! one-sided two-sample t-tests behind "full Δ0.07 > partial".

pub mod error;
mod folds;
pub mod kernel;
pub mod klr;
pub mod roc;
mod simd_state;

pub mod standardise;
pub mod svm;
pub mod ttest;

pub use error::LearnerError;
pub use klr::cv::{CvCell, CvMetric, KlrCv, KlrCvConfig, KlrCvResult};
pub use klr::{Bandwidth, BasisSelection, FitReport, Klr, KlrConfig};
pub use roc::{auc, fpr_grid, mean_roc, roc_curve, trapezoid_area};
pub use standardise::Standardiser;
pub use svm::{Svm, SvmConfig, cross_validated_accuracy};
pub use ttest::{TTestResult, Variance, one_sided_t_test, student_t_sf};
