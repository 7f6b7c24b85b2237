//! The trained gate: per task, the selected feature groups with their projection (kernel
//! PCA) and discretisation (Gaussian mixture), and the Bayesian network over them and the
//! binary task variable (paper D, Sec. III-B, V). One network answers both guards of
//! Fig. 7: PLANNED (O, A₁₋₃ observed) and EXECUTED (also A₄, H), by inference with
//! whatever evidence there is.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::bn::junction_tree::JunctionTree;
use super::bn::{BnError, Network};
use super::features::{FeatureGroup, Task};
use super::select::discretise::GmmDiscretiser;
use super::select::kpca::Kpca;

/// Version of the model file layout.
pub const GATE_MODEL_VERSION: u32 = 1;

/// Errors loading or using a gate model.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GateError {
    /// The file cannot be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not a gate model.
    #[error("{path}: {message}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong (JSON error with line and column, or the inconsistency).
        message: String,
    },
    /// The model has no network for this task.
    #[error("the model has no network for task '{}'", .0.column())]
    NoTask(Task),
    /// A feature vector of the wrong length.
    #[error("feature vector has {got} values, expected {expected}")]
    FeatureLength {
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A feature could not be encoded.
    #[error("feature group '{group}': {message}")]
    Encode {
        /// Table I name of the group.
        group: &'static str,
        /// What failed.
        message: String,
    },
    /// Inference failed.
    #[error(transparent)]
    Inference(#[from] BnError),
}

/// How one feature group becomes a discrete state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Encoder {
    /// A categorical value (object class): the state of the nearest listed value.
    Categorical {
        /// The raw value of each state.
        values: Vec<f64>,
    },
    /// Continuous: optional kernel PCA to the low dimension, then the mixture component of
    /// highest posterior (paper D, Eq. 4).
    Continuous {
        /// Projection (for the groups Table I reduces).
        projection: Option<Box<Kpca>>,
        /// Discretisation of the (projected) value.
        discretiser: Box<GmmDiscretiser>,
    },
}

impl Encoder {
    /// Dimension of the continuous representation (after projection); 1 for categorical.
    pub fn low_dim(&self, group: FeatureGroup) -> usize {
        match self {
            Encoder::Categorical { .. } => 1,
            Encoder::Continuous { projection, .. } => projection
                .as_ref()
                .map_or(group.raw_dim(), |k| k.components()),
        }
    }

    /// Writes the continuous representation of `raw` (the group's raw values) into `out`.
    pub fn represent(
        &self,
        group: FeatureGroup,
        raw: &[f64],
        out: &mut [f64],
    ) -> Result<(), GateError> {
        match self {
            Encoder::Categorical { .. } => out[0] = raw[0],
            Encoder::Continuous { projection, .. } => match projection {
                Some(k) => k.project_into(raw, out).map_err(|e| GateError::Encode {
                    group: group.name(),
                    message: e.to_string(),
                })?,
                None => out.copy_from_slice(raw),
            },
        }
        Ok(())
    }

    /// The discrete state of a continuous representation `low`.
    pub fn state(&self, group: FeatureGroup, low: &[f64]) -> Result<usize, GateError> {
        match self {
            Encoder::Categorical { values } => Ok(nearest(values, low[0])),
            Encoder::Continuous { discretiser, .. } => discretiser
                .state(low)
                .map(|s| s as usize)
                .map_err(|e| GateError::Encode {
                    group: group.name(),
                    message: e.to_string(),
                }),
        }
    }

    /// Number of states.
    pub fn states(&self) -> usize {
        match self {
            Encoder::Categorical { values } => values.len(),
            Encoder::Continuous { discretiser, .. } => discretiser.states(),
        }
    }
}

fn nearest(values: &[f64], x: f64) -> usize {
    let mut best = (0, f64::INFINITY);
    for (i, &v) in values.iter().enumerate() {
        let d = (v - x).abs();
        if d < best.1 {
            best = (i, d);
        }
    }
    best.0
}

/// A selected feature group of a task model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GateVariable {
    /// Which group.
    pub group: FeatureGroup,
    /// Raw values → state.
    pub encoder: Encoder,
}

/// The network of one task: node 0 is the task variable T (states `false`, `true`), node
/// `i + 1` is `variables[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskModel {
    /// The task.
    pub task: Task,
    /// Selected groups, in network order after T.
    pub variables: Vec<GateVariable>,
    /// The Bayesian network.
    pub network: Network,
    /// Accept when p(T = true | evidence) ≥ this.
    pub threshold: f64,
}

impl TaskModel {
    /// Checks that the network matches the variables.
    fn check(&self) -> Result<(), String> {
        let net = &self.network;
        if net.len() != self.variables.len() + 1 || net.cardinality(0) != 2 {
            return Err(format!(
                "task '{}': the network has {} nodes (T binary plus one per variable expected, {} variables)",
                self.task.column(),
                net.len(),
                self.variables.len()
            ));
        }
        for (i, v) in self.variables.iter().enumerate() {
            if net.cardinality(i + 1) != v.encoder.states() {
                return Err(format!(
                    "task '{}': node '{}' has {} states, its encoder {}",
                    self.task.column(),
                    v.group.name(),
                    net.cardinality(i + 1),
                    v.encoder.states()
                ));
            }
        }
        for v in &self.variables {
            let name = v.group.name();
            match &v.encoder {
                Encoder::Categorical { values } if values.is_empty() => {
                    return Err(format!(
                        "task '{}': '{name}' has no states",
                        self.task.column()
                    ));
                }
                Encoder::Categorical { .. } => {}
                Encoder::Continuous {
                    projection,
                    discretiser,
                } => {
                    let input = projection
                        .as_ref()
                        .map_or(v.group.raw_dim(), |k| k.input_dim());
                    if input != v.group.raw_dim() || discretiser.dim() != v.encoder.low_dim(v.group)
                    {
                        return Err(format!(
                            "task '{}': '{name}' encoder takes {input} values into {} dimensions, the group has {} raw values and its mixture {} dimensions",
                            self.task.column(),
                            v.encoder.low_dim(v.group),
                            v.group.raw_dim(),
                            discretiser.dim()
                        ));
                    }
                }
            }
        }
        if !(0.0..=1.0).contains(&self.threshold) {
            return Err(format!(
                "task '{}': threshold {} not in 0…1",
                self.task.column(),
                self.threshold
            ));
        }
        Ok(())
    }
}

