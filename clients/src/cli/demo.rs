//! `glance demo`: the simulator and the daemon as child processes, the manipulation scenario,
//! the slip margin live, a summary, and nothing left behind.

use std::io::{BufRead, BufReader, IsTerminal, Write};
use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use glance::gp::FitOptions;
use glance_ipc::{SlipMode, SlipStatus};
use glance_sim::campaign::Campaign;
use glance_sim::scenario::MANIPULATE_DURATION_S;
use iceoryx2::prelude::{CallbackProgression, Config, Service, ipc};

use super::procs::{ChildGuard, sibling};
use super::slip_train::{TauAction, train};
use crate::Glance;

/// Arguments of `glance demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Output folder for the model and the summary.
    #[arg(long, default_value = "glance-demo")]
    pub out: PathBuf,
    /// Scenario length, s (default: one run of the manipulation scenario).
    #[arg(long, default_value_t = MANIPULATE_DURATION_S)]
    pub duration: f64,
    /// Use this slip model instead of training one first.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Print a line every half second instead of redrawing one status line.
    #[arg(long)]
    pub plain: bool,
}

/// What the demo observed.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct DemoSummary {
    /// Service prefix the demo ran under.
    pub prefix: String,
    /// Slip states received.
    pub states: u64,
    /// States per second while the simulator ran.
    pub rate_hz: f64,
    /// Gaps in the slip-state sequence numbers.
    pub sequence_gaps: u64,
    /// States with a fresh margin.
    pub fresh_states: u64,
    /// Smallest margin seen.
    pub min_margin: f64,
    /// Time of the first state beyond the boundary, s after the scenario started.
    pub first_beyond_s: Option<f64>,
    /// Predicted slip mode at that time.
    pub predicted_mode: Option<String>,
    /// When the simulated object actually slipped (ground truth), s.
    pub true_slip_s: Option<f64>,
    /// How long before the true slip the boundary was crossed, ms.
    pub warning_lead_ms: Option<f64>,
    /// Services of this prefix still present after shutdown.
    pub leftover_services: usize,
}

fn bar(margin: f64) -> String {
    let width = 30usize;
    if !margin.is_finite() {
        return format!("[{}]", "?".repeat(width));
    }
    let filled = ((margin.clamp(0.0, 1.0)) * width as f64).round() as usize;
    format!("[{}{}]", "#".repeat(filled), " ".repeat(width - filled))
}

/// Services whose name starts with `prefix/`.
pub fn services_with_prefix(prefix: &str) -> anyhow::Result<Vec<String>> {
    glance::node::daemon::quiet_iceoryx2_log();
    let mut found = Vec::new();
    let want = format!("{prefix}/");
    ipc::Service::list(Config::global_config(), |s| {
        let name = s.static_details.name().to_string();
        if name.starts_with(&want) {
            found.push(name);
        }
        CallbackProgression::Continue
    })
    .map_err(|e| anyhow::anyhow!("listing iceoryx2 services: {e:?}"))?;
    Ok(found)
}

