//! `glance-gated` configuration: `[ipc]` and `[gate]` of the TOML file.

use std::path::{Path, PathBuf};

use glance_ipc::ServicePrefix;
use serde::{Deserialize, Serialize};

use super::ConfigError;
use super::config::IpcSection;

/// `[gate]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GateSection {
    /// The trained gate model (`glance experiment gate` writes `gate-model.json`). Required.
    pub model: Option<PathBuf>,
    /// Acceptance threshold on p(task succeeds), overriding each task's trained threshold.
    pub threshold: Option<f64>,
    /// How long the server sleeps when no query is waiting (µs): the worst-case added
    /// latency of a query.
    pub idle_poll_us: u64,
}

impl Default for GateSection {
    fn default() -> Self {
        Self {
            model: None,
            threshold: None,
            idle_poll_us: 200,
        }
    }
}

/// The whole `glance-gated` configuration.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GatedConfig {
    /// `[ipc]`.
    pub ipc: IpcSection,
    /// `[gate]`.
    pub gate: GateSection,
}

impl GatedConfig {
    /// Reads and validates a config file; a relative `gate.model` is relative to it.
    pub fn load(path: &Path) -> Result<Self, ConfigError> {
        let mut cfg: Self = super::config::read_toml(path)?;
        if let Some(m) = &cfg.gate.model
            && m.is_relative()
        {
            cfg.gate.model = Some(path.parent().unwrap_or(Path::new(".")).join(m));
        }
        cfg.validate(path)?;
        Ok(cfg)
    }

    /// Checks the values (a missing `gate.model` is reported when the gate starts, after
    /// command-line overrides).
    pub fn validate(&self, path: &Path) -> Result<(), ConfigError> {
        let bad = |field: &str, message: String| ConfigError::Invalid {
            path: path.into(),
            field: field.into(),
            message,
        };
        ServicePrefix::new(&self.ipc.prefix).map_err(|e| bad("ipc.prefix", e.to_string()))?;
        if let Some(t) = self.gate.threshold
            && !(0.0..=1.0).contains(&t)
        {
            return Err(bad("gate.threshold", format!("{t} is not in 0…1")));
        }
        if self.gate.idle_poll_us == 0 || self.gate.idle_poll_us > 100_000 {
            return Err(bad(
                "gate.idle_poll_us",
                format!("{} is not in 1…100000", self.gate.idle_poll_us),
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
    fn errors_name_the_key_and_model_is_relative_to_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.toml");
        std::fs::write(&path, "[gate]\nthreshold = 1.5\nmodel = \"m.json\"\n").unwrap();
        let e = GatedConfig::load(&path).unwrap_err().to_string();
        assert!(e.contains("g.toml") && e.contains("gate.threshold"), "{e}");
        // No model in the file is fine: `--model` may give it.
        std::fs::write(&path, "[gate]\n").unwrap();
        assert_eq!(GatedConfig::load(&path).unwrap().gate.model, None);
        std::fs::write(&path, "[gate]\nmodel = \"m.json\"\nmistake = 1\n").unwrap();
        let e = GatedConfig::load(&path).unwrap_err().to_string();
        assert!(e.contains("mistake"), "{e}");
        std::fs::write(&path, "[gate]\nmodel = \"m.json\"\n").unwrap();
        let c = GatedConfig::load(&path).unwrap();
        assert_eq!(c.gate.model, Some(dir.path().join("m.json")));
        let back: GatedConfig = toml::from_str(&GatedConfig::default_toml()).unwrap();
        assert_eq!(back, GatedConfig::default());
    }
}
