//! Tick lateness of glanced's 650 Hz slip loop over ≥ 20 s, next to `cyclictest` (Debian
//! `rt-tests`) at the same period and priority, in the same run and under the same background
//! load (the simulator streaming at 650 Hz).
//!
//! `cargo build --release --workspace && cargo bench -p glance-benches --bench loop_lateness`
//! (`GLANCE_BENCH_SECONDS` sets the length of each run, default 20.)
//!
//! Not a criterion benchmark: the figure is a distribution over one long run, not a per-call
//! time. Results go to stdout and `target/glance-bench/loop_lateness.{json,md}`.

mod support;

use std::process::{Command, Stdio};
use std::time::Duration;

use glance::gp::FitOptions;
use glance::rt::LoopSummary;
use glance_client::cli::slip_train::{TauAction, train};
use glance_sim::campaign::Campaign;
use support::{out_dir, release_bin};

const PERIOD_US: u64 = 1538; // 650 Hz
const PRIORITY: u32 = 80;

#[derive(Debug, serde::Serialize)]
struct Row {
    what: String,
    samples: u64,
    median_us: f64,
    p99_us: f64,
    max_us: f64,
    missed: u64,
}

/// Runs cyclictest and reads its histogram (1 µs bins).
fn cyclictest(seconds: u64) -> Option<Row> {
    let out = Command::new("cyclictest")
        .args([
            "-t1",
            &format!("-p{PRIORITY}"),
            &format!("-i{PERIOD_US}"),
            &format!("-D{seconds}"),
            "-m",
            "-q",
            "-h2000",
        ])
        .output();
    let out = match out {
        Ok(o) if o.status.success() => o,
        Ok(o) => {
            eprintln!("cyclictest failed: {}", String::from_utf8_lossy(&o.stderr));
            return None;
        }
        Err(e) => {
            eprintln!("cyclictest not available ({e}); install Debian's rt-tests");
            return None;
        }
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let mut bins = Vec::new();
    let mut max_us = 0.0;
    let mut overflows = 0;
    for line in text.lines() {
        if let Some(rest) = line.strip_prefix("# Max Latencies:") {
            max_us = rest
                .split_whitespace()
                .next()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0.0);
        } else if let Some(rest) = line.strip_prefix("# Histogram Overflows:") {
            overflows = rest
                .split_whitespace()
                .next()
                .and_then(|v| v.parse().ok())
                .unwrap_or(0);
        } else if !line.starts_with('#') {
            let mut it = line.split_whitespace();
            if let (Some(b), Some(c)) = (it.next(), it.next())
                && let (Ok(b), Ok(c)) = (b.parse::<usize>(), c.parse::<u64>())
            {
                bins.push((b, c));
            }
        }
    }
    let total: u64 = bins.iter().map(|b| b.1).sum::<u64>() + overflows;
    let quantile = |q: f64| {
        let rank = (q * total as f64).ceil() as u64;
        let mut seen = 0;
        for &(b, c) in &bins {
            seen += c;
            if seen >= rank {
                return b as f64;
            }
        }
        max_us
    };
    Some(Row {
        what: format!("cyclictest -p{PRIORITY} -i{PERIOD_US} -m"),
        samples: total,
        median_us: quantile(0.5),
        p99_us: quantile(0.99),
        max_us,
        missed: 0,
    })
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("loop_lateness: benchmark");
        return;
    }
    let seconds: u64 = std::env::var("GLANCE_BENCH_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(20);
    let (glanced, sim) = (release_bin("glanced"), release_bin("glance-sim"));
    let out_dir = out_dir();
    let model = out_dir.join("slip-model.toml");
    let runs = Campaign {
        tests: 0,
        ..Campaign::default()
    }
    .run();
    train(&runs, TauAction::Push, &FitOptions::default())
        .unwrap()
        .save(&model)
        .unwrap();

    let prefix = format!("bench-lateness-{}", std::process::id());
    let mut simulator = Command::new(&sim)
        .args(["--prefix", &prefix, "--scenario", "manipulate"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    eprintln!("cyclictest for {seconds} s …");
    let baseline = cyclictest(seconds);
    eprintln!("glanced for {seconds} s …");
    let stats = out_dir.join("glanced-stats.json");
    let status = Command::new(&glanced)
        .args([
            "--prefix",
            &prefix,
            "--model",
            model.to_str().unwrap(),
            "--priority",
            &PRIORITY.to_string(),
        ])
        .args([
            "--duration",
            &seconds.to_string(),
            "--stats-json",
            stats.to_str().unwrap(),
        ])
        .stderr(Stdio::null())
        .status()
        .unwrap();
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(simulator.id() as i32, libc::SIGTERM) };
    let _ = simulator.wait();
    assert!(status.success(), "glanced failed");
    let s: LoopSummary = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let glance_row = Row {
        what: format!("glanced slip loop (rt: {})", s.rt.join(", ")),
        samples: s.ticks,
        median_us: s.lateness_median_us,
        p99_us: s.lateness_p99_us,
        max_us: s.lateness_max_us,
        missed: s.missed_ticks,
    };
    let mut md = format!(
        "| {seconds} s at 650 Hz | ticks | median µs | p99 µs | max µs | missed |\n|---|---|---|---|---|---|\n"
    );
    let mut rows = vec![];
    if let Some(b) = &baseline {
        rows.push(b);
    }
    rows.push(&glance_row);
    for r in &rows {
        md += &format!(
            "| {} | {} | {:.0} | {:.0} | {:.0} | {} |\n",
            r.what, r.samples, r.median_us, r.p99_us, r.max_us, r.missed
        );
    }
    if let Some(b) = &baseline {
        let ratio = glance_row.p99_us / b.p99_us.max(1.0);
        md += &format!(
            "\np99 ratio glanced / cyclictest: {ratio:.2} (target ≤ 1.5); glanced compute per tick: mean {:.1} µs, max {:.1} µs\n",
            s.compute_mean_us, s.compute_max_us
        );
    }
    print!("{md}");
    std::fs::write(out_dir.join("loop_lateness.md"), &md).unwrap();
    std::fs::write(
        out_dir.join("loop_lateness.json"),
        serde_json::to_string_pretty(&(baseline, glance_row)).unwrap(),
    )
    .unwrap();
}
