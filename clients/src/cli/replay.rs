//! `glance replay`: publishes the sensor streams of a recording again, so that `glanced`,
//! `glance-touchd` and `glance-gated` run on recorded data exactly as on live data.
//!
//! Messages go out in file order at their recorded spacing (divided by `--rate`), or as fast
//! as possible with `--max`. Sequence numbers and payloads are as recorded; stamps are moved
//! to now (a consumer judges staleness against its own clock), keeping each message's
//! sensor-to-publish latency.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use glance::node::Publication;
use glance::recording::{Message, RecordingError, RecordingReader, Stream};
use glance::rt::monotonic_ns;
use glance_ipc::{
    CameraPoseTruth, GraspState, Header, JointState, ObjectCloud, RgbdFrame, TactileContacts,
    WrenchSample, qos::Qos,
};
use iceoryx2::prelude::ipc;

use super::record::parse_streams;
use crate::Glance;

/// Arguments of `glance replay`.
#[derive(clap::Args, Debug, Clone)]
pub struct ReplayArgs {
    /// The MCAP file (from `glance record`).
    pub file: PathBuf,
    /// Playback speed: 2 plays twice as fast as recorded.
    #[arg(long, default_value_t = 1.0, conflicts_with = "max")]
    pub rate: f64,
    /// As fast as possible.
    #[arg(long)]
    pub max: bool,
    /// Streams to publish, comma-separated (default: every sensor stream in the file:
    /// wrench, grasp, joints, rgbd, camera-truth, cloud, tactile).
    #[arg(long, value_delimiter = ',')]
    pub services: Vec<String>,
    /// Write the summary (counts, timing error) as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
}

/// What a replay did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct ReplaySummary {
    /// Messages published, per stream.
    pub published: BTreeMap<String, u64>,
    /// Messages of streams not replayed (estimates, or not selected).
    pub skipped: u64,
    /// Messages that could not be decoded (each reported).
    pub undecodable: u64,
    /// Seconds of recording replayed (by recorded time).
    pub recorded_seconds: f64,
    /// Seconds the replay took.
    pub wall_seconds: f64,
    /// Timing error against the recorded spacing: median, µs (paced replay only).
    pub timing_error_median_us: f64,
    /// Timing error, 99th percentile, µs.
    pub timing_error_p99_us: f64,
    /// Timing error, maximum, µs.
    pub timing_error_max_us: f64,
    /// The error that ended the file early (truncated or damaged), if any.
    pub file_error: Option<String>,
}

struct Publishers {
    wrench: Publication<ipc::Service, WrenchSample>,
    grasp: Publication<ipc::Service, GraspState>,
    joints: Publication<ipc::Service, JointState>,
    rgbd: Publication<ipc::Service, RgbdFrame>,
    truth: Publication<ipc::Service, CameraPoseTruth>,
    cloud: Publication<ipc::Service, ObjectCloud>,
    tactile: Publication<ipc::Service, TactileContacts>,
}

impl Publishers {
    fn open(glance: &Glance) -> anyhow::Result<Self> {
        let node = glance.node();
        let n = glance.names();
        Ok(Self {
            wrench: Publication::open(node, n.wrench())?,
            grasp: Publication::open(node, n.grasp())?,
            joints: Publication::open(node, n.joints())?,
            rgbd: Publication::open_with(node, n.rgbd(), Qos::IMAGE)?,
            truth: Publication::open(node, n.camera_truth())?,
            cloud: Publication::open_with(node, n.object_cloud(), Qos::IMAGE)?,
            tactile: Publication::open(node, n.tactile())?,
        })
    }

