//! Model-selection building blocks of paper D, Section V: Kernel PCA for dimensionality
//! reduction (V-1), Gaussian-mixture discretisation (Eq. 4, V-3) and HITON Markov-blanket
//! variable selection (V-2) with the G² conditional-independence test.

pub mod citest;
pub mod discretise;
pub mod error;
pub mod gmm;
pub mod hiton;
pub mod kmeanspp;
pub mod kpca;

pub use citest::{CiTestResult, g2_test};
pub use discretise::GmmDiscretiser;
pub use error::FeatureError;
pub use gmm::{Gmm, GmmParams};
pub use hiton::{HitonParams, hiton_mb, hiton_pc};
pub use kpca::{Kernel, Kpca, KpcaParams};
