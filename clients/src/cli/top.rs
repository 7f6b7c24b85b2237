//! `glance top`: a live view of every glance service of one prefix.
//!
//! Per service: the number of attached publishers and subscribers (from the service's dynamic
//! configuration, not counting `glance top`'s own subscriber), and, measured by subscribing
//! with the publishers' QoS, the message rate, the latency (now − the header's `stamp_ns`, and
//! now − `source_stamp_ns`, median over the window, on the monotonic clock publishers stamp
//! with) and the samples missing from the header sequence numbers. For the slip loop, its
//! statistics service adds the wake-up lateness (p50, p99, max), missed ticks and rejected and
//! stale counts of the last statistics interval.
//!
//! `glance top` never creates a service: one that does not exist yet is shown as absent and
//! tried again every refresh. Samples are taken as soon as their publisher's notification
//! arrives (`poll(2)` on the services' event listeners), so the latency is what an
//! event-driven client sees, not a polling interval.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use anyhow::Context;
use glance::rt::monotonic_ns;
use glance_ipc::qos::{self, Qos};
use glance_ipc::{
    CameraPoseTruth, GraspQuery, GraspState, GraspVerdict, JointState, LatenessHistogram,
    LoopStatistics, ObjectCloud, PoseEstimate, ProcessHealth, RgbdFrame, RtGrant, ShapeSummary,
    SlipState, TactileContacts, TouchAction, Validate, WrenchSample,
};
use iceoryx2::port::listener::Listener;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::{FileDescriptorBased, Node, PortFactory, ServiceName, ipc};
use iceoryx2::service::builder::event::EventOpenError;
use iceoryx2::service::builder::publish_subscribe::PublishSubscribeOpenError;
use iceoryx2::service::builder::request_response::RequestResponseOpenError;
use iceoryx2::service::port_factory::{publish_subscribe, request_response};

use crate::Glance;

/// Arguments of `glance top`.
#[derive(clap::Args, Debug)]
pub struct TopArgs {
    /// Print one table (or JSON object) after one second (longer, up to 2.2 s, until the slip
    /// loop's 1 Hz statistics arrive if glanced runs) and exit.
    #[arg(long)]
    pub once: bool,
    /// One JSON object per refresh (one line each) instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// One service over one refresh window.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ServiceRow {
    /// Service name below the prefix, e.g. `ft/wrench`.
    pub service: String,
    /// Message type.
    #[serde(rename = "type")]
    pub type_name: &'static str,
    /// `live` (opened), `absent` (no such service yet) or `error: …` (it could not be opened,
    /// e.g. another type or incompatible settings).
    pub state: String,
    /// Publishers attached (publish–subscribe services).
    pub publishers: Option<usize>,
    /// Subscribers attached, not counting `glance top`'s own.
    pub subscribers: Option<usize>,
    /// Servers attached (request–response services).
    pub servers: Option<usize>,
    /// Clients attached (request–response services).
    pub clients: Option<usize>,
    /// Samples received in the window (published after `glance top` subscribed).
    pub samples: u64,
    /// Samples per second over the window.
    pub rate_hz: Option<f64>,
    /// Median of now − `stamp_ns` at reception, µs.
    pub latency_us: Option<f64>,
    /// Median of now − `source_stamp_ns` at reception, µs.
    pub source_latency_us: Option<f64>,
    /// Samples missing between received ones (header sequence numbers).
    pub gaps: u64,
    /// Times the sequence number went back (a restarted publisher).
    pub restarts: u64,
    /// Samples that failed validation in `glance top` itself.
    pub rejected: u64,
}

/// One glance process, from its health reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ProcessRow {
    /// Executable name.
    pub process: &'static str,
    /// A report arrived within two report periods.
    pub alive: bool,
    /// Age of the newest report, ms (`None`: none seen since `glance top` started).
    pub age_ms: Option<f64>,
    /// Process id of the newest report.
    pub pid: Option<u32>,
    /// Per input: service leaf, received, rejected, gaps, restarts (since the process started).
    pub inputs: Vec<InputRow>,
}

/// One input of a process.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InputRow {
    /// Service leaf.
    pub service: String,
    /// Samples received.
    pub received: u64,
    /// Samples rejected by validation.
    pub rejected: u64,
    /// Sequence numbers that never arrived (samples a full queue overwrote).
    pub gaps: u64,
    /// The consumer uses only the newest samples: its gaps are skipped by design, not lost.
    pub latest_only: bool,
    /// Times the input's publisher restarted.
    pub restarts: u64,
}

