//! `glance record`: subscribes to glance services and writes every sample to an MCAP file.
//!
//! Two threads, so that compressing a chunk never delays taking samples out of shared memory:
//! the receiving thread polls every subscriber each millisecond and encodes each sample to
//! JSON; the writing thread hands the encoded messages to the MCAP writer (zstd). A sample
//! the recorder could not keep is counted, never silently lost: publisher-side losses show as
//! gaps in the header sequence numbers, a full write queue as `queue_drops`.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::Context;
use glance::recording::{Recorded, RecordingWriter, Stream};
use glance_ipc::{
    CameraPoseTruth, GraspState, GraspVerdict, Header, JointState, LoopStatistics, ObjectCloud,
    PoseEstimate, RgbdFrame, ServicePrefix, ShapeSummary, SlipState, TactileContacts, TouchAction,
    WrenchSample, qos::Qos,
};

use crate::{Glance, Subscription};

/// Arguments of `glance record`.
#[derive(clap::Args, Debug, Clone)]
pub struct RecordArgs {
    /// The MCAP file to write (replaced if it exists).
    pub file: PathBuf,
    /// Streams to record, comma-separated (default: all): wrench, grasp, slip, slip-stats,
    /// joints, rgbd, camera-truth, pose, cloud, tactile, touch-action, touch-shape,
    /// gate-verdict.
    #[arg(long, value_delimiter = ',')]
    pub services: Vec<String>,
    /// Stop after this many seconds (default: until Ctrl-C).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write the summary (counts, gaps, drops, throughput) as JSON here.
    #[arg(long)]
    pub summary: Option<PathBuf>,
    /// No progress line.
    #[arg(long)]
    pub quiet: bool,
    /// SCHED_FIFO priority of the receiving thread (0: the default scheduler). Far below
    /// glanced's loop (80), so the recorder never delays it, but above ordinary processes, so
    /// that a busy machine does not keep it from emptying the 650 Hz streams' buffers.
    #[arg(long, default_value_t = 10)]
    pub priority: i32,
}

/// What one stream delivered.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct StreamSummary {
    /// Samples received.
    pub received: u64,
    /// Samples written.
    pub written: u64,
    /// Samples missing between received ones (header sequence gaps).
    pub sequence_gaps: u64,
    /// Times the sequence went backwards (a restarted publisher).
    pub restarts: u64,
    /// Samples dropped because the write queue was full.
    pub queue_drops: u64,
    /// Samples that failed validation: not recorded.
    pub rejected: u64,
}

/// What a recording run did.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RecordSummary {
    /// The file.
    pub file: String,
    /// Seconds recorded.
    pub seconds: f64,
    /// Per stream.
    pub streams: BTreeMap<String, StreamSummary>,
    /// Bytes of JSON encoded (before compression).
    pub encoded_bytes: u64,
    /// Size of the file.
    pub file_bytes: u64,
    /// Receive errors from iceoryx2.
    pub receive_errors: u64,
}

impl RecordSummary {
    /// Samples lost anywhere (gaps + queue drops).
    pub fn lost(&self) -> u64 {
        self.streams
            .values()
            .map(|s| s.sequence_gaps + s.queue_drops)
            .sum()
    }
}

/// An encoded message on its way to the writing thread.
struct Encoded {
    stream: Stream,
    channel: usize,
    log_time_ns: u64,
    header: Header,
    json: String,
}

/// What the receiving thread hands to the writing thread: small messages already encoded,
/// camera frames as copies (encoding 2.5 MB of base64 would hold up the receiving thread
/// longer than the 650 Hz streams' buffers last).
enum Item {
    Encoded(Encoded),
    Frame(u64, Box<RgbdFrame>),
}

/// Camera frames that may wait for the writer (a frame is 1.5 MB): a second of bursts.
const FRAME_POOL: usize = 32;

/// Bytes of encoded messages that may wait for the writer (about 50 camera frames).
const QUEUE_BYTES: usize = 256 << 20;

