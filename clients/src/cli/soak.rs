//! `glance soak --minutes N`: the whole system for a long time under client churn and process
//! restarts, watched for what must not happen: growing memory, a late slip loop, lost samples.
//!
//! glanced (slip loop and, with the camera, the pose tracker), glance-touchd, glance-gated and
//! glance-sim run under a private prefix. Clients attach, subscribe, read and detach
//! continuously; every `--restart-every` seconds one of glance-sim, glance-touchd and
//! glance-gated is killed with SIGKILL (a crash) and started again. glanced itself runs
//! throughout, so its resident memory says whether anything accumulates. Every second: the
//! resident memory of every process (the soak's own, which hosts the churning clients,
//! included), the slip loop's lateness of that second, and the input counts of every
//! process's health report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use glance_ipc::ProcessKind;
use plotters::prelude::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::demo::report::{Area, range};
use super::plot::register_font;
use super::procs::{ChildGuard, sibling};
use super::top::LoopStatsHistory;
use crate::{Glance, ProcessWatch};

/// Arguments of `glance soak`.
#[derive(clap::Args, Debug, Clone)]
pub struct SoakArgs {
    /// Length of the run, minutes.
    #[arg(long, default_value_t = 10.0)]
    pub minutes: f64,
    /// Output folder: soak.json (every second), soak.md, soak.png.
    #[arg(long, default_value = "glance-soak")]
    pub out: PathBuf,
    /// Seconds between restarts: SIGKILL of a random one of glance-sim, glance-touchd and
    /// glance-gated, then a fresh one. 0: none.
    #[arg(long, default_value_t = 20.0)]
    pub restart_every: f64,
    /// Client attach/detach cycles per second (attach, subscribe, read, detach).
    #[arg(long, default_value_t = 20.0)]
    pub churn_hz: f64,
    /// Without the simulated camera and the pose tracker (much less CPU).
    #[arg(long)]
    pub no_camera: bool,
    /// Slip model for glanced; default: one trained like `glance demo`'s, in `--out`.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Seed of the restart schedule.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Largest accepted growth of resident memory after the first minute, MiB (glanced and
    /// the soak's own clients; runs under two minutes are not judged).
    #[arg(long, default_value_t = 1.0)]
    pub max_growth_mib: f64,
}

/// The processes whose memory is sampled, in column order.
const PROCESSES: [&str; 5] = [
    "glanced",
    "glance-sim",
    "glance-touchd",
    "glance-gated",
    "clients",
];

/// One second of the run.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct SoakSample {
    /// Seconds since the start.
    pub t_s: f64,
    /// Resident memory per process of [`PROCESSES`], MiB (`None`: not running). Includes
    /// mapped shared memory, which moves when a publisher restarts.
    pub rss_mib: [Option<f64>; 5],
    /// Anonymous resident memory (heap, stacks) per process, MiB: what a leak grows.
    pub anon_mib: [Option<f64>; 5],
    /// Slip loop: 99th-percentile lateness of the last statistics interval, µs.
    pub lateness_p99_us: Option<f64>,
    /// Slip loop: largest lateness of the interval, µs.
    pub lateness_max_us: Option<f64>,
    /// Slip loop totals: missed ticks, rejected samples, stale ticks.
    pub slip_totals: [u64; 3],
    /// Client attach/detach cycles so far.
    pub client_cycles: u64,
    /// Process restarts so far.
    pub restarts: u64,
}

/// One restart.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Restart {
    /// When, s since the start.
    pub t_s: f64,
    /// Which process.
    pub process: &'static str,
    /// Until its replacement worked again (health report, or fresh slip states for the
    /// simulator), ms; `None` if it did not within 30 s.
    pub recovered_ms: Option<f64>,
}