impl ProcessRow {
    fn of(kind: glance_ipc::ProcessKind, newest: Option<&ProcessHealth>) -> Self {
        let now = monotonic_ns();
        let age = newest.map(|h| now.saturating_sub(h.header.stamp_ns));
        Self {
            process: kind.name(),
            alive: age.is_some_and(|a| a <= glance_ipc::health::HEALTH_STALE_NS),
            age_ms: age.map(|a| a as f64 / 1e6),
            pid: newest.map(|h| h.pid),
            inputs: newest.map_or_else(Vec::new, |h| {
                h.inputs()
                    .iter()
                    .map(|i| InputRow {
                        service: i.name().to_string(),
                        received: i.received,
                        rejected: i.rejected,
                        gaps: i.gaps,
                        latest_only: i.flags & glance_ipc::InputFlags::LATEST_ONLY != 0,
                        restarts: i.restarts,
                    })
                    .collect()
            }),
        }
    }
}

/// The slip loop's statistics: the last statistics interval, or since the loop started when
/// only one statistics message has arrived.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SlipLoopRow {
    /// Length of the interval the numbers cover, s (since the start if `since_start`).
    pub window_s: f64,
    /// The numbers cover the whole run (a single statistics message so far).
    pub since_start: bool,
    /// Ticks in the interval.
    pub ticks: u64,
    /// Median wake-up lateness, µs (1 µs bins).
    pub lateness_p50_us: Option<f64>,
    /// 99th-percentile lateness, µs.
    pub lateness_p99_us: Option<f64>,
    /// Largest lateness, µs.
    pub lateness_max_us: Option<f64>,
    /// The largest lateness is only known to be at least `lateness_max_us`: it fell in the
    /// histogram's open-ended last bin (≥ 1.023 ms) and the run's maximum is older.
    pub lateness_max_lower_bound: bool,
    /// Deadlines skipped in the interval.
    pub missed_ticks: u64,
    /// Input samples rejected in the interval.
    pub rejected_samples: u64,
    /// Ticks whose output was stale in the interval.
    pub stale_ticks: u64,
    /// Wrench samples overwritten before the loop read them, in the interval.
    pub superseded_samples: u64,
    /// Totals since the loop started: missed ticks, rejected samples, stale ticks.
    pub totals: [u64; 3],
    /// Largest compute time of one tick since the start, µs.
    pub compute_max_us: f64,
    /// Real-time set-up granted: `fifo`, `locked`, `pinned`.
    pub rt: Vec<&'static str>,
}

/// One refresh.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Snapshot {
    /// The service prefix.
    pub prefix: String,
    /// Length of the window, s.
    pub window_s: f64,
    /// Every service of [`glance_ipc::ServiceNames::all`], in that order.
    pub services: Vec<ServiceRow>,
    /// The slip loop's statistics, once one has arrived.
    pub slip_loop: Option<SlipLoopRow>,
    /// Every glance process, from its health reports.
    pub processes: Vec<ProcessRow>,
}

/// Samples of one window.
#[derive(Debug, Default)]
struct Window {
    samples: u64,
    latency_ns: Vec<i64>,
    source_latency_ns: Vec<i64>,
    gaps: u64,
    restarts: u64,
    rejected: u64,
}