struct Sink {
    tx: mpsc::Sender<Item>,
    recycled: mpsc::Receiver<String>,
    free_frames: mpsc::Receiver<Box<RgbdFrame>>,
    frames_out: usize,
    queued: Arc<AtomicUsize>,
    encoded_bytes: Arc<AtomicUsize>,
}

impl Sink {
    /// Copies `frame` for the writing thread; false if all pooled frames are waiting.
    fn push_frame(&mut self, log_time_ns: u64, frame: &RgbdFrame) -> bool {
        let mut copy = match self.free_frames.try_recv() {
            Ok(f) => f,
            Err(_) if self.frames_out < FRAME_POOL => {
                self.frames_out += 1;
                RgbdFrame::boxed_zeroed()
            }
            Err(_) => return false,
        };
        copy.header = frame.header;
        copy.intrinsics = frame.intrinsics;
        copy.depth_scale = frame.depth_scale;
        copy.rgb.copy_from_slice(&frame.rgb);
        copy.depth.copy_from_slice(&frame.depth);
        self.tx.send(Item::Frame(log_time_ns, copy)).is_ok()
    }

    /// Encodes every channel of `msg` and queues it; false if the queue is over budget.
    fn push<M: Recorded>(&mut self, log_time_ns: u64, msg: &M) -> bool {
        if self.queued.load(Ordering::Relaxed) > QUEUE_BYTES {
            return false;
        }
        for channel in 0..M::STREAM.channels().len() {
            let mut json = self.recycled.try_recv().unwrap_or_default();
            json.clear();
            msg.encode(channel, &mut json);
            self.queued.fetch_add(json.len(), Ordering::Relaxed);
            self.encoded_bytes.fetch_add(json.len(), Ordering::Relaxed);
            let item = Encoded {
                stream: M::STREAM,
                channel,
                log_time_ns,
                header: *msg.header(),
                json,
            };
            if self.tx.send(Item::Encoded(item)).is_err() {
                return false;
            }
        }
        true
    }
}

/// One subscribed stream.
trait Tap {
    fn stream(&self) -> Stream;
    /// Takes every queued sample into `sink`; returns how many.
    fn drain(&mut self, sink: &mut Sink, stats: &mut StreamSummary) -> anyhow::Result<usize>;
}

struct Typed<T: Recorded> {
    sub: Subscription<T>,
    last_seq: Option<u64>,
}

impl<T: Recorded> Tap for Typed<T> {
    fn stream(&self) -> Stream {
        T::STREAM
    }

    fn drain(&mut self, sink: &mut Sink, stats: &mut StreamSummary) -> anyhow::Result<usize> {
        let mut n = 0;
        loop {
            let now = glance::rt::monotonic_ns();
            let got = self.sub.poll_with(|m: &T| {
                let seq = m.header().seq;
                let any: &dyn std::any::Any = m;
                let kept = match any.downcast_ref::<RgbdFrame>() {
                    Some(frame) => sink.push_frame(now, frame),
                    None => sink.push(now, m),
                };
                (seq, kept)
            })?;
            stats.rejected = self.sub.rejected();
            let Some((seq, kept)) = got else {
                return Ok(n);
            };
            n += 1;
            stats.received += 1;
            if kept {
                stats.written += 1;
            } else {
                stats.queue_drops += 1;
            }
            match self.last_seq {
                Some(last) if seq > last + 1 => stats.sequence_gaps += seq - last - 1,
                Some(last) if seq <= last => stats.restarts += 1,
                _ => {}
            }
            self.last_seq = Some(seq);
        }
    }
}

fn tap<T: Recorded>(glance: &Glance, qos: Qos) -> anyhow::Result<Box<dyn Tap>> {
    let service = T::STREAM.service(glance.names());
    let sub = glance
        .subscribe_with::<T>(service, qos)
        .with_context(|| format!("subscribing to the {} stream", T::STREAM.name()))?;
    Ok(Box::new(Typed {
        sub,
        last_seq: None,
    }))
}