/// Input counts of one process at the end, from its health report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct InputTotals {
    /// Process.
    pub process: &'static str,
    /// Service leaf.
    pub input: String,
    /// Received (by the current instance of the process).
    pub received: u64,
    /// Rejected by validation.
    pub rejected: u64,
    /// Sequence numbers that never arrived, of an input whose every sample matters: lost.
    pub lost: u64,
    /// Sequence numbers skipped by a consumer that uses only the newest samples (the pose
    /// tracker's camera frames and joint states): by design, not lost.
    pub skipped: u64,
    /// Publisher restarts seen.
    pub restarts: u64,
}

/// What a soak run measured.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct SoakSummary {
    /// Seconds run.
    pub seconds: f64,
    /// Every second.
    pub samples: Vec<SoakSample>,
    /// Every restart.
    pub restarts: Vec<Restart>,
    /// Client attach/detach cycles.
    pub client_cycles: u64,
    /// Client cycles that failed (an error attaching or reading).
    pub client_errors: u64,
    /// Slip loop over the whole run: ticks, lateness p50 / p99 / max (µs), missed ticks,
    /// rejected samples, stale ticks.
    pub slip_ticks: u64,
    /// Median lateness of the whole run, µs.
    pub lateness_p50_us: Option<f64>,
    /// 99th-percentile lateness of the whole run, µs.
    pub lateness_p99_us: Option<f64>,
    /// Largest lateness of the whole run, µs.
    pub lateness_max_us: Option<f64>,
    /// Slip loop totals: missed ticks, rejected samples, stale ticks.
    pub slip_totals: [u64; 3],
    /// Input counts of every process at the end.
    pub inputs: Vec<InputTotals>,
    /// Growth of anonymous resident memory (heap, stacks) from the first minute to the end,
    /// MiB, for glanced and the clients (the processes that ran throughout); `None` for runs
    /// under two minutes.
    pub growth_mib: [Option<f64>; 2],
    /// Whether the run passed: every restart recovered, nothing lost, memory flat.
    pub passed: bool,
}

/// Resident memory of `pid`, MiB: all (`VmRSS`) and anonymous (`RssAnon`) from
/// `/proc/<pid>/status`.
fn rss_mib(pid: u32) -> Option<(f64, f64)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let field = |name: &str| -> Option<f64> {
        let line = status.lines().find(|l| l.starts_with(name))?;
        let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
        Some(kb / 1024.0)
    };
    Some((field("VmRSS:")?, field("RssAnon:")?))
}

/// Lateness p50, p99 and max (µs) of a whole-run statistics message.
fn run_quantiles(s: &glance_ipc::LoopStatistics) -> [Option<f64>; 3] {
    let us = |v: Option<u64>| v.map(|n| n as f64 / 1e3);
    [
        us(s.lateness.quantile_ns(0.5)),
        us(s.lateness.quantile_ns(0.99)),
        (s.lateness.count > 0).then(|| s.lateness.max_ns as f64 / 1e3),
    ]
}

struct System {
    prefix: String,
    model: PathBuf,
    gate_model: PathBuf,
    camera: bool,
    children: [Option<ChildGuard>; 4],
}

impl System {
    fn args(&self, i: usize) -> Vec<String> {
        let p = |s: &str| s.to_string();
        let mut a = vec![p("--prefix"), self.prefix.clone()];
        match i {
            0 => {
                a.extend([p("--model"), self.model.display().to_string()]);
                if self.camera {
                    a.push(p("--pose"));
                }
            }
            1 => {
                a.extend([p("--scenario"), p("manipulate"), p("--nan-every"), p("997")]);
                if self.camera {
                    a.push(p("--camera"));
                }
            }
            3 => a.extend([p("--model"), self.gate_model.display().to_string()]),
            _ => {}
        }
        a
    }

    fn start(&mut self, i: usize) -> anyhow::Result<()> {
        let name = PROCESSES[i];
        let child =
            ChildGuard::spawn_logging(name, &sibling(name)?, &self.args(i), false, "error")?;
        self.children[i] = Some(child);
        Ok(())
    }

    fn pid(&self, i: usize) -> Option<u32> {
        self.children[i].as_ref().and_then(ChildGuard::pid)
    }
}