fn median_us(v: &mut [i64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_unstable();
    let n = v.len();
    let m = if n % 2 == 1 {
        v[n / 2] as f64
    } else {
        (v[n / 2 - 1] as f64 + v[n / 2] as f64) / 2.0
    };
    Some(m / 1e3)
}

/// Where a service stands.
enum Opened<P> {
    Absent,
    Failed(String),
    Live(P),
}

impl<P> Opened<P> {
    fn state(&self) -> String {
        match self {
            Opened::Absent => "absent".into(),
            Opened::Failed(e) => format!("error: {e}"),
            Opened::Live(_) => "live".into(),
        }
    }
}

/// One service under observation.
trait Probe {
    /// Opens the service if it exists and is not open yet.
    fn try_open(&mut self, node: &Node<ipc::Service>);
    /// The descriptor that becomes readable when a publisher notifies.
    fn fd(&self) -> Option<i32>;
    /// Takes every waiting notification and sample.
    fn drain(&mut self);
    /// The row of the window that ends now; starts a new window.
    fn row(&mut self, window_s: f64) -> ServiceRow;
    /// Publishers attached now (0 when the service is not open).
    fn publishers(&self) -> usize;
}

/// A glance message `glance top` can subscribe to.
trait Message: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + Validate + 'static {}

impl<T: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + Validate + 'static> Message for T {}

/// What a [`Tap`] calls with each sample.
type OnSample<T> = Box<dyn FnMut(&T)>;

/// A publish–subscribe service carrying `T`.
struct Tap<T: Message> {
    name: ServiceName,
    leaf: String,
    type_name: &'static str,
    qos: Qos,
    port: Opened<TapPorts<T>>,
    last_seq: Option<u64>,
    window: Window,
    /// Called with every sample, history included (the slip statistics are kept from it).
    on_sample: Option<OnSample<T>>,
}

struct TapPorts<T: Message> {
    factory: publish_subscribe::PortFactory<ipc::Service, T, ()>,
    subscriber: Subscriber<ipc::Service, T, ()>,
    listener: Option<Listener<ipc::Service>>,
    /// Samples stamped before this were published before the subscription (the history
    /// sample): they are not part of the rate or the latency.
    opened_ns: u64,
}

impl<T: Message> Tap<T> {
    fn new(name: ServiceName, prefix: &str, type_name: &'static str, qos: Qos) -> Self {
        let leaf = name
            .as_str()
            .strip_prefix(prefix)
            .and_then(|s| s.strip_prefix('/'))
            .unwrap_or(name.as_str())
            .to_string();
        Self {
            name,
            leaf,
            type_name,
            qos,
            port: Opened::Absent,
            last_seq: None,
            window: Window::default(),
            on_sample: None,
        }
    }

    fn open(&self, node: &Node<ipc::Service>) -> Opened<TapPorts<T>> {
        let factory =
            match qos::open_existing_data_with::<ipc::Service, T>(node, &self.name, self.qos) {
                Ok(f) => f,
                Err(PublishSubscribeOpenError::DoesNotExist) => return Opened::Absent,
                Err(e) => return Opened::Failed(format!("{e:?}")),
            };
        let subscriber = match factory.subscriber_builder().create() {
            Ok(s) => s,
            Err(e) => return Opened::Failed(format!("subscriber: {e:?}")),
        };
        // Without the event service (or a free listener slot) the samples are still taken,
        // at the next wake-up of another service or the refresh.
        let listener = match qos::open_existing_event(node, &self.name) {
            Ok(events) => events.listener_builder().create().ok(),
            Err(EventOpenError::DoesNotExist) | Err(_) => None,
        };
        Opened::Live(TapPorts {
            factory,
            subscriber,
            listener,
            opened_ns: monotonic_ns(),
        })
    }
}

impl<T: Message> Probe for Tap<T> {
    fn try_open(&mut self, node: &Node<ipc::Service>) {
        if !matches!(self.port, Opened::Live(_)) {
            self.port = self.open(node);
        }
    }

    fn fd(&self) -> Option<i32> {
        match &self.port {
            // SAFETY: the descriptor stays owned by the listener, which outlives the poll
            // call it is used in; it is only polled, never closed or read here.
            Opened::Live(p) => p
                .listener
                .as_ref()
                .map(|l| unsafe { l.file_descriptor().native_handle() }),
            _ => None,
        }
    }

    fn drain(&mut self) {
        let Opened::Live(p) = &self.port else { return };
        if let Some(l) = &p.listener {
            // Consume the notifications, or poll(2) would report them again at once.
            let _ = l.try_wait(|_| {});
        }
        while let Ok(Some(sample)) = p.subscriber.receive() {
            let now = monotonic_ns();
            let msg: &T = &sample;
            if msg.check().is_err() {
                // Counted and shown, never used (its stamps and counts mean nothing).
                self.window.rejected += 1;
                continue;
            }
            let h = *msg.header();
            if let Some(f) = &mut self.on_sample {
                f(msg);
            }
            match self.last_seq {
                Some(last) if h.seq > last + 1 => self.window.gaps += h.seq - last - 1,
                Some(last) if h.seq <= last => self.window.restarts += 1,
                _ => {}
            }
            self.last_seq = Some(h.seq);
            if h.stamp_ns < p.opened_ns {
                continue;
            }
            self.window.samples += 1;
            self.window.latency_ns.push(now as i64 - h.stamp_ns as i64);
            // A zero source stamp means "computed from no input" (e.g. a slip state with no
            // wrench yet): it has no source latency.
            if h.source_stamp_ns != 0 {
                self.window
                    .source_latency_ns
                    .push(now as i64 - h.source_stamp_ns as i64);
            }
        }
    }

    fn publishers(&self) -> usize {
        match &self.port {
            Opened::Live(p) => p.factory.dynamic_config().number_of_publishers(),
            _ => 0,
        }
    }

    fn row(&mut self, window_s: f64) -> ServiceRow {
        let mut w = std::mem::take(&mut self.window);
        let (publishers, subscribers) = match &self.port {
            Opened::Live(p) => {
                let d = p.factory.dynamic_config();
                (
                    Some(d.number_of_publishers()),
                    Some(d.number_of_subscribers().saturating_sub(1)),
                )
            }
            _ => (None, None),
        };
        let live = matches!(self.port, Opened::Live(_));
        ServiceRow {
            service: self.leaf.clone(),
            type_name: self.type_name,
            state: self.port.state(),
            publishers,
            subscribers,
            servers: None,
            clients: None,
            samples: w.samples,
            rate_hz: (live && window_s > 0.0).then(|| w.samples as f64 / window_s),
            latency_us: median_us(&mut w.latency_ns),
            source_latency_us: median_us(&mut w.source_latency_ns),
            gaps: w.gaps,
            restarts: w.restarts,
            rejected: w.rejected,
        }
    }
}

/// The task gate's request–response service: only who is attached (requests cannot be
/// observed from outside; the verdicts are on `gate/verdicts`).
struct RequestResponse {
    name: ServiceName,
    leaf: String,
    type_name: &'static str,
    port: Opened<request_response::PortFactory<ipc::Service, GraspQuery, (), GraspVerdict, ()>>,
}

impl Probe for RequestResponse {
    fn try_open(&mut self, node: &Node<ipc::Service>) {
        if matches!(self.port, Opened::Live(_)) {
            return;
        }
        self.port =
            match qos::open_existing_request_response::<ipc::Service, GraspQuery, GraspVerdict>(
                node, &self.name,
            ) {
                Ok(f) => Opened::Live(f),
                Err(RequestResponseOpenError::DoesNotExist) => Opened::Absent,
                Err(e) => Opened::Failed(format!("{e:?}")),
            };
    }

    fn fd(&self) -> Option<i32> {
        None
    }

    fn drain(&mut self) {}

    fn publishers(&self) -> usize {
        0
    }

    fn row(&mut self, _window_s: f64) -> ServiceRow {
        let (servers, clients) = match &self.port {
            Opened::Live(f) => {
                let d = f.dynamic_config();
                (Some(d.number_of_servers()), Some(d.number_of_clients()))
            }
            _ => (None, None),
        };
        ServiceRow {
            service: self.leaf.clone(),
            type_name: self.type_name,
            state: self.port.state(),
            publishers: None,
            subscribers: None,
            servers,
            clients,
            samples: 0,
            rate_hz: None,
            latency_us: None,
            source_latency_us: None,
            gaps: 0,
            restarts: 0,
            rejected: 0,
        }
    }
}

/// The two newest slip-loop statistics.
#[derive(Default)]
pub(crate) struct LoopStatsHistory {
    previous: Option<Box<LoopStatistics>>,
    newest: Option<Box<LoopStatistics>>,
}

impl LoopStatsHistory {
    pub(crate) fn push(&mut self, s: &LoopStatistics) {
        let old = self.newest.replace(Box::new(*s));
        // A statistics message with fewer ticks is a restarted loop: its numbers start over.
        self.previous = old.filter(|o| o.ticks <= s.ticks && o.header.stamp_ns < s.header.stamp_ns);
    }

    pub(crate) fn row(&self) -> Option<SlipLoopRow> {
        let new = self.newest.as_deref()?;
        let mut max_lower_bound = false;
        let (hist, window_s, since_start, delta) = match self.previous.as_deref() {
            Some(old) => {
                let mut h = LatenessHistogram::default();
                for (i, b) in h.bins.iter_mut().enumerate() {
                    *b = new.lateness.bins[i] - old.lateness.bins[i].min(new.lateness.bins[i]);
                }
                h.count = h.bins.iter().sum();
                // The interval's maximum: the new one if it grew, else the top non-empty bin
                // (only a lower bound if that is the open-ended last bin).
                let top_bin = h.bins.iter().rposition(|&c| c > 0);
                h.max_ns = if new.lateness.max_ns > old.lateness.max_ns {
                    new.lateness.max_ns
                } else if top_bin == Some(glance_ipc::HISTOGRAM_BINS - 1) {
                    max_lower_bound = true;
                    (glance_ipc::HISTOGRAM_BINS as u64 - 1) * glance_ipc::HISTOGRAM_BIN_NS
                } else {
                    top_bin
                        .map_or(0, |i| (i as u64 + 1) * glance_ipc::HISTOGRAM_BIN_NS)
                        .min(new.lateness.max_ns)
                };
                let d = |a: u64, b: u64| a.saturating_sub(b);
                (
                    h,
                    (new.header.stamp_ns - old.header.stamp_ns) as f64 * 1e-9,
                    false,
                    [
                        d(new.ticks, old.ticks),
                        d(new.missed_ticks, old.missed_ticks),
                        d(new.rejected_samples, old.rejected_samples),
                        d(new.stale_ticks, old.stale_ticks),
                        d(new.superseded_samples, old.superseded_samples),
                    ],
                )
            }
            None => (
                new.lateness,
                new.ticks as f64 * new.period_ns as f64 * 1e-9,
                true,
                [
                    new.ticks,
                    new.missed_ticks,
                    new.rejected_samples,
                    new.stale_ticks,
                    new.superseded_samples,
                ],
            ),
        };
        let us = |ns: Option<u64>| ns.map(|v| v as f64 / 1e3);
        let grant = new.rt.0;
        let rt = [
            (RtGrant::FIFO, "fifo"),
            (RtGrant::LOCKED_MEMORY, "locked"),
            (RtGrant::PINNED, "pinned"),
        ]
        .into_iter()
        .filter(|(bit, _)| grant & bit != 0)
        .map(|(_, n)| n)
        .collect();
        Some(SlipLoopRow {
            window_s,
            since_start,
            ticks: delta[0],
            lateness_p50_us: us(hist.quantile_ns(0.5)),
            lateness_p99_us: us(hist.quantile_ns(0.99)),
            lateness_max_us: (hist.count > 0).then(|| hist.max_ns as f64 / 1e3),
            lateness_max_lower_bound: max_lower_bound,
            missed_ticks: delta[1],
            rejected_samples: delta[2],
            stale_ticks: delta[3],
            superseded_samples: delta[4],
            totals: [new.missed_ticks, new.rejected_samples, new.stale_ticks],
            compute_max_us: new.compute_max_ns as f64 / 1e3,
            rt,
        })
    }
}

type Shared<T> = std::rc::Rc<std::cell::RefCell<T>>;

/// The newest health report of each process, by health service name.
type HealthReports = std::collections::HashMap<String, ProcessHealth>;

/// A probe for every service of `names` ([`glance_ipc::ServiceNames::all`]), with the QoS its publishers
/// use; `None` for a type `glance top` does not know.
fn probe_for(
    name: ServiceName,
    type_name: &'static str,
    prefix: &str,
    stats: &Shared<LoopStatsHistory>,
    health: &Shared<HealthReports>,
) -> Option<Box<dyn Probe>> {
    fn tap<T: Message>(n: ServiceName, p: &str, t: &'static str, q: Qos) -> Option<Box<dyn Probe>> {
        Some(Box::new(Tap::<T>::new(n, p, t, q)))
    }
    let (n, p, t) = (name, prefix, type_name);
    match type_name {
        "glance::WrenchSample" => tap::<WrenchSample>(n, p, t, Qos::STREAM),
        "glance::GraspState" => tap::<GraspState>(n, p, t, Qos::STREAM),
        "glance::SlipState" => tap::<SlipState>(n, p, t, Qos::STREAM),
        "glance::LoopStatistics" => {
            let mut tap = Tap::<LoopStatistics>::new(n, p, t, Qos::STREAM);
            let stats = stats.clone();
            tap.on_sample = Some(Box::new(move |s| stats.borrow_mut().push(s)));
            Some(Box::new(tap))
        }
        "glance::JointState" => tap::<JointState>(n, p, t, Qos::STREAM),
        "glance::RgbdFrame" => tap::<RgbdFrame>(n, p, t, Qos::IMAGE),
        "glance::CameraPoseTruth" => tap::<CameraPoseTruth>(n, p, t, Qos::STREAM),
        "glance::PoseEstimate" => tap::<PoseEstimate>(n, p, t, Qos::STREAM),
        "glance::ObjectCloud" => tap::<ObjectCloud>(n, p, t, Qos::IMAGE),
        "glance::TactileContacts" => tap::<TactileContacts>(n, p, t, Qos::STREAM),
        "glance::TouchAction" => tap::<TouchAction>(n, p, t, Qos::STREAM),
        "glance::ShapeSummary" => tap::<ShapeSummary>(n, p, t, Qos::STREAM),
        "glance::GraspVerdict" => tap::<GraspVerdict>(n, p, t, Qos::STREAM),
        "glance::ProcessHealth" => {
            let key = n.to_string();
            let mut tap = Tap::<ProcessHealth>::new(n, p, t, Qos::STREAM);
            let health = health.clone();
            tap.on_sample = Some(Box::new(move |h| {
                health.borrow_mut().insert(key.clone(), *h);
            }));
            Some(Box::new(tap))
        }
        "glance::GraspQuery -> glance::GraspVerdict" => {
            let leaf = n
                .as_str()
                .strip_prefix(p)
                .and_then(|s| s.strip_prefix('/'))
                .unwrap_or(n.as_str())
                .to_string();
            Some(Box::new(RequestResponse {
                name: n,
                leaf,
                type_name: t,
                port: Opened::Absent,
            }))
        }
        _ => None,
    }
}

/// Sleeps until a publisher notifies on one of `fds` or `timeout` passes.
fn wait(fds: &[i32], timeout: Duration) {
    let mut polled: Vec<libc::pollfd> = fds
        .iter()
        .map(|&fd| libc::pollfd {
            fd,
            events: libc::POLLIN,
            revents: 0,
        })
        .collect();
    let ms = timeout.as_millis().clamp(1, 1000) as libc::c_int;
    // SAFETY: `polled` is a valid array of `polled.len()` pollfd structs for the whole call;
    // poll only writes their `revents`.
    unsafe { libc::poll(polled.as_mut_ptr(), polled.len() as libc::nfds_t, ms) };
}

/// Live statistics of every service of one prefix.
pub struct Top {
    prefix: String,
    glance: Glance,
    probes: Vec<Box<dyn Probe>>,
    /// Which probe reads the slip-loop statistics.
    stats_probe: Option<usize>,
    stats: Shared<LoopStatsHistory>,
    health: Shared<HealthReports>,
    window_start: Instant,
}

impl Top {
    /// Attaches to `prefix` and subscribes to every service that exists.
    pub fn attach(prefix: &str) -> anyhow::Result<Self> {
        let glance = Glance::attach(prefix).context("attaching to glance")?;
        let stats = Shared::default();
        let health = Shared::default();
        let mut probes = Vec::new();
        let stats_name = glance.names().slip_stats();
        let mut stats_probe = None;
        for (name, type_name) in glance.names().all() {
            if name == stats_name {
                stats_probe = Some(probes.len());
            }
            let leaf = name.to_string();
            let probe = probe_for(name, type_name, prefix, &stats, &health)
                .with_context(|| format!("{leaf}: glance top does not know type {type_name}"))?;
            probes.push(probe);
        }
        let mut top = Self {
            prefix: prefix.into(),
            glance,
            probes,
            stats_probe,
            stats,
            health,
            window_start: Instant::now(),
        };
        top.open_missing();
        Ok(top)
    }

    fn open_missing(&mut self) {
        for p in &mut self.probes {
            p.try_open(self.glance.node());
        }
    }

    /// Takes samples as they arrive for one window of `window` (less if `stop()` turns true),
    /// then returns its statistics and starts the next window.
    pub fn measure(&mut self, window: Duration, stop: impl Fn() -> bool) -> Snapshot {
        self.collect(window, window, stop)
    }

    /// Like [`Top::measure`] for a single table: the window lasts one second, or until the
    /// slip loop's first statistics message arrives if its publisher is attached (they come
    /// once a second), at most 2.2 s.
    pub fn measure_once(&mut self, stop: impl Fn() -> bool) -> Snapshot {
        self.collect(Duration::from_secs(1), Duration::from_millis(2200), stop)
    }

    fn waiting_for_stats(&self) -> bool {
        self.stats.borrow().newest.is_none()
            && self
                .stats_probe
                .is_some_and(|i| self.probes[i].publishers() > 0)
    }

    /// One window of at least `min`, longer (up to `max`) while statistics are awaited.
    fn collect(&mut self, min: Duration, max: Duration, stop: impl Fn() -> bool) -> Snapshot {
        let fds: Vec<i32> = self.probes.iter().filter_map(|p| p.fd()).collect();
        loop {
            for p in &mut self.probes {
                p.drain();
            }
            let elapsed = self.window_start.elapsed();
            if stop() || elapsed >= max || (elapsed >= min && !self.waiting_for_stats()) {
                break;
            }
            let end = if elapsed < min { min } else { max };
            // Wake at least every 100 ms for a stop request.
            wait(&fds, (end - elapsed).min(Duration::from_millis(100)));
        }
        let now = Instant::now();
        let window_s = (now - self.window_start).as_secs_f64();
        self.window_start = now;
        let services = self.probes.iter_mut().map(|p| p.row(window_s)).collect();
        let slip_loop = self.stats.borrow().row();
        let processes = glance_ipc::ProcessKind::ALL
            .iter()
            .map(|&k| {
                let key = self.glance.names().health(k).to_string();
                ProcessRow::of(k, self.health.borrow().get(&key))
            })
            .collect();
        // Services that appeared during the window are subscribed for the next one.
        self.open_missing();
        Snapshot {
            prefix: self.prefix.clone(),
            window_s,
            services,
            slip_loop,
            processes,
        }
    }
}

fn cell(v: Option<f64>, decimals: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.decimals$}"))
}

