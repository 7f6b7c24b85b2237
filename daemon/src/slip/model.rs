//! The slip model: a GP for f_slip and one for τ_slip over the grasp features (paper B,
//! Eq. 7–8), trained from examples and stored as a versioned, human-readable TOML file.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::Feature;
use crate::gp::{FitOptions, GpError, GpRegression, SquaredExponential, fit_hyperparameters};

/// Format tag of a model file.
pub const MODEL_FORMAT: &str = "glance-slip-model";
/// Version of the model-file format this build reads and writes.
pub const MODEL_VERSION: u32 = 1;

/// The training action an example came from (paper B, Section V-A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum TrainingAction {
    /// Sliding the object along y_H with the other arm: gives f_slip (Fig. 7).
    Slide,
    /// Pushing the object on a corner: gives τ_slip (Fig. 8).
    Push,
    /// Rotating the hand about the fixed object: gives τ_slip, physically different (Fig. 9).
    Rotate,
}

impl TrainingAction {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Slide => "slide",
            Self::Push => "push",
            Self::Rotate => "rotate",
        }
    }

    /// Whether the action measures a torque (τ_slip) rather than a force.
    pub fn is_torsional(self) -> bool {
        !matches!(self, Self::Slide)
    }
}

/// One training example: grasp features and the measured peak.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainingExample {
    /// The action that produced it.
    pub action: TrainingAction,
    /// Grasp features, in the model's feature order.
    pub features: Vec<f64>,
    /// f_slip (N) for a slide, τ_slip (N·m) for a push or rotation.
    pub value: f64,
}

/// Errors loading, saving or training a slip model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The file cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not valid TOML or does not match the schema; the message names the line.
    #[error("{path}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// What is wrong and where.
        message: String,
    },
    /// A field has a bad value.
    #[error("{path}: field `{field}`: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// Not enough examples to train.
    #[error("need at least 2 {what} examples to train, got {got}")]
    TooFewExamples {
        /// Which output.
        what: &'static str,
        /// How many there were.
        got: usize,
    },
    /// An example has the wrong number of features.
    #[error("example has {got} features, the model uses {expected}")]
    FeatureCount {
        /// Features in the example.
        got: usize,
        /// Features of the model.
        expected: usize,
    },
    /// The GP could not be fitted.
    #[error("{what} GP: {source}")]
    Gp {
        /// Which output.
        what: &'static str,
        /// The GP error.
        source: GpError,
    },
}