/// Runs `glance demo`.
pub fn run(_prefix: &str, args: &DemoArgs) -> anyhow::Result<()> {
    anyhow::ensure!(args.duration > 0.5, "--duration must be more than 0.5 s");
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    // A private prefix, so the demo never meets another glance instance on this machine.
    let prefix = format!("glance-demo-{}", std::process::id());
    let model = match &args.model {
        Some(m) => m.clone(),
        None => {
            eprintln!("training a slip model from simulated slides and pushes …");
            let runs = Campaign {
                tests: 0,
                ..Campaign::default()
            }
            .run();
            let model = train(&runs, TauAction::Push, &FitOptions::default())?;
            let path = args.out.join("slip-model.toml");
            model.save(&path)?;
            path
        }
    };
    let glanced = sibling("glanced")?;
    let sim = sibling("glance-sim")?;
    let mut daemon = ChildGuard::spawn(
        "glanced",
        &glanced,
        &[
            "--prefix".into(),
            prefix.clone(),
            "--model".into(),
            model.display().to_string(),
        ],
        false,
    )?;
    let glance = Glance::attach(&prefix)?;
    let mut slip = glance.slip()?;
    // glanced publishes from its first tick (STALE until the sensor streams).
    let started = Instant::now();
    while slip.next(Duration::from_millis(200))?.is_none() {
        if daemon.has_exited() || started.elapsed() > Duration::from_secs(10) {
            bail!("glanced did not start (see its messages above)");
        }
    }
    eprintln!(
        "glanced is up; starting the simulator ({:.1} s scenario)",
        args.duration
    );
    let mut simulator = ChildGuard::spawn(
        "glance-sim",
        &sim,
        &[
            "--prefix".into(),
            prefix.clone(),
            "--scenario".into(),
            "manipulate".into(),
            "--duration".into(),
            format!("{}", args.duration),
        ],
        true,
    )?;
    let (tx, rx) = mpsc::channel();
    let stdout = simulator
        .child_mut()
        .stdout
        .take()
        .context("simulator stdout")?;
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(&line) {
                let _ = tx.send(v);
            }
        }
    });
    let t0 = glance::rt::monotonic_ns();
    let live = std::io::stderr().is_terminal() && !args.plain;
    let mut summary = DemoSummary {
        prefix: prefix.clone(),
        min_margin: f64::INFINITY,
        ..Default::default()
    };
    let mut last_seq: Option<u64> = None;
    let mut last_draw = Instant::now();
    let mut true_slip_ns = None;
    let mut beyond_ns = None;
    let run_start = Instant::now();
    while !simulator.has_exited() {
        for ev in rx.try_iter() {
            if ev["event"] == "slip" {
                true_slip_ns = ev["stamp_ns"].as_u64();
            }
        }
        let Some(s) = slip.next(Duration::from_millis(100))? else {
            continue;
        };
        summary.states += 1;
        if let Some(p) = last_seq
            && s.header.seq != p + 1
        {
            summary.sequence_gaps += 1;
        }
        last_seq = Some(s.header.seq);
        if s.status.is_fresh() {
            summary.fresh_states += 1;
            summary.min_margin = summary.min_margin.min(s.margin);
            if s.status.has(SlipStatus::BEYOND_BOUNDARY) && beyond_ns.is_none() {
                beyond_ns = Some(s.header.source_stamp_ns);
                summary.predicted_mode = Some(s.slip_mode().as_str().to_string());
            }
        }
        if last_draw.elapsed() >= Duration::from_millis(if live { 50 } else { 500 }) {
            last_draw = Instant::now();
            let t = (s.header.stamp_ns.saturating_sub(t0)) as f64 * 1e-9;
            let line = format!(
                "t {t:5.2} s  margin {:>6.3} {}  f_t {:5.2} N  τ_n {:6.4} N·m  {:<11} {}",
                s.margin,
                bar(s.margin),
                s.f_t,
                s.tau_n,
                if s.slip_mode() == SlipMode::Unknown {
                    "-"
                } else {
                    s.slip_mode().as_str()
                },
                s.status.names().join(",")
            );
            if live {
                eprint!("\r{line}\x1b[K");
                let _ = std::io::stderr().flush();
            } else {
                eprintln!("{line}");
            }
        }
    }
    let elapsed = run_start.elapsed().as_secs_f64();
    if live {
        eprintln!();
    }
    for ev in rx.try_iter() {
        if ev["event"] == "slip" {
            true_slip_ns = ev["stamp_ns"].as_u64();
        }
    }
    simulator.stop(Duration::from_secs(2));
    daemon.stop(Duration::from_secs(3));
    drop(slip);
    drop(glance);
    summary.rate_hz = summary.states as f64 / elapsed.max(1e-9);
    let rel = |ns: u64| (ns.saturating_sub(t0)) as f64 * 1e-9;
    summary.first_beyond_s = beyond_ns.map(rel);
    summary.true_slip_s = true_slip_ns.map(rel);
    if let (Some(b), Some(t)) = (beyond_ns, true_slip_ns) {
        summary.warning_lead_ms = Some((t as f64 - b as f64) * 1e-6);
    }
    summary.leftover_services = services_with_prefix(&prefix)?.len();
    if !summary.min_margin.is_finite() {
        summary.min_margin = f64::NAN;
    }
    std::fs::write(
        args.out.join("summary.json"),
        serde_json::to_string_pretty(&summary)? + "\n",
    )?;
    println!(
        "glance demo summary ({})",
        args.out.join("summary.json").display()
    );
    println!(
        "  slip states     {} at {:.0} Hz, {} sequence gaps, {} fresh",
        summary.states, summary.rate_hz, summary.sequence_gaps, summary.fresh_states
    );
    println!("  smallest margin {:.3}", summary.min_margin);
    match (summary.first_beyond_s, summary.true_slip_s) {
        (Some(b), Some(t)) => println!(
            "  boundary crossed at {b:.2} s (predicted mode: {}), object slipped at {t:.2} s: {:.0} ms of warning",
            summary.predicted_mode.as_deref().unwrap_or("-"),
            summary.warning_lead_ms.unwrap_or(0.0)
        ),
        (Some(b), None) => println!("  boundary crossed at {b:.2} s; the object did not slip"),
        (None, Some(t)) => println!("  the object slipped at {t:.2} s WITHOUT a warning"),
        (None, None) => println!("  the boundary was not crossed and the object did not slip"),
    }
    println!(
        "  clean-up        {}",
        if summary.leftover_services == 0 {
            "all processes stopped, no services left".to_string()
        } else {
            format!("{} services left behind!", summary.leftover_services)
        }
    );
    if summary.leftover_services > 0 {
        bail!("shared-memory services of {prefix} were left behind");
    }
    Ok(())
}