fn count(v: Option<usize>) -> String {
    v.map_or_else(|| "-".into(), |v| v.to_string())
}

/// The snapshot as a table.
pub fn table(s: &Snapshot) -> String {
    let mut out = format!(
        "glance top   prefix {}   window {:.2} s\n\n{:<22} {:>4} {:>4} {:>9} {:>11} {:>11} {:>6} {:>5}  {}\n",
        s.prefix,
        s.window_s,
        "SERVICE",
        "PUB",
        "SUB",
        "RATE Hz",
        "LATENCY µs",
        "SOURCE µs",
        "GAPS",
        "REJ",
        "STATE"
    );
    for r in &s.services {
        let (pubs, subs) = match (r.servers, r.clients) {
            (Some(sv), Some(cl)) => (format!("{sv}s"), format!("{cl}c")),
            _ => (count(r.publishers), count(r.subscribers)),
        };
        let gaps = if r.restarts > 0 {
            format!("{}+{}r", r.gaps, r.restarts)
        } else {
            r.gaps.to_string()
        };
        out.push_str(&format!(
            "{:<22} {:>4} {:>4} {:>9} {:>11} {:>11} {:>6} {:>5}  {}\n",
            r.service,
            pubs,
            subs,
            cell(r.rate_hz, 1),
            cell(r.latency_us, 1),
            cell(r.source_latency_us, 1),
            gaps,
            r.rejected,
            r.state
        ));
    }
    match &s.slip_loop {
        None => out.push_str("\nslip loop: no statistics yet\n"),
        Some(l) => out.push_str(&format!(
            "\nslip loop ({}): {} ticks, lateness p50 {} µs, p99 {} µs, max {}{} µs; missed {}, \
             rejected {}, stale {}, superseded {} (since start: missed {}, rejected {}, stale {}); \
             compute max {:.1} µs; rt: {}\n",
            if l.since_start {
                format!("since start, {:.1} s", l.window_s)
            } else {
                format!("last {:.1} s", l.window_s)
            },
            l.ticks,
            cell(l.lateness_p50_us, 0),
            cell(l.lateness_p99_us, 0),
            if l.lateness_max_lower_bound {
                "≥"
            } else {
                ""
            },
            cell(l.lateness_max_us, 0),
            l.missed_ticks,
            l.rejected_samples,
            l.stale_ticks,
            l.superseded_samples,
            l.totals[0],
            l.totals[1],
            l.totals[2],
            l.compute_max_us,
            if l.rt.is_empty() {
                "none".to_string()
            } else {
                l.rt.join(", ")
            }
        )),
    }
    out.push_str(
        "\nprocesses (inputs: received / rejected / lost (~ skipped: newest only) / restarts since start):\n",
    );
    for p in &s.processes {
        let state = match (p.alive, p.age_ms) {
            (true, _) => format!("alive (pid {})", p.pid.unwrap_or(0)),
            (false, Some(age)) => format!("STALE: no health report for {age:.0} ms"),
            (false, None) => "absent".into(),
        };
        out.push_str(&format!("{:<14} {state}\n", p.process));
        for i in &p.inputs {
            let gaps = if i.latest_only {
                format!("~{}", i.gaps)
            } else {
                i.gaps.to_string()
            };
            out.push_str(&format!(
                "  {:<20} {:>9} {:>6} {:>8} {:>4}\n",
                i.service, i.received, i.rejected, gaps, i.restarts
            ));
        }
    }
    out
}