/// A trained slip model.
#[derive(Debug, Clone)]
pub struct SlipModel {
    /// Input features, in order.
    pub features: Vec<Feature>,
    /// Width of the confidence band: the boundary is `mean − k σ` (paper B: k = 2).
    pub confidence_k: f64,
    /// GP of f_slip (N).
    pub f_slip: GpRegression,
    /// GP of τ_slip (N·m).
    pub tau_slip: GpRegression,
    /// Action the τ_slip GP was trained from.
    pub tau_action: TrainingAction,
    /// Free text: how the model was made.
    pub description: String,
    /// Options of the hyperparameter search, reused by [`Self::add_example`].
    pub fit_options: FitOptions,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ModelFile {
    format: String,
    version: u32,
    description: String,
    features: Vec<String>,
    confidence_k: f64,
    f_slip: GpFile,
    tau_slip: GpFile,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GpFile {
    action: TrainingAction,
    signal_std: f64,
    length_scales: Vec<f64>,
    noise_std: f64,
    log_marginal_likelihood: f64,
    inputs: Vec<Vec<f64>>,
    outputs: Vec<f64>,
}

impl SlipModel {
    /// Trains both GPs, hyperparameters by maximum marginal likelihood.
    pub fn train(
        features: Vec<Feature>,
        examples: &[TrainingExample],
        options: &FitOptions,
    ) -> Result<Self, ModelError> {
        let d = features.len();
        for e in examples {
            if e.features.len() != d {
                return Err(ModelError::FeatureCount {
                    got: e.features.len(),
                    expected: d,
                });
            }
        }
        let split = |torsional: bool| -> (Vec<Vec<f64>>, Vec<f64>) {
            examples
                .iter()
                .filter(|e| e.action.is_torsional() == torsional)
                .map(|e| (e.features.clone(), e.value))
                .unzip()
        };
        let (fx, fy) = split(false);
        let (tx, ty) = split(true);
        if fy.len() < 2 {
            return Err(ModelError::TooFewExamples {
                what: "f_slip (slide)",
                got: fy.len(),
            });
        }
        if ty.len() < 2 {
            return Err(ModelError::TooFewExamples {
                what: "tau_slip (push/rotate)",
                got: ty.len(),
            });
        }
        let tau_action = examples
            .iter()
            .find(|e| e.action.is_torsional())
            .map(|e| e.action)
            .unwrap_or(TrainingAction::Push);
        let f_slip = fit_hyperparameters(&fx, &fy, options).map_err(|source| ModelError::Gp {
            what: "f_slip",
            source,
        })?;
        let tau_slip = fit_hyperparameters(&tx, &ty, options).map_err(|source| ModelError::Gp {
            what: "tau_slip",
            source,
        })?;
        Ok(Self {
            features,
            confidence_k: 2.0,
            f_slip,
            tau_slip,
            tau_action,
            description: String::new(),
            fit_options: options.clone(),
        })
    }

    /// Adds one example online. The Cholesky factor is extended in O(n²); with `refit` the
    /// hyperparameters are then optimised again over all examples.
    pub fn add_example(
        &mut self,
        example: &TrainingExample,
        refit: bool,
    ) -> Result<(), ModelError> {
        if example.features.len() != self.features.len() {
            return Err(ModelError::FeatureCount {
                got: example.features.len(),
                expected: self.features.len(),
            });
        }
        let (gp, what) = if example.action.is_torsional() {
            (&mut self.tau_slip, "tau_slip")
        } else {
            (&mut self.f_slip, "f_slip")
        };
        gp.append(&example.features, example.value)
            .map_err(|source| ModelError::Gp { what, source })?;
        if refit {
            let x = gp.inputs();
            let y = gp.outputs().to_vec();
            *gp = fit_hyperparameters(&x, &y, &self.fit_options)
                .map_err(|source| ModelError::Gp { what, source })?;
        }
        Ok(())
    }

    /// The model as TOML text.
    pub fn to_toml(&self) -> String {
        let gp_file = |gp: &GpRegression, action| {
            let k = gp.kernel();
            GpFile {
                action,
                signal_std: k.signal_std,
                length_scales: k.length_scales.clone(),
                noise_std: k.noise_std,
                log_marginal_likelihood: gp.log_marginal_likelihood(),
                inputs: gp.inputs(),
                outputs: gp.outputs().to_vec(),
            }
        };
        let file = ModelFile {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            description: self.description.clone(),
            features: self.features.iter().map(|f| f.name()).collect(),
            confidence_k: self.confidence_k,
            f_slip: gp_file(&self.f_slip, TrainingAction::Slide),
            tau_slip: gp_file(&self.tau_slip, self.tau_action),
        };
        let body = toml::to_string(&file).expect("model serialises");
        format!(
            "# glance slip model (paper B: GP bounds on f_slip and tau_slip).\n\
             # Units: features as named (hand_* in m, grip_force in N); f_slip in N; tau_slip in N*m.\n{body}"
        )
    }

    /// Writes the model file.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        std::fs::write(path, self.to_toml()).map_err(|source| ModelError::Io {
            path: path.into(),
            source,
        })
    }

    /// Reads a model file.
    pub fn load(path: &Path) -> Result<Self, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_toml(&text, path)
    }

    /// Parses model text; `path` is only used in error messages.
    pub fn from_toml(text: &str, path: &Path) -> Result<Self, ModelError> {
        let file: ModelFile = toml::from_str(text).map_err(|e| ModelError::Parse {
            path: path.into(),
            message: e.to_string().trim_end().replace('\n', "\n  "),
        })?;
        let invalid = |field: &str, message: String| ModelError::Invalid {
            path: path.into(),
            field: field.into(),
            message,
        };
        if file.format != MODEL_FORMAT {
            return Err(invalid(
                "format",
                format!("expected {MODEL_FORMAT:?}, found {:?}", file.format),
            ));
        }
        if file.version != MODEL_VERSION {
            return Err(invalid(
                "version",
                format!(
                    "this glance reads version {MODEL_VERSION}, found {}",
                    file.version
                ),
            ));
        }
        let features = file
            .features
            .iter()
            .enumerate()
            .map(|(i, name)| {
                Feature::parse(name).map_err(|e| invalid(&format!("features[{i}]"), e.to_string()))
            })
            .collect::<Result<Vec<_>, _>>()?;
        if features.is_empty() {
            return Err(invalid("features", "at least one feature is needed".into()));
        }
        if !(file.confidence_k.is_finite() && file.confidence_k >= 0.0) {
            return Err(invalid(
                "confidence_k",
                format!("must be finite and ≥ 0, found {}", file.confidence_k),
            ));
        }
        let gp =
            |name: &'static str, g: GpFile| -> Result<(GpRegression, TrainingAction), ModelError> {
                if g.length_scales.len() != features.len() {
                    return Err(invalid(
                        &format!("{name}.length_scales"),
                        format!(
                            "{} values for {} features",
                            g.length_scales.len(),
                            features.len()
                        ),
                    ));
                }
                if g.inputs.len() != g.outputs.len() {
                    return Err(invalid(
                        &format!("{name}.outputs"),
                        format!("{} outputs for {} inputs", g.outputs.len(), g.inputs.len()),
                    ));
                }
                for (i, x) in g.inputs.iter().enumerate() {
                    if x.len() != features.len() {
                        return Err(invalid(
                            &format!("{name}.inputs[{i}]"),
                            format!("{} values for {} features", x.len(), features.len()),
                        ));
                    }
                }
                let kernel = SquaredExponential {
                    signal_std: g.signal_std,
                    length_scales: g.length_scales,
                    noise_std: g.noise_std,
                };
                let fitted = GpRegression::fit(kernel, &g.inputs, &g.outputs)
                    .map_err(|e| invalid(name, e.to_string()))?;
                Ok((fitted, g.action))
            };
        let (f_slip, _) = gp("f_slip", file.f_slip)?;
        let (tau_slip, tau_action) = gp("tau_slip", file.tau_slip)?;
        Ok(Self {
            features,
            confidence_k: file.confidence_k,
            f_slip,
            tau_slip,
            tau_action,
            description: file.description,
            fit_options: FitOptions::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn examples() -> Vec<TrainingExample> {
        let mut v = Vec::new();
        for i in 0..14 {
            let x = 0.02 + 0.26 * i as f64 / 13.0;
            v.push(TrainingExample {
                action: TrainingAction::Slide,
                features: vec![x],
                value: 8.0 + 2.0 * (10.0 * x).sin(),
            });
        }
        for i in 0..10 {
            let x = 0.03 + 0.24 * i as f64 / 9.0;
            v.push(TrainingExample {
                action: TrainingAction::Push,
                features: vec![x],
                value: 0.3 + 0.05 * (8.0 * x).cos(),
            });
        }
        v
    }

    #[test]
    fn round_trips_through_the_file() {
        let m =
            SlipModel::train(vec![Feature::HandX], &examples(), &FitOptions::default()).unwrap();
        let text = m.to_toml();
        let back = SlipModel::from_toml(&text, Path::new("m.toml")).unwrap();
        for x in [0.05, 0.15, 0.25] {
            let (a, b) = (m.f_slip.predict(&[x]), back.f_slip.predict(&[x]));
            assert!(
                (a.mean - b.mean).abs() < 1e-9 && (a.var_observed - b.var_observed).abs() < 1e-9
            );
            let (a, b) = (m.tau_slip.predict(&[x]), back.tau_slip.predict(&[x]));
            assert!((a.mean - b.mean).abs() < 1e-9);
        }
        assert_eq!(back.tau_action, TrainingAction::Push);
    }

    #[test]
    fn online_example_moves_the_prediction_towards_it() {
        let mut m =
            SlipModel::train(vec![Feature::HandX], &examples(), &FitOptions::default()).unwrap();
        let before = m.f_slip.predict(&[0.4]);
        let ex = TrainingExample {
            action: TrainingAction::Slide,
            features: vec![0.4],
            value: 12.0,
        };
        m.add_example(&ex, true).unwrap();
        let after = m.f_slip.predict(&[0.4]);
        assert!((after.mean - 12.0).abs() < (before.mean - 12.0).abs());
        assert!(after.var_latent < before.var_latent);
        assert_eq!(m.f_slip.len(), 15);
    }

    #[test]
    fn malformed_files_name_the_line_or_field() {
        let p = Path::new("bad.toml");
        let err = SlipModel::from_toml("format = \"glance-slip-model\"\nversion = [\n", p)
            .unwrap_err()
            .to_string();
        assert!(err.contains("bad.toml") && err.contains("line 2"), "{err}");
        let good = SlipModel::train(vec![Feature::HandX], &examples(), &FitOptions::default())
            .unwrap()
            .to_toml();
        let err = SlipModel::from_toml(&good.replace("version = 1", "version = 7"), p)
            .unwrap_err()
            .to_string();
        assert!(err.contains("`version`"), "{err}");
        let err = SlipModel::from_toml(&good.replace("\"hand_x\"", "\"elbow\""), p)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("features[0]") && err.contains("elbow"),
            "{err}"
        );
        let err = SlipModel::from_toml(&good.replacen("noise_std = ", "noise_std = -", 1), p)
            .unwrap_err()
            .to_string();
        assert!(err.contains("f_slip") && err.contains("noise_std"), "{err}");
    }

    #[test]
    fn training_needs_examples_of_both_kinds() {
        let only_slides: Vec<_> = examples()
            .into_iter()
            .filter(|e| e.action == TrainingAction::Slide)
            .collect();
        assert!(matches!(
            SlipModel::train(vec![Feature::HandX], &only_slides, &FitOptions::default()),
            Err(ModelError::TooFewExamples { .. })
        ));
    }
}