/// Attach/detach cycles until `stop`: each attaches, subscribes to the slip state, reads the
/// newest and detaches.
fn churn(
    prefix: String,
    hz: f64,
    stop: Arc<AtomicBool>,
    cycles: Arc<AtomicU64>,
    errors: Arc<AtomicU64>,
) {
    let period = Duration::from_secs_f64(1.0 / hz.max(0.01));
    while !stop.load(Ordering::Relaxed) {
        let cycle = || -> Result<(), crate::AttachError> {
            let g = Glance::attach(&prefix)?;
            let mut slip = g.slip()?;
            let _ = slip.latest()?;
            Ok(())
        };
        match cycle() {
            Ok(()) => cycles.fetch_add(1, Ordering::Relaxed),
            Err(_) => errors.fetch_add(1, Ordering::Relaxed),
        };
        std::thread::sleep(period);
    }
}

/// Waits until `ok()` or 30 s; the time it took, ms.
fn recovery(mut ok: impl FnMut() -> bool) -> Option<f64> {
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(30) {
        if ok() {
            return Some(start.elapsed().as_secs_f64() * 1e3);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    None
}

/// Runs `glance soak`.
pub fn run(args: &SoakArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.minutes > 0.0, "--minutes must be positive");
    anyhow::ensure!(args.churn_hz > 0.0, "--churn-hz must be positive");
    glance::node::signals::install();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let model = super::demo::slip_model(&args.out, args.model.as_deref())?;
    let gate_model = args.out.join("gate-model.json");
    std::fs::write(&gate_model, super::demo::GATE_MODEL)
        .with_context(|| format!("writing {}", gate_model.display()))?;
    let prefix = format!("glance-soak-{}", std::process::id());
    let mut sys = System {
        prefix: prefix.clone(),
        model,
        gate_model,
        camera: !args.no_camera,
        children: [None, None, None, None],
    };
    for i in 0..4 {
        sys.start(i)?;
    }
    let glance = Glance::attach(&prefix)?;
    let mut slip = glance.slip()?;
    let mut stats = glance.slip_stats()?;
    let mut watches: Vec<ProcessWatch> = ProcessKind::ALL
        .iter()
        .map(|&k| glance.health(k))
        .collect::<Result<_, _>>()?;
    let waited = Instant::now();
    for w in &mut watches {
        while !w.alive()? {
            if waited.elapsed() > Duration::from_secs(60) || glance::node::signals::stop_requested()
            {
                bail!(
                    "{} did not start (see its messages above)",
                    w.process().name()
                );
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    eprintln!(
        "soak: {} min, prefix {prefix}, camera {}, restarts every {} s, {} client cycles/s",
        args.minutes,
        if sys.camera { "on" } else { "off" },
        args.restart_every,
        args.churn_hz
    );

    let stop = Arc::new(AtomicBool::new(false));
    let (cycles, errors) = (Arc::new(AtomicU64::new(0)), Arc::new(AtomicU64::new(0)));
    let churner = {
        let (p, s, c, e) = (prefix.clone(), stop.clone(), cycles.clone(), errors.clone());
        let hz = args.churn_hz;
        std::thread::Builder::new()
            .name("soak-churn".into())
            .spawn(move || churn(p, hz, s, c, e))?
    };

    let mut rng = SmallRng::seed_from_u64(args.seed);
    let mut history = LoopStatsHistory::default();
    let mut newest_stats = None;
    let mut summary = SoakSummary::default();
    let start = Instant::now();
    let length = Duration::from_secs_f64(args.minutes * 60.0);
    let mut next_sample = Duration::from_secs(1);
    let mut next_restart =
        (args.restart_every > 0.0).then(|| Duration::from_secs_f64(args.restart_every));
    while start.elapsed() < length && !glance::node::signals::stop_requested() {
        while let Some(s) = stats.next(Duration::from_millis(20))? {
            history.push(&s);
            newest_stats = Some(s);
        }
        let _ = slip.latest()?;
        if sys.children[0].as_mut().is_none_or(ChildGuard::has_exited) {
            bail!("glanced exited during the soak (see its messages above)");
        }
        if next_restart.is_some_and(|t| start.elapsed() >= t) {
            let i = rng.random_range(1..4);
            let t_s = start.elapsed().as_secs_f64();
            if let Some(c) = sys.children[i].as_mut() {
                c.kill9();
            }
            sys.start(i)?;
            let recovered_ms = if i == 1 {
                // The simulator is back when slip states are fresh again.
                while slip.latest()?.is_some() {}
                recovery(|| {
                    slip.latest()
                        .ok()
                        .flatten()
                        .is_some_and(|s| !s.status.has(glance_ipc::SlipStatus::STALE_WRENCH))
                })
            } else {
                let w = &mut watches[if i == 2 { 1 } else { 2 }];
                let pid = sys.pid(i);
                recovery(|| w.alive().unwrap_or(false) && w.last_report().map(|r| r.pid) == pid)
            };
            summary.restarts.push(Restart {
                t_s,
                process: PROCESSES[i],
                recovered_ms,
            });
            next_restart = next_restart.map(|t| t + Duration::from_secs_f64(args.restart_every));
        }
        if start.elapsed() >= next_sample {
            next_sample += Duration::from_secs(1);
            let mut mem = [None; 5];
            for (i, r) in mem.iter_mut().enumerate().take(4) {
                *r = sys.pid(i).and_then(rss_mib);
            }
            mem[4] = rss_mib(std::process::id());
            let row = history.row();
            let sample = SoakSample {
                t_s: start.elapsed().as_secs_f64(),
                rss_mib: mem.map(|m| m.map(|m| m.0)),
                anon_mib: mem.map(|m| m.map(|m| m.1)),
                lateness_p99_us: row.as_ref().and_then(|r| r.lateness_p99_us),
                lateness_max_us: row.as_ref().and_then(|r| r.lateness_max_us),
                slip_totals: row.as_ref().map_or([0; 3], |r| r.totals),
                client_cycles: cycles.load(Ordering::Relaxed),
                restarts: summary.restarts.len() as u64,
            };
            if (sample.t_s.round() as u64).is_multiple_of(10) {
                eprintln!(
                    "  {:>5.0} s  heap+stacks: glanced {:.1} MiB, clients {:.1} MiB  lateness p99 {} µs  restarts {}  client cycles {}",
                    sample.t_s,
                    sample.anon_mib[0].unwrap_or(f64::NAN),
                    sample.anon_mib[4].unwrap_or(f64::NAN),
                    sample
                        .lateness_p99_us
                        .map_or("-".into(), |v| format!("{v:.0}")),
                    sample.restarts,
                    sample.client_cycles
                );
            }
            summary.samples.push(sample);
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = churner.join();
    summary.seconds = start.elapsed().as_secs_f64();
    summary.client_cycles = cycles.load(Ordering::Relaxed);
    summary.client_errors = errors.load(Ordering::Relaxed);
    for w in &mut watches {
        let _ = w.alive();
        if let Some(r) = w.last_report() {
            for i in r.inputs() {
                summary.inputs.push(InputTotals {
                    process: w.process().name(),
                    input: i.name().to_string(),
                    received: i.received,
                    rejected: i.rejected,
                    lost: i.lost(),
                    skipped: i.gaps - i.lost(),
                    restarts: i.restarts,
                });
            }
        }
    }
    if let Some(s) = &newest_stats {
        summary.slip_ticks = s.ticks;
        [
            summary.lateness_p50_us,
            summary.lateness_p99_us,
            summary.lateness_max_us,
        ] = run_quantiles(s);
        summary.slip_totals = [s.missed_ticks, s.rejected_samples, s.stale_ticks];
    }
    for c in sys.children.iter_mut().rev().flatten() {
        c.stop(Duration::from_secs(3));
    }
    judge(&mut summary, args.max_growth_mib);
    write_outputs(&args.out, &summary)?;
    print!("{}", markdown(&summary));
    eprintln!(
        "soak: wrote soak.json, soak.md and soak.png to {}",
        args.out.display()
    );
    if !summary.passed {
        bail!("the soak failed (see the summary above)");
    }
    Ok(())
}

/// Memory growth and the verdict.
fn judge(s: &mut SoakSummary, max_growth_mib: f64) {
    if s.seconds >= 120.0 {
        let at = |col: usize, t: f64| {
            s.samples
                .iter()
                .find(|x| x.t_s >= t)
                .and_then(|x| x.anon_mib[col])
        };
        let last = |col: usize| s.samples.last().and_then(|x| x.anon_mib[col]);
        for (k, col) in [0, 4].into_iter().enumerate() {
            s.growth_mib[k] = at(col, 60.0).zip(last(col)).map(|(a, b)| b - a);
        }
    }
    let flat = s.growth_mib.iter().flatten().all(|g| *g <= max_growth_mib);
    let recovered = s.restarts.iter().all(|r| r.recovered_ms.is_some());
    let lost: u64 = s.inputs.iter().map(|i| i.lost).sum();
    s.passed = flat && recovered && lost == 0 && s.client_errors == 0 && s.slip_ticks > 0;
}

fn opt(v: Option<f64>, d: usize) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.d$}"))
}

/// The summary as Markdown.
pub fn markdown(s: &SoakSummary) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# glance soak: {:.1} min\n", s.seconds / 60.0);
    let _ = writeln!(
        out,
        "Verdict: **{}**\n",
        if s.passed { "passed" } else { "FAILED" }
    );
    let _ = writeln!(out, "| figure | value |\n|---|---|");
    let _ = writeln!(out, "| slip ticks | {} |", s.slip_ticks);
    let _ = writeln!(
        out,
        "| slip lateness p50 / p99 / max | {} / {} / {} µs |",
        opt(s.lateness_p50_us, 0),
        opt(s.lateness_p99_us, 0),
        opt(s.lateness_max_us, 0)
    );
    let _ = writeln!(
        out,
        "| missed ticks / rejected samples / stale ticks | {} / {} / {} |",
        s.slip_totals[0], s.slip_totals[1], s.slip_totals[2]
    );
    let recovered: Vec<f64> = s.restarts.iter().filter_map(|r| r.recovered_ms).collect();
    let _ = writeln!(
        out,
        "| process restarts (SIGKILL) / recovered | {} / {} (slowest {} ms) |",
        s.restarts.len(),
        recovered.len(),
        opt(recovered.iter().copied().reduce(f64::max), 0)
    );
    let _ = writeln!(
        out,
        "| client attach/detach cycles / errors | {} / {} |",
        s.client_cycles, s.client_errors
    );
    let lost: u64 = s.inputs.iter().map(|i| i.lost).sum();
    let skipped: u64 = s.inputs.iter().map(|i| i.skipped).sum();
    let _ = writeln!(
        out,
        "| samples lost / skipped by design (pose tracker: newest only) | {lost} / {skipped} |"
    );
    let _ = writeln!(
        out,
        "| heap + stack growth after the first minute: glanced / clients | {} / {} MiB |",
        opt(s.growth_mib[0], 2),
        opt(s.growth_mib[1], 2)
    );
    let _ = writeln!(
        out,
        "\n| process | input | received | rejected | lost | skipped (newest only) | restarts |\n|---|---|---|---|---|---|---|"
    );
    for i in &s.inputs {
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} |",
            i.process, i.input, i.received, i.rejected, i.lost, i.skipped, i.restarts
        );
    }
    let _ = writeln!(
        out,
        "\nReceived counts are those of each process's current instance."
    );
    out
}

fn write_outputs(dir: &Path, s: &SoakSummary) -> anyhow::Result<()> {
    let json = dir.join("soak.json");
    std::fs::write(&json, serde_json::to_string_pretty(s)?)
        .with_context(|| format!("writing {}", json.display()))?;
    let md = dir.join("soak.md");
    std::fs::write(&md, markdown(s)).with_context(|| format!("writing {}", md.display()))?;
    plot(&dir.join("soak.png"), s)
}

fn plot(path: &Path, s: &SoakSummary) -> anyhow::Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(400);
    memory_panel(&top, s)?;
    let lateness: Vec<(f64, f64)> = s
        .samples
        .iter()
        .filter_map(|x| Some((x.t_s, x.lateness_p99_us?)))
        .collect();
    lateness_panel(&bottom, s, &lateness)?;
    root.present()?;
    Ok(())
}