    /// Publishes `m` with its header restamped by `restamp`.
    fn publish(&self, m: Message, restamp: impl Fn(&Header) -> Header) -> anyhow::Result<()> {
        match m {
            Message::Wrench(mut w) => {
                w.header = restamp(&w.header);
                self.wrench.publish(w)?;
            }
            Message::Grasp(mut g) => {
                g.header = restamp(&g.header);
                self.grasp.publish(g)?;
            }
            Message::Joints(mut j) => {
                j.header = restamp(&j.header);
                self.joints.publish(j)?;
            }
            Message::CameraTruth(mut t) => {
                t.header = restamp(&t.header);
                self.truth.publish(t)?;
            }
            Message::Tactile(mut t) => {
                t.header = restamp(&t.header);
                self.tactile.publish(*t)?;
            }
            Message::Rgbd(f) => self.rgbd.publish_in_place(|dst| {
                dst.header = restamp(&f.header);
                dst.intrinsics = f.intrinsics;
                dst.depth_scale = f.depth_scale;
                dst.rgb.copy_from_slice(&f.rgb);
                dst.depth.copy_from_slice(&f.depth);
            })?,
            Message::ObjectCloud(c) => self.cloud.publish_in_place(|dst| {
                dst.header = restamp(&c.header);
                dst.after_touch = c.after_touch;
                dst.count = c.count;
                dst.eye = c.eye;
                dst.points.copy_from_slice(&c.points);
            })?,
            other => anyhow::bail!("{} is not a sensor stream", other.stream().name()),
        }
        Ok(())
    }
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// Replays `args.file` under `prefix`; `stop` is checked between messages.
pub fn replay(
    prefix: &str,
    args: &ReplayArgs,
    stop: impl Fn() -> bool,
) -> anyhow::Result<ReplaySummary> {
    anyhow::ensure!(
        args.max || (args.rate > 0.0 && args.rate.is_finite()),
        "--rate must be positive"
    );
    let selected: Vec<Stream> = if args.services.is_empty() {
        Stream::ALL.into_iter().filter(|s| s.is_sensor()).collect()
    } else {
        let s = parse_streams(&args.services)?;
        if let Some(bad) = s.iter().find(|s| !s.is_sensor()) {
            anyhow::bail!(
                "--services: `{}` is an estimate, not a sensor stream; replay publishes what \
                 drivers publish",
                bad.name()
            );
        }
        s
    };
    let reader = RecordingReader::open(&args.file)?;
    let glance = Glance::attach(prefix)?;
    let publishers = Publishers::open(&glance)?;
    let mut summary = ReplaySummary::default();
    let mut errors = Vec::new();
    let start_ns = monotonic_ns();
    let mut first_log: Option<u64> = None;
    let mut last_log = 0u64;
    // Decoding (an RGB-D frame is 2.5 MB of base64) runs ahead on its own thread, so the
    // pacing thread only sleeps and publishes.
    std::thread::scope(|scope| -> anyhow::Result<()> {
        let (tx, rx) = std::sync::mpsc::sync_channel(256);
        let reader = &reader;
        scope.spawn(move || {
            for item in reader.messages() {
                if tx.send(item).is_err() {
                    break;
                }
            }
        });
        for item in rx {
            if stop() {
                break;
            }
            let m = match item {
                Ok(m) => m,
                Err(e @ RecordingError::Decode { .. }) => {
                    summary.undecodable += 1;
                    tracing::warn!("{e}");
                    continue;
                }
                Err(e) => {
                    summary.file_error = Some(e.to_string());
                    break;
                }
            };
            let stream = m.message.stream();
            if !selected.contains(&stream) {
                summary.skipped += 1;
                continue;
            }
            let first = *first_log.get_or_insert(m.log_time_ns);
            last_log = last_log.max(m.log_time_ns);
            if !args.max {
                let offset = (m.log_time_ns.saturating_sub(first) as f64 / args.rate) as u64;
                let target = start_ns + offset;
                let now = monotonic_ns();
                if target > now {
                    std::thread::sleep(Duration::from_nanos(target - now));
                }
                let late = monotonic_ns().saturating_sub(target);
                errors.push(late as f64 * 1e-3);
            }
            publishers.publish(m.message, |h| {
                let now = monotonic_ns();
                Header {
                    stamp_ns: now,
                    source_stamp_ns: now
                        .saturating_sub(h.stamp_ns.saturating_sub(h.source_stamp_ns)),
                    ..*h
                }
            })?;
            *summary
                .published
                .entry(stream.name().to_string())
                .or_default() += 1;
        }
        Ok(())
    })?;
    summary.wall_seconds = (monotonic_ns() - start_ns) as f64 * 1e-9;
    summary.recorded_seconds = first_log.map_or(0.0, |f| (last_log - f) as f64 * 1e-9);
    errors.sort_by(f64::total_cmp);
    summary.timing_error_median_us = percentile(&errors, 0.5);
    summary.timing_error_p99_us = percentile(&errors, 0.99);
    summary.timing_error_max_us = errors.last().copied().unwrap_or(0.0);
    Ok(summary)
}

/// Runs `glance replay`.
pub fn run(prefix: &str, args: &ReplayArgs) -> anyhow::Result<()> {
    glance::node::signals::install();
    let summary = replay(prefix, args, glance::node::signals::stop_requested)?;
    let total: u64 = summary.published.values().sum();
    eprintln!(
        "replayed {total} messages ({:.1} s recorded in {:.1} s); timing error median {:.0} µs, \
         p99 {:.0} µs; {} skipped, {} undecodable",
        summary.recorded_seconds,
        summary.wall_seconds,
        summary.timing_error_median_us,
        summary.timing_error_p99_us,
        summary.skipped,
        summary.undecodable
    );
    for (s, n) in &summary.published {
        eprintln!("  {s:<14} {n:>9}");
    }
    if let Some(p) = &args.summary {
        std::fs::write(p, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(e) = summary.file_error {
        anyhow::bail!("the recording ends early (everything before this was replayed): {e}");
    }
    Ok(())
}
