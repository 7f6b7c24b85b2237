//! `glance slip train --slides-from/--pushes-from/--rotations-from`: training examples from
//! recordings of training actions (paper B, Section V-A) instead of the simulator. Each grasp
//! episode of a recording (one grasp held without change, e.g. what `glance-sim --scenario
//! training` plays, or a real robot's training session recorded by `glance record`) is one
//! action; its wrench profile gives the slip peak, its grasp state the features.

use std::path::{Path, PathBuf};

use anyhow::Context;
use glance::recording::{Message, RecordingReader};
use glance::slip::episodes::{EpisodeSplitter, example_from_episode};
use glance::slip::{Feature, PeakOptions, SensorMount, TrainingAction, TrainingExample};
use glance_ipc::WrenchLimits;

/// Where the examples of one action come from and what they became.
#[derive(Debug, Clone)]
pub struct RecordedExamples {
    /// The examples, in recording order.
    pub examples: Vec<TrainingExample>,
    /// Episodes found.
    pub episodes: usize,
    /// Episodes that gave no example, with the reason (file, episode, time).
    pub skipped: Vec<String>,
    /// Samples rejected by validation.
    pub rejected: u64,
}

/// The sensor's mount and range the examples are read with.
#[derive(Debug, Clone)]
pub struct SensorSetup {
    /// Sensor to hand frame.
    pub mount: SensorMount,
    /// Accepted range; samples beyond it are rejected.
    pub limits: WrenchLimits,
}

/// The training examples of `action` in `files`: one per grasp episode with a slip peak.
pub fn examples(
    files: &[PathBuf],
    action: TrainingAction,
    features: &[Feature],
    sensor: &SensorSetup,
) -> anyhow::Result<RecordedExamples> {
    let mut out = RecordedExamples {
        examples: Vec::new(),
        episodes: 0,
        skipped: Vec::new(),
        rejected: 0,
    };
    for path in files {
        read_file(path, action, features, sensor, &mut out)?;
    }
    Ok(out)
}

fn read_file(
    path: &Path,
    action: TrainingAction,
    features: &[Feature],
    sensor: &SensorSetup,
    out: &mut RecordedExamples,
) -> anyhow::Result<()> {
    let reader = RecordingReader::open(path)?;
    let mut splitter = EpisodeSplitter::new(sensor.limits);
    let mut first = None;
    for item in reader.messages() {
        let m = item.with_context(|| format!("reading {}", path.display()))?;
        first.get_or_insert(m.log_time_ns);
        match &m.message {
            Message::Wrench(w) => splitter.wrench(w, m.log_time_ns),
            Message::Grasp(g) => splitter.grasp(g, m.log_time_ns),
            _ => {}
        }
    }
    let (episodes, counts) = splitter.finish();
    anyhow::ensure!(
        counts.grasp_states > 0 && counts.wrench_samples + counts.released_samples > 0,
        "{}: no wrench samples and grasp states (record the wrench and grasp services)",
        path.display()
    );
    let t0 = first.unwrap_or(0);
    tracing::info!(
        file = %path.display(),
        episodes = episodes.len(),
        rejected = counts.rejected,
        "read {} {}s",
        episodes.len(),
        action.as_str()
    );
    out.episodes += episodes.len();
    out.rejected += counts.rejected;
    let options = PeakOptions::default();
    for (i, e) in episodes.iter().enumerate() {
        match example_from_episode(e, action, features, &sensor.mount, &options) {
            Ok(ex) => out.examples.push(ex),
            Err(err) => out.skipped.push(format!(
                "{}: episode {} (grasp at {:.3} s): {err}",
                path.display(),
                i + 1,
                e.start_ns.saturating_sub(t0) as f64 * 1e-9
            )),
        }
    }
    Ok(())
}