/// The gate model file: one network per task.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GateModel {
    /// [`GATE_MODEL_VERSION`].
    pub version: u32,
    /// The task networks.
    pub models: Vec<TaskModel>,
}

impl GateModel {
    /// A model of the given task networks.
    pub fn new(models: Vec<TaskModel>) -> Self {
        Self {
            version: GATE_MODEL_VERSION,
            models,
        }
    }

    /// Reads and checks a model file.
    pub fn load(path: &Path) -> Result<Self, GateError> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| GateError::Io {
            path: name.clone(),
            source,
        })?;
        let model: Self = serde_json::from_str(&text).map_err(|e| GateError::Format {
            path: name.clone(),
            message: e.to_string(),
        })?;
        let bad = |message: String| GateError::Format {
            path: name.clone(),
            message,
        };
        if model.version != GATE_MODEL_VERSION {
            return Err(bad(format!(
                "model version {}, this build reads {GATE_MODEL_VERSION}",
                model.version
            )));
        }
        for (i, m) in model.models.iter().enumerate() {
            m.check().map_err(&bad)?;
            if model.models[..i].iter().any(|o| o.task == m.task) {
                return Err(bad(format!("two networks for task '{}'", m.task.column())));
            }
        }
        Ok(model)
    }

    /// Writes the model as JSON.
    pub fn save(&self, path: &Path) -> Result<(), GateError> {
        let text = serde_json::to_string(self).map_err(|e| GateError::Format {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        std::fs::write(path, text).map_err(|source| GateError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// The tasks it has networks for.
    pub fn tasks(&self) -> impl Iterator<Item = Task> + '_ {
        self.models.iter().map(|m| m.task)
    }

    /// The network of `task`.
    pub fn model(&self, task: Task) -> Option<&TaskModel> {
        self.models.iter().find(|m| m.task == task)
    }

    /// Sets every task's acceptance threshold.
    pub fn set_threshold(&mut self, threshold: f64) {
        for m in &mut self.models {
            m.threshold = threshold;
        }
    }
}

/// A gate model ready to answer queries: a junction tree per task and scratch buffers, so
/// a query allocates nothing.
pub struct GateEngine {
    model: GateModel,
    trees: Vec<JunctionTree>,
    low: Vec<f64>,
    evidence: Vec<(usize, usize)>,
    posterior: [f64; 2],
}

impl GateEngine {
    /// Compiles every task network into a junction tree.
    pub fn new(model: GateModel) -> Result<Self, GateError> {
        let trees = model
            .models
            .iter()
            .map(|m| JunctionTree::new(&m.network))
            .collect::<Result<Vec<_>, _>>()?;
        let low = model
            .models
            .iter()
            .flat_map(|m| m.variables.iter().map(|v| v.encoder.low_dim(v.group)))
            .max()
            .unwrap_or(1);
        let evidence = Vec::with_capacity(FeatureGroup::ALL.len());
        Ok(Self {
            model,
            trees,
            low: vec![0.0; low.max(1)],
            evidence,
            posterior: [0.0; 2],
        })
    }

    fn index(&self, task: Task) -> Result<usize, GateError> {
        self.model
            .models
            .iter()
            .position(|m| m.task == task)
            .ok_or(GateError::NoTask(task))
    }

    /// The model.
    pub fn model(&self) -> &GateModel {
        &self.model
    }

    /// The discrete evidence for `task` from a raw feature vector: planned groups only, or
    /// all (`executed`).
    pub fn evidence(
        &mut self,
        task: Task,
        executed: bool,
        raw: &[f64],
    ) -> Result<&[(usize, usize)], GateError> {
        let m = self.index(task)?;
        if raw.len() != glance_ipc::GRASP_FEATURES {
            return Err(GateError::FeatureLength {
                expected: glance_ipc::GRASP_FEATURES,
                got: raw.len(),
            });
        }
        self.evidence.clear();
        for (i, v) in self.model.models[m].variables.iter().enumerate() {
            if !(executed || v.group.planned()) {
                continue;
            }
            let low = &mut self.low[..v.encoder.low_dim(v.group)];
            v.encoder.represent(v.group, &raw[v.group.range()], low)?;
            self.evidence.push((i + 1, v.encoder.state(v.group, low)?));
        }
        Ok(&self.evidence)
    }

    /// p(task succeeds | features) and the task's threshold (paper D, Sec. VI-D).
    pub fn p_success(
        &mut self,
        task: Task,
        executed: bool,
        raw: &[f64],
    ) -> Result<(f64, f64), GateError> {
        self.evidence(task, executed, raw)?;
        let m = self.index(task)?;
        self.trees[m].posterior(&self.evidence, 0, &mut self.posterior)?;
        Ok((self.posterior[1], self.model.models[m].threshold))
    }
}