fn memory_panel(area: &Area, s: &SoakSummary) -> anyhow::Result<()> {
    let t1 = s.samples.last().map_or(1.0, |x| x.t_s);
    let (y0, y1) = range(
        s.samples
            .iter()
            .flat_map(|x| x.rss_mib.iter().flatten().copied()),
        1.0,
    );
    let mut chart = ChartBuilder::on(area)
        .caption(
            "anonymous resident memory (heap, stacks)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t1.max(1.0), y0.max(0.0)..y1)?;
    chart
        .configure_mesh()
        .x_desc("time, s")
        .y_desc("MiB")
        .label_style(("sans-serif", 13))
        .draw()?;
    for (col, name) in PROCESSES.iter().enumerate() {
        let color = Palette99::pick(col).to_rgba();
        let points: Vec<(f64, f64)> = s
            .samples
            .iter()
            .filter_map(|x| Some((x.t_s, x.anon_mib[col]?)))
            .collect();
        chart
            .draw_series(LineSeries::new(points, color.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

fn lateness_panel(area: &Area, s: &SoakSummary, points: &[(f64, f64)]) -> anyhow::Result<()> {
    let t1 = s.samples.last().map_or(1.0, |x| x.t_s);
    let (_, y1) = range(points.iter().map(|p| p.1), 10.0);
    let mut chart = ChartBuilder::on(area)
        .caption(
            "slip loop lateness p99 per second (red: restarts)",
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(0.0..t1.max(1.0), 0.0..y1)?;
    chart
        .configure_mesh()
        .x_desc("time, s")
        .y_desc("µs")
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(LineSeries::new(
        points.iter().copied(),
        BLUE.stroke_width(2),
    ))?;
    for r in &s.restarts {
        chart.draw_series(LineSeries::new([(r.t_s, 0.0), (r.t_s, y1)], RED.mix(0.4)))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rss_of_this_process_is_read() {
        let (all, anon) = rss_mib(std::process::id()).expect("VmRSS and RssAnon");
        assert!(anon > 0.1 && anon <= all && all < 100_000.0, "{all} {anon}");
        assert_eq!(rss_mib(u32::MAX), None);
    }

    #[test]
    fn growth_lost_samples_and_failed_recoveries_fail_the_run() {
        let sample = |t: f64, rss: f64| SoakSample {
            t_s: t,
            anon_mib: [Some(rss), None, None, None, Some(10.0)],
            ..SoakSample::default()
        };
        let mut s = SoakSummary {
            seconds: 180.0,
            slip_ticks: 1,
            samples: vec![sample(1.0, 5.0), sample(60.0, 20.0), sample(180.0, 20.5)],
            ..SoakSummary::default()
        };
        judge(&mut s, 1.0);
        assert!(s.passed);
        assert_eq!(s.growth_mib, [Some(0.5), Some(0.0)]);
        s.samples.push(sample(181.0, 22.0));
        judge(&mut s, 1.0);
        assert!(!s.passed, "2 MiB growth");
        s.samples.pop();
        s.inputs.push(InputTotals {
            process: "glanced",
            input: glance_ipc::leaf::WRENCH.into(),
            received: 10,
            rejected: 0,
            lost: 1,
            skipped: 0,
            restarts: 0,
        });
        judge(&mut s, 1.0);
        assert!(!s.passed, "a lost sample");
        s.inputs.clear();
        s.restarts.push(Restart {
            t_s: 3.0,
            process: "glance-sim",
            recovered_ms: None,
        });
        judge(&mut s, 1.0);
        assert!(!s.passed, "a restart that did not recover");
    }
}
