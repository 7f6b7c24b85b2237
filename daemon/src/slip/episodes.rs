//! Grasp episodes of a recorded wrench and grasp-state stream: what a recording of training
//! actions (paper B, Section V-A) gives `glance slip train`. Each episode is one grasp held
//! without change, with the wrench samples measured while it was held, in the sensor frame.
//! No IPC and no file format in here: the caller feeds samples in their recorded order.

use glance_ipc::{GraspState, Validate, WrenchLimits, WrenchSample};

use super::training::{TARE_SAMPLES, example_from_profile};
use super::{Feature, PeakError, PeakOptions, SensorMount, TrainingAction, TrainingExample};

/// One grasp held without change and the wrench samples measured meanwhile.
#[derive(Debug, Clone, PartialEq)]
pub struct GraspEpisode {
    /// The grasp (the first state of the episode; the ones after it repeat it).
    pub grasp: GraspState,
    /// Receive time of the grasp state that started the episode, ns.
    pub start_ns: u64,
    /// Receive time of the last wrench sample of the episode, ns.
    pub end_ns: u64,
    /// Sensor-frame `[fx, fy, fz, τx, τy, τz]` per accepted wrench sample.
    pub profile: Vec<[f64; 6]>,
}

/// What [`EpisodeSplitter`] did with its input.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct SplitCounts {
    /// Wrench samples inside an episode.
    pub wrench_samples: u64,
    /// Wrench samples while nothing was held (not part of any episode).
    pub released_samples: u64,
    /// Grasp states read.
    pub grasp_states: u64,
    /// Samples (either kind) that failed validation and were left out.
    pub rejected: u64,
}

/// Splits a recorded stream into [`GraspEpisode`]s: an episode starts with a grasp state that
/// holds something and differs from the one held before (object, pose, grip force or extra
/// features), and ends when the hand lets go or the grasp changes. Grasp states that repeat
/// the held grasp (periodic republishing) continue it.
#[derive(Debug, Clone)]
pub struct EpisodeSplitter {
    limits: WrenchLimits,
    current: Option<GraspEpisode>,
    episodes: Vec<GraspEpisode>,
    counts: SplitCounts,
}

impl EpisodeSplitter {
    /// A splitter that rejects wrench samples beyond `limits` (as the live slip loop does).
    pub fn new(limits: WrenchLimits) -> Self {
        Self {
            limits,
            current: None,
            episodes: Vec::new(),
            counts: SplitCounts::default(),
        }
    }

    /// One wrench sample received at `t_ns`.
    pub fn wrench(&mut self, w: &WrenchSample, t_ns: u64) {
        if w.validate(&self.limits).is_err() {
            self.counts.rejected += 1;
            return;
        }
        match &mut self.current {
            Some(e) => {
                let [fx, fy, fz] = w.force;
                let [tx, ty, tz] = w.torque;
                e.profile.push([fx, fy, fz, tx, ty, tz]);
                e.end_ns = t_ns;
                self.counts.wrench_samples += 1;
            }
            None => self.counts.released_samples += 1,
        }
    }

    /// One grasp state received at `t_ns`.
    pub fn grasp(&mut self, g: &GraspState, t_ns: u64) {
        if g.check().is_err() {
            self.counts.rejected += 1;
            return;
        }
        self.counts.grasp_states += 1;
        if self
            .current
            .as_ref()
            .is_some_and(|e| same_grasp(&e.grasp, g))
        {
            return;
        }
        if let Some(e) = self.current.take() {
            self.episodes.push(e);
        }
        if g.grasped != 0 {
            self.current = Some(GraspEpisode {
                grasp: *g,
                start_ns: t_ns,
                end_ns: t_ns,
                profile: Vec::new(),
            });
        }
    }

    /// The episodes in order (the one still held at the end included) and the counts.
    pub fn finish(mut self) -> (Vec<GraspEpisode>, SplitCounts) {
        if let Some(e) = self.current.take() {
            self.episodes.push(e);
        }
        (self.episodes, self.counts)
    }
}

/// Whether `b` repeats the grasp `a` (the header aside).
fn same_grasp(a: &GraspState, b: &GraspState) -> bool {
    let n = a.n_extra as usize;
    a.object_id == b.object_id
        && a.grasped == b.grasped
        && a.hand_in_object == b.hand_in_object
        && a.grip_force == b.grip_force
        && a.n_extra == b.n_extra
        && a.extra[..n] == b.extra[..n]
}

/// Why an episode gave no training example.
#[derive(Debug, thiserror::Error)]
pub enum EpisodeError {
    /// Too few samples to tare the sensor and find a peak.
    #[error("{samples} wrench samples while held, need at least {need}")]
    TooShort {
        /// Samples in the episode.
        samples: usize,
        /// Samples needed.
        need: usize,
    },
    /// The grasp state lacks a feature the model uses.
    #[error("the grasp state has no `{0}`")]
    MissingFeature(String),
    /// No slip peak in the profile.
    #[error(transparent)]
    Peak(#[from] PeakError),
}

/// The training example of one episode of `action`: the grasp's `features`, and the slip
/// peak of the profile (paper B, Section V-A, via [`example_from_profile`]).
pub fn example_from_episode(
    episode: &GraspEpisode,
    action: TrainingAction,
    features: &[Feature],
    mount: &SensorMount,
    options: &PeakOptions,
) -> Result<TrainingExample, EpisodeError> {
    // The tare window plus room for a ramp and a drop after the peak.
    let need = 2 * TARE_SAMPLES;
    if episode.profile.len() < need {
        return Err(EpisodeError::TooShort {
            samples: episode.profile.len(),
            need,
        });
    }
    let values = features
        .iter()
        .map(|f| {
            f.value(&episode.grasp)
                .ok_or_else(|| EpisodeError::MissingFeature(f.name()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(example_from_profile(
        &episode.profile,
        action,
        values,
        mount,
        options,
    )?)
}

#[cfg(test)]
mod tests;
