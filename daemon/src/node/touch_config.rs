//! `glance-touchd` configuration: `[ipc]` and `[touch]` of the TOML file.

use std::path::{Path, PathBuf};

use glance_ipc::ServicePrefix;
use serde::{Deserialize, Serialize};

use super::ConfigError;
use super::config::IpcSection;
use crate::touch::exploration::ExplorationParams;
use crate::touch::planner::Strategy;

/// `[touch]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TouchSection {
    /// How the next touch is chosen: `ordered` (maximum variance), `random`, `exhaustive`.
    pub strategy: Strategy,
    /// Seed of the random strategy.
    pub seed: u64,
    /// Register each view after a touch to the first one (ICP) and move the touch into the
    /// first view's frame; off, contacts are integrated as they come.
    pub register: bool,
    /// Reference library for category scores (`glance experiment touch` writes one).
    pub references: Option<PathBuf>,
    /// If set, after every update write `model.ply` (mesh with the variance per vertex),
    /// `visual.csv` and `tactile.csv` (the model's points, first view's frame) here.
    pub snapshot_dir: Option<PathBuf>,
    /// `[touch.exploration]`: surface, planner, descriptor and ICP parameters.
    pub exploration: ExplorationParams,
}

impl Default for TouchSection {
    fn default() -> Self {
        Self {
            strategy: Strategy::Ordered,
            seed: 1,
            register: true,
            references: None,
            snapshot_dir: None,
            exploration: ExplorationParams::default(),
        }
    }
}

/// The whole `glance-touchd` configuration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TouchdConfig {
    /// `[ipc]`.
    pub ipc: IpcSection,
    /// `[touch]`.
    pub touch: TouchSection,
}

impl TouchdConfig {
    /// Reads and validates a config file; a relative `touch.references` is relative to it.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let mut cfg: Self = super::config::read_toml(path)?;
        if let Some(r) = &cfg.touch.references
            && r.is_relative()
        {
            cfg.touch.references = Some(path.parent().unwrap_or(Path::new(".")).join(r));
        }
        cfg.validate(path)?;
        Ok(cfg)
    }

    /// Checks the values the algorithms do not check themselves.
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |field: &str, message: String| ConfigError::Invalid {
            path: path.into(),
            field: field.into(),
            message,
        };
        ServicePrefix::new(&self.ipc.prefix).map_err(|e| bad("ipc.prefix", e.to_string()))?;
        let p = &self.touch.exploration.planner;
        if p.n_angles == 0 || p.n_heights == 0 {
            return Err(bad(
                "touch.exploration.planner",
                "n_angles and n_heights must be ≥ 1".into(),
            ));
        }
        let d = &self.touch.exploration.descriptor;
        if d.curvature_samples < 10 || !(d.mmd_sigma.is_finite() && d.mmd_sigma > 0.0) {
            return Err(bad(
                "touch.exploration.descriptor",
                "curvature_samples ≥ 10 and mmd_sigma > 0 required".into(),
            ));
        }
        Ok(())
    }

    /// The service prefix.
    pub fn prefix(&self) -> ServicePrefix {
        ServicePrefix::new(&self.ipc.prefix).unwrap_or_default()
    }

    /// The defaults as TOML.
    pub fn default_toml() -> String {
        toml::to_string_pretty(&Self::default()).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_round_trip_and_errors_name_the_key() {
        let text = TouchdConfig::default_toml();
        let back: TouchdConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, TouchdConfig::default());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.toml");
        std::fs::write(&path, "[touch]\nstrategy = \"best\"\n").unwrap();
        let e = TouchdConfig::load(&path).unwrap_err().to_string();
        assert!(e.contains("t.toml") && e.contains("strategy"), "{e}");
        std::fs::write(&path, "[touch.exploration.planner]\nn_angles = 0\n").unwrap();
        let e = TouchdConfig::load(&path).unwrap_err().to_string();
        assert!(e.contains("touch.exploration.planner"), "{e}");
        std::fs::write(&path, "[touch]\nreferences = \"refs.json\"\n").unwrap();
        let c = TouchdConfig::load(&path).unwrap();
        assert_eq!(c.touch.references, Some(dir.path().join("refs.json")));
    }
}
