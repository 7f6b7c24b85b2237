//! The on-disk form of [`super::Gmm`]: weights, means and covariances, refactorised and
//! validated on load so a corrupt model file is an error, never a panic or NaN later.

use serde::Deserialize;

use super::{Component, Gmm};
use crate::task::select::error::{FeatureError, check_point};

/// The serialised form of [`Gmm`], validated (shapes, weights, positive definiteness) on load.
#[derive(Deserialize)]
pub(super) struct GmmFile {
    dim: usize,
    components: Vec<ComponentFile>,
    log_likelihood: f64,
}

#[derive(Deserialize)]
struct ComponentFile {
    weight: f64,
    mean: Vec<f64>,
    cov: Vec<f64>,
}

impl TryFrom<GmmFile> for Gmm {
    type Error = FeatureError;

    fn try_from(f: GmmFile) -> Result<Self, FeatureError> {
        if f.dim == 0 || f.components.is_empty() {
            return Err(FeatureError::Empty("GMM file has no components".into()));
        }
        let mut components = Vec::with_capacity(f.components.len());
        for c in f.components {
            check_point(&c.mean, f.dim)?;
            check_point(&c.cov, f.dim * f.dim)?;
            let d = f.dim;
            let asymmetric = (0..d * d).any(|t| {
                let (a, b) = (c.cov[t], c.cov[(t % d) * d + t / d]);
                (a - b).abs() > 1e-9 * a.abs().max(b.abs()).max(1.0)
            });
            if asymmetric {
                return Err(FeatureError::Parameter(
                    "GMM file: covariance not symmetric".into(),
                ));
            }
            if !(c.weight > 0.0 && c.weight <= 1.0) {
                return Err(FeatureError::Parameter(format!(
                    "GMM file: component weight {} outside (0, 1]",
                    c.weight
                )));
            }
            components.push(Component::new(c.weight, c.mean, c.cov)?);
        }
        let total: f64 = components.iter().map(|c| c.weight).sum();
        if (total - 1.0).abs() > 1e-6 {
            return Err(FeatureError::Parameter(format!(
                "GMM file: weights sum to {total}, not 1"
            )));
        }
        Ok(Self {
            dim: f.dim,
            components,
            log_likelihood: f.log_likelihood,
            trace: Vec::new(),
        })
    }
}