fn open_tap(glance: &Glance, stream: Stream) -> anyhow::Result<Box<dyn Tap>> {
    match stream {
        Stream::Wrench => tap::<WrenchSample>(glance, Qos::STREAM),
        Stream::Grasp => tap::<GraspState>(glance, Qos::STREAM),
        Stream::Slip => tap::<SlipState>(glance, Qos::STREAM),
        Stream::SlipStats => tap::<LoopStatistics>(glance, Qos::STREAM),
        Stream::Joints => tap::<JointState>(glance, Qos::STREAM),
        Stream::Rgbd => tap::<RgbdFrame>(glance, Qos::IMAGE),
        Stream::CameraTruth => tap::<CameraPoseTruth>(glance, Qos::STREAM),
        Stream::Pose => tap::<PoseEstimate>(glance, Qos::STREAM),
        Stream::ObjectCloud => tap::<ObjectCloud>(glance, Qos::IMAGE),
        Stream::Tactile => tap::<TactileContacts>(glance, Qos::STREAM),
        Stream::TouchAction => tap::<TouchAction>(glance, Qos::STREAM),
        Stream::TouchShape => tap::<ShapeSummary>(glance, Qos::STREAM),
        Stream::GateVerdict => tap::<GraspVerdict>(glance, Qos::STREAM),
    }
}

/// The streams named by `--services` (all when empty).
pub fn parse_streams(names: &[String]) -> anyhow::Result<Vec<Stream>> {
    if names.is_empty() {
        return Ok(Stream::ALL.to_vec());
    }
    names
        .iter()
        .map(|n| {
            Stream::parse(n.trim()).with_context(|| {
                let all: Vec<_> = Stream::ALL.iter().map(|s| s.name()).collect();
                format!(
                    "unknown stream `{n}` in --services (streams: {})",
                    all.join(", ")
                )
            })
        })
        .collect()
}

