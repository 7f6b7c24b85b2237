//! A library of reference shapes with known categories, and category scores of a new shape
//! against it (paper A's end goal: "determine which grasping action the object would
//! afford" from its category).

use std::path::Path;

use super::descriptor::{Describer, ShapeDescriptor};
use super::mmd;

/// One reference shape: its curvature sample and Zernike norms.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceShape {
    /// Object name.
    pub name: String,
    /// Category name.
    pub category: String,
    /// Curvature sample [k1, k2], 1/cm.
    pub curvatures: Vec<[f64; 2]>,
    /// Zernike norms.
    pub zernike: Vec<f64>,
}

/// Errors of reading a reference library.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReferenceError {
    /// The file cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not a reference library.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: String,
        /// What and where.
        message: String,
    },
}

/// Reference shapes grouped by category.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ReferenceLibrary {
    /// Category names, in score order.
    pub categories: Vec<String>,
    /// The shapes.
    pub shapes: Vec<ReferenceShape>,
    /// Kernel width σ of the two-sample test the curvatures are compared with, 1/cm.
    pub mmd_sigma: f64,
    /// Scale τ of the similarity exp(−d²/2τ²): the median distance between references.
    pub scale: f64,
}

impl ReferenceLibrary {
    /// A library from named, categorised descriptors.
    pub fn new(entries: &[(String, String, &ShapeDescriptor)], describer: &Describer) -> Self {
        let mut categories: Vec<String> = Vec::new();
        for (_, c, _) in entries {
            if !categories.contains(c) {
                categories.push(c.clone());
            }
        }
        let mut d = Vec::new();
        for (i, a) in entries.iter().enumerate() {
            for b in &entries[i + 1..] {
                d.push(describer.curvature_distance(a.2, b.2));
            }
        }
        d.sort_by(f64::total_cmp);
        let scale = d.get(d.len() / 2).copied().unwrap_or(1.0).max(1e-12);
        Self {
            categories,
            shapes: entries
                .iter()
                .map(|(n, c, s)| ReferenceShape {
                    name: n.clone(),
                    category: c.clone(),
                    curvatures: s.curvatures.clone(),
                    zernike: s.zernike.norms.clone(),
                })
                .collect(),
            mmd_sigma: describer.params().mmd_sigma,
            scale,
        }
    }

    /// Reads a library written by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self, ReferenceError> {
        let text = std::fs::read_to_string(path).map_err(|source| ReferenceError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let lib: Self = serde_json::from_str(&text).map_err(|e| ReferenceError::Format {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let bad = |message: String| ReferenceError::Format {
            path: path.display().to_string(),
            message,
        };
        if lib.categories.is_empty() || lib.shapes.is_empty() {
            return Err(bad("no categories or no shapes".into()));
        }
        if !(lib.scale.is_finite() && lib.scale > 0.0 && lib.mmd_sigma > 0.0) {
            return Err(bad(format!(
                "scale {} and mmd_sigma {} must be positive",
                lib.scale, lib.mmd_sigma
            )));
        }
        for s in &lib.shapes {
            if !lib.categories.contains(&s.category) {
                return Err(bad(format!(
                    "shape {}: unknown category {}",
                    s.name, s.category
                )));
            }
            if s.curvatures.len() < 2 || s.curvatures.iter().flatten().any(|v| !v.is_finite()) {
                return Err(bad(format!(
                    "shape {}: curvatures missing or not finite",
                    s.name
                )));
            }
        }
        Ok(lib)
    }

    /// Writes the library as JSON.
    pub fn save(&self, path: &Path) -> Result<(), ReferenceError> {
        let text = serde_json::to_string(self).map_err(|e| ReferenceError::Format {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(path, text).map_err(|source| ReferenceError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Score per category, summing to 1: the mean similarity exp(−d²/2τ²) of the shape's
    /// curvatures to the category's references, d = √MMD².
    pub fn scores(&self, shape: &ShapeDescriptor) -> Vec<f64> {
        let mut sums = vec![0.0; self.categories.len()];
        let mut counts = vec![0usize; self.categories.len()];
        for r in &self.shapes {
            let Some(c) = self.categories.iter().position(|c| *c == r.category) else {
                continue;
            };
            let d2 = mmd::mmd_squared(&shape.curvatures, &r.curvatures, self.mmd_sigma).max(0.0);
            sums[c] += (-d2 / (2.0 * self.scale * self.scale)).exp();
            counts[c] += 1;
        }
        let means: Vec<f64> = sums
            .iter()
            .zip(&counts)
            .map(|(s, &n)| if n > 0 { s / n as f64 } else { 0.0 })
            .collect();
        let total: f64 = means.iter().sum();
        if total > 0.0 {
            means.iter().map(|m| m / total).collect()
        } else {
            vec![1.0 / means.len() as f64; means.len()]
        }
    }
}