/// Runs `glance top`.
pub fn run(prefix: &str, args: &TopArgs) -> anyhow::Result<()> {
    glance::node::signals::install();
    let mut top = Top::attach(prefix)?;
    let redraw = !args.once && !args.json && std::io::stdout().is_terminal();
    let mut out = std::io::stdout().lock();
    loop {
        let stop = glance::node::signals::stop_requested;
        let snapshot = if args.once {
            top.measure_once(stop)
        } else {
            top.measure(Duration::from_secs(1), stop)
        };
        if glance::node::signals::stop_requested() {
            return Ok(());
        }
        if args.json {
            writeln!(out, "{}", serde_json::to_string(&snapshot)?)?;
        } else if redraw {
            // Clear the screen and go home, so the table redraws in place.
            write!(out, "\x1b[H\x1b[2J{}", table(&snapshot))?;
        } else {
            writeln!(out, "{}", table(&snapshot))?;
        }
        out.flush()?;
        if args.once {
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use glance_ipc::ServiceNames;

    use super::*;

    #[test]
    fn every_service_has_a_probe() {
        let names = ServiceNames::new(glance_ipc::ServicePrefix::new("t").unwrap());
        let stats = Shared::default();
        let health = Shared::default();
        for (name, type_name) in names.all() {
            let leaf = name.to_string();
            assert!(
                probe_for(name, type_name, "t", &stats, &health).is_some(),
                "{leaf} ({type_name}) has no probe"
            );
        }
    }

    #[test]
    fn the_interval_statistics_are_the_difference_of_two_messages() {
        let mut a = LoopStatistics {
            period_ns: 1_538_462,
            ticks: 650,
            missed_ticks: 2,
            ..LoopStatistics::default()
        };
        a.header.stamp_ns = 1_000_000_000;
        for _ in 0..640 {
            a.lateness.record(10_500);
        }
        for _ in 0..10 {
            a.lateness.record(900_000);
        }
        let mut b = a;
        b.header.stamp_ns = 2_000_000_000;
        b.ticks = 1300;
        b.missed_ticks = 3;
        for _ in 0..650 {
            b.lateness.record(20_500);
        }
        let mut h = LoopStatsHistory::default();
        h.push(&a);
        let first = h.row().unwrap();
        assert!(first.since_start);
        assert_eq!((first.ticks, first.missed_ticks), (650, 2));
        assert_eq!(first.lateness_max_us, Some(900.0));
        h.push(&b);
        let r = h.row().unwrap();
        assert!(!r.since_start);
        assert_eq!((r.ticks, r.missed_ticks), (650, 1));
        assert!((r.window_s - 1.0).abs() < 1e-12);
        // Only the new second's samples (all 20.5 µs), though the run's maximum is 900 µs.
        assert_eq!(r.lateness_p50_us, Some(21.0));
        assert_eq!(r.lateness_max_us, Some(21.0));
        assert_eq!(r.totals[0], 3);
        assert!(!r.lateness_max_lower_bound);
        // A second with a wake-up beyond the histogram, but not the run's largest.
        let mut c = b;
        c.header.stamp_ns = 3_000_000_000;
        c.ticks = 1950;
        c.lateness.record(5_000_000);
        c.lateness.max_ns = 9_000_000;
        b.lateness.max_ns = 9_000_000;
        let mut h2 = LoopStatsHistory::default();
        h2.push(&b);
        h2.push(&c);
        let r = h2.row().unwrap();
        assert!(r.lateness_max_lower_bound);
        assert_eq!(r.lateness_max_us, Some(1023.0));
        // A restarted loop (fewer ticks) starts over.
        let mut c = a;
        c.header.stamp_ns = 3_000_000_000;
        c.ticks = 10;
        h.push(&c);
        assert!(h.row().unwrap().since_start);
    }

    #[test]
    fn medians_of_odd_and_even_counts() {
        assert_eq!(median_us(&mut []), None);
        assert_eq!(median_us(&mut [3000, 1000, 2000]), Some(2.0));
        assert_eq!(median_us(&mut [4000, 1000, 2000, 3000]), Some(2.5));
    }
}