/// Records until `stop` says so (checked every millisecond), with progress on stderr.
pub fn record(
    prefix: &str,
    args: &RecordArgs,
    mut stop: impl FnMut() -> bool,
) -> anyhow::Result<RecordSummary> {
    let streams = parse_streams(&args.services)?;
    let service_prefix = ServicePrefix::new(prefix).context("--prefix")?;
    let glance = Glance::attach(prefix)?;
    let mut taps = streams
        .iter()
        .map(|s| open_tap(&glance, *s))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let mut writer = RecordingWriter::create(&args.file, &service_prefix)?;
    let (tx, rx) = mpsc::channel::<Item>();
    let (recycle_tx, recycled) = mpsc::channel::<String>();
    let (frame_tx, free_frames) = mpsc::channel::<Box<RgbdFrame>>();
    let queued = Arc::new(AtomicUsize::new(0));
    let encoded_bytes = Arc::new(AtomicUsize::new(0));
    let writer_queued = Arc::clone(&queued);
    let writer_encoded = Arc::clone(&encoded_bytes);
    let writing = std::thread::Builder::new()
        .name("glance-record-write".into())
        .spawn(move || -> anyhow::Result<RecordingWriter> {
            let mut last_flush = Instant::now();
            let mut json = String::new();
            for item in rx {
                match item {
                    Item::Encoded(m) => {
                        writer.write_encoded(
                            m.stream,
                            m.channel,
                            m.log_time_ns,
                            &m.header,
                            m.json.as_bytes(),
                        )?;
                        writer_queued.fetch_sub(m.json.len(), Ordering::Relaxed);
                        let _ = recycle_tx.send(m.json);
                    }
                    Item::Frame(log_time_ns, frame) => {
                        for channel in 0..Stream::Rgbd.channels().len() {
                            json.clear();
                            frame.encode(channel, &mut json);
                            writer_encoded.fetch_add(json.len(), Ordering::Relaxed);
                            writer.write_encoded(
                                Stream::Rgbd,
                                channel,
                                log_time_ns,
                                &frame.header,
                                json.as_bytes(),
                            )?;
                        }
                        let _ = frame_tx.send(frame);
                    }
                }
                // Whole chunks every two seconds: a killed recorder leaves a readable file.
                if last_flush.elapsed() > Duration::from_secs(2) {
                    writer.flush()?;
                    last_flush = Instant::now();
                }
            }
            Ok(writer)
        })
        .context("starting the writing thread")?;
    let mut sink = Sink {
        tx,
        recycled,
        free_frames,
        frames_out: 0,
        queued,
        encoded_bytes: Arc::clone(&encoded_bytes),
    };
    // Only this (receiving) thread: the writing thread was started before and keeps the
    // default scheduler, so compression competes with ordinary work only.
    if args.priority > 0 {
        let rt = glance::rt::apply_rt(&glance::rt::RtRequest {
            priority: Some(args.priority),
            cpu: None,
            lock_memory: false,
        });
        tracing::info!("recorder receiving thread: {}", rt.summary());
    }
    let mut stats: Vec<StreamSummary> = vec![StreamSummary::default(); taps.len()];
    let started = Instant::now();
    let mut last_line = Instant::now();
    let mut receive_errors = 0u64;
    let live = !args.quiet;
    while !stop() {
        let mut got = 0;
        for (t, s) in taps.iter_mut().zip(stats.iter_mut()) {
            match t.drain(&mut sink, s) {
                Ok(n) => got += n,
                Err(e) => {
                    receive_errors += 1;
                    if receive_errors < 10 {
                        tracing::warn!("{e:#}");
                    }
                }
            }
        }
        if live && last_line.elapsed() >= Duration::from_secs(1) {
            last_line = Instant::now();
            let total: u64 = stats.iter().map(|s| s.written).sum();
            let lost: u64 = stats.iter().map(|s| s.sequence_gaps + s.queue_drops).sum();
            eprint!(
                "\rrecording {:>6.1} s  {total:>9} messages  {:>8.1} MB encoded  {lost} lost   ",
                started.elapsed().as_secs_f64(),
                sink.encoded_bytes.load(Ordering::Relaxed) as f64 / 1e6
            );
        }
        if got == 0 {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    let seconds = started.elapsed().as_secs_f64();
    drop(sink);
    let writer = writing
        .join()
        .map_err(|_| anyhow::anyhow!("the writing thread panicked"))??;
    let encoded_bytes = encoded_bytes.load(Ordering::Relaxed) as u64;
    writer.finish()?;
    if live {
        eprintln!();
    }
    let file_bytes = std::fs::metadata(&args.file).map(|m| m.len()).unwrap_or(0);
    let summary = RecordSummary {
        file: args.file.display().to_string(),
        seconds,
        streams: taps
            .iter()
            .zip(stats)
            .map(|(t, s)| (t.stream().name().to_string(), s))
            .collect(),
        encoded_bytes,
        file_bytes,
        receive_errors,
    };
    Ok(summary)
}

/// Runs `glance record`.
pub fn run(prefix: &str, args: &RecordArgs) -> anyhow::Result<()> {
    if let Some(d) = args.duration {
        anyhow::ensure!(d > 0.0 && d.is_finite(), "--duration must be positive");
    }
    glance::node::signals::install();
    let deadline = args
        .duration
        .map(|d| Instant::now() + Duration::from_secs_f64(d));
    let summary = record(prefix, args, || {
        glance::node::signals::stop_requested() || deadline.is_some_and(|d| Instant::now() >= d)
    })?;
    eprintln!(
        "{}: {:.1} s, {:.1} MB ({:.1} MB of JSON before zstd)",
        summary.file,
        summary.seconds,
        summary.file_bytes as f64 / 1e6,
        summary.encoded_bytes as f64 / 1e6
    );
    eprintln!(
        "{:<14} {:>9} {:>9} {:>6} {:>8} {:>11} {:>8}",
        "stream", "received", "written", "gaps", "restarts", "queue drops", "rejected"
    );
    for (name, s) in &summary.streams {
        eprintln!(
            "{name:<14} {:>9} {:>9} {:>6} {:>8} {:>11} {:>8}",
            s.received, s.written, s.sequence_gaps, s.restarts, s.queue_drops, s.rejected
        );
    }
    if let Some(p) = &args.summary {
        std::fs::write(p, serde_json::to_string_pretty(&summary)?)
            .with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}
