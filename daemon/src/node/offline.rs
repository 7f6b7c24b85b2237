//! `glanced --offline IN.mcap --out OUT.mcap`: the slip estimator (and with `--pose` the pose
//! tracker) over a recording, as fast as possible and deterministically.
//!
//! Time is the recording's: a slip tick every period from the first sensor message, each
//! sample arriving when it was published (its `stamp_ns`, the MCAP publish time; the live
//! loop receives it microseconds later). Not the recorder's receive time (MCAP log time):
//! a recorder that polled late on a loaded machine logs samples in bursts, which would make
//! the offline wrench look stale where the live loop's was not. The live loops' algorithms
//! ([`SlipCore`], [`PoseCore`]) run unchanged, so two runs over one file write identical
//! files, and an offline run shows what `glanced` would have computed from the same samples.
//! Two differences from live, both for determinism: the tracker processes every recorded
//! frame (live, a frame that arrives while one is processed replaces the waiting one), and a
//! pose estimate's stamps are the frame's publish time, so its `compute_ns` is 0.

use std::path::Path;

use glance_ipc::ServicePrefix;

use super::pose_core::PoseCore;
use super::slip_loop::{SlipCore, SlipLoopSettings};
use crate::recording::{Message, RecordingError, RecordingReader, RecordingWriter};

/// What an offline run did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct OfflineSummary {
    /// Wrench samples read.
    pub wrench_samples: u64,
    /// Grasp states read.
    pub grasp_states: u64,
    /// Samples rejected by validation.
    pub rejected: u64,
    /// Slip states written.
    pub slip_states: u64,
    /// Joint states read by the pose tracker.
    pub joint_states: u64,
    /// Camera frames tracked.
    pub frames: u64,
    /// Pose estimates written (one per frame).
    pub pose_estimates: u64,
    /// Frames on which the servoing converged.
    pub pose_converged: u64,
    /// Frames that were invalid or unusable (an estimate flagged `BAD_FRAME` was written).
    pub bad_frames: u64,
    /// Messages of other streams (not inputs of an estimator that runs).
    pub other_messages: u64,
    /// Recorded seconds covered.
    pub seconds: f64,
    /// The error that ended the input early (truncated or damaged file), if any.
    pub input_error: Option<String>,
}

/// Runs the slip estimator (and `pose`, the tracker, if given) over `input`, writing slip
/// states (and pose estimates) to `output` under `prefix`.
pub fn run_offline(
    settings: SlipLoopSettings,
    monitor: Option<crate::slip::SlipMonitor>,
    mut pose: Option<PoseCore>,
    prefix: &ServicePrefix,
    input: &Path,
    output: &Path,
) -> Result<OfflineSummary, RecordingError> {
    let reader = RecordingReader::open(input)?;
    let mut writer = RecordingWriter::create(output, prefix)?;
    let period = settings.period_ns.max(1);
    let mut core = SlipCore::new(settings, monitor);
    let mut summary = OfflineSummary::default();
    let mut next_tick: Option<u64> = None;
    let mut rejected_since_tick = false;
    let mut first = None;
    let mut last = 0;
    for item in reader.messages() {
        let m = match item {
            Ok(m) => m,
            Err(e @ RecordingError::Decode { .. }) => {
                tracing::warn!("{e}");
                summary.rejected += 1;
                continue;
            }
            Err(e) => {
                tracing::warn!("input ends early: {e}");
                summary.input_error = Some(e.to_string());
                break;
            }
        };
        let t = m.publish_time_ns;
        if let Some(core) = &mut pose {
            match &m.message {
                Message::Joints(j) => {
                    first.get_or_insert(t);
                    last = last.max(t);
                    summary.joint_states += 1;
                    if !core.offer_joints(j) {
                        summary.rejected += 1;
                    }
                    continue;
                }
                Message::Rgbd(f) => {
                    first.get_or_insert(t);
                    last = last.max(t);
                    let estimate = core.process_frame(f, &mut || t);
                    summary.frames += 1;
                    // As live: an estimate that fails validation is not written.
                    if glance_ipc::Validate::check(&estimate).is_ok() {
                        writer.write(t, &estimate)?;
                        summary.pose_estimates += 1;
                    }
                    continue;
                }
                _ => {}
            }
        }
        let is_input = matches!(m.message, Message::Wrench(_) | Message::Grasp(_));
        if !is_input {
            summary.other_messages += 1;
            continue;
        }
        first.get_or_insert(t);
        last = last.max(t);
        // Every tick due before this sample arrived.
        let tick = next_tick.get_or_insert(t);
        while *tick < t {
            let state = core.compute(*tick, rejected_since_tick);
            rejected_since_tick = false;
            writer.write(*tick, &state)?;
            summary.slip_states += 1;
            *tick += period;
        }
        let accepted = match &m.message {
            Message::Wrench(w) => {
                summary.wrench_samples += 1;
                core.offer_wrench(w, t)
            }
            Message::Grasp(g) => {
                summary.grasp_states += 1;
                core.offer_grasp(g, t)
            }
            _ => true,
        };
        if !accepted {
            summary.rejected += 1;
            rejected_since_tick = true;
        }
    }
    if let Some(tick) = next_tick {
        // The tick at (or just after) the last sample, so its effect is written too.
        let state = core.compute(tick, rejected_since_tick);
        writer.write(tick, &state)?;
        summary.slip_states += 1;
    }
    summary.seconds = first.map_or(0.0, |f| (last - f) as f64 * 1e-9);
    if let Some(core) = &pose {
        let p = core.summary();
        summary.pose_converged = p.converged;
        summary.bad_frames = p.bad_frames;
    }
    writer.finish()?;
    Ok(summary)
}
