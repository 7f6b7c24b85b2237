//! What clients cost the 650 Hz slip loop: attach/detach churn, and a client that never reads.
//!
//! `glanced` runs its slip loop on the simulator's wrench stream. Runs alternate (A B C A B C)
//! between no extra client (A), a churning client doing at least 1000 attach → subscribe →
//! read → detach cycles during the run (B), and a client subscribed to the slip state and the
//! wrench stream that never reads (C), so every mode sees the same machine. Per run: the
//! loop's wake-up lateness, missed ticks, and the wrench samples glanced received per second
//! (a blocked publisher would show there); for C, the overflow the lazy client counts when it
//! finally reads.
//!
//! `cargo build --release --workspace && cargo bench -p glance-benches --bench churn`
//! (`GLANCE_BENCH_SECONDS` sets each run's length, default 15). Not a criterion benchmark:
//! the figures are distributions over long runs. Results go to stdout and
//! `target/glance-bench/churn.{json,md}`.

mod support;

use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use glance::rt::LoopSummary;
use glance_client::Glance;
use glance_ipc::{ProcessKind, WrenchSample, leaf};
use support::{out_dir, release_bin};

fn terminate(mut child: Child) {
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let _ = child.wait();
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
enum Mode {
    Alone,
    Churn,
    LazyReader,
}

#[derive(Debug, serde::Serialize)]
struct Row {
    mode: Mode,
    ticks: u64,
    median_us: f64,
    p99_us: f64,
    max_us: f64,
    missed: u64,
    wrench_per_s: f64,
    client_cycles: u64,
    lazy_missed: u64,
}

/// Attach/detach cycles as fast as they go until `stop`.
fn churn(prefix: String, stop: Arc<AtomicBool>, cycles: Arc<AtomicU64>) {
    while !stop.load(Ordering::Relaxed) {
        let g = Glance::attach(&prefix).expect("attach");
        let mut slip = g.slip().expect("subscribe");
        let _ = slip.latest().expect("read");
        drop(slip);
        drop(g);
        cycles.fetch_add(1, Ordering::Relaxed);
    }
}

/// Wrench samples glanced has received so far, from its health report.
fn wrench_received(glance: &Glance) -> u64 {
    let mut watch = glance.health(ProcessKind::Glanced).unwrap();
    let start = Instant::now();
    loop {
        watch.alive().unwrap();
        if let Some(r) = watch.last_report()
            && let Some(i) = r.inputs().iter().find(|i| i.name() == leaf::WRENCH)
        {
            return i.received;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "no health report"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("churn: benchmark");
        return;
    }
    let seconds = support::bench_seconds();
    let (glanced, sim) = (release_bin("glanced"), release_bin("glance-sim"));
    let out_dir = out_dir();
    let model = support::train_slip_model(&out_dir, "churn-slip-model.toml");
    let prefix = format!("bench-churn-{}", std::process::id());
    let simulator = Command::new(&sim)
        .args(["--prefix", &prefix, "--scenario", "manipulate"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    let monitor = Glance::attach(&prefix).unwrap();
    let mut rows = Vec::new();
    let modes = [Mode::Alone, Mode::Churn, Mode::LazyReader];
    for (round, mode) in modes.iter().chain(&modes).copied().enumerate() {
        eprintln!("run {}: glanced for {seconds} s, {mode:?} …", round + 1);
        let stats = out_dir.join(format!("churn-glanced-{round}.json"));
        let daemon = Command::new(&glanced)
            .args(["--prefix", &prefix, "--model"])
            .arg(&model)
            .args(["--duration", &seconds.to_string(), "--stats-json"])
            .arg(&stats)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let first = wrench_received(&monitor);
        let t0 = Instant::now();
        let stop = Arc::new(AtomicBool::new(false));
        let cycles = Arc::new(AtomicU64::new(0));
        let churner = (mode == Mode::Churn).then(|| {
            let (p, s, c) = (prefix.clone(), stop.clone(), cycles.clone());
            std::thread::spawn(move || churn(p, s, c))
        });
        let lazy = (mode == Mode::LazyReader).then(|| {
            let g = Glance::attach(&prefix).unwrap();
            let mut slip = g.slip().unwrap();
            let mut wrench = g.subscribe::<WrenchSample>(g.names().wrench()).unwrap();
            // One sample each, so the client knows where the streams stood; then it stops
            // reading for the rest of the run.
            let wait = Duration::from_secs(5);
            assert!(slip.next(wait).unwrap().is_some() && wrench.next(wait).unwrap().is_some());
            (g, slip, wrench)
        });
        // Stop the clients a little before glanced ends, and read its count before it does.
        std::thread::sleep(Duration::from_secs(seconds.saturating_sub(2).max(1)));
        let last = wrench_received(&monitor);
        let wrench_per_s = (last - first) as f64 / t0.elapsed().as_secs_f64();
        stop.store(true, Ordering::Relaxed);
        if let Some(c) = churner {
            c.join().unwrap();
        }
        // The lazy client reads at last: what its queues overwrote is counted, not silent.
        let lazy_missed = lazy.map_or(0, |(_g, slip, wrench)| {
            while slip.poll_with(|_| ()).unwrap().is_some() {}
            while wrench.poll_with(|_| ()).unwrap().is_some() {}
            slip.missed() + wrench.missed()
        });
        let out = daemon.wait_with_output().unwrap();
        assert!(out.status.success(), "glanced failed");
        let s: LoopSummary =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        let client_cycles = cycles.load(Ordering::Relaxed);
        if mode == Mode::Churn {
            assert!(
                client_cycles >= 1000,
                "only {client_cycles} attach/detach cycles in {seconds} s: lengthen the run"
            );
        }
        rows.push(Row {
            mode,
            ticks: s.ticks,
            median_us: s.lateness_median_us,
            p99_us: s.lateness_p99_us,
            max_us: s.lateness_max_us,
            missed: s.missed_ticks,
            wrench_per_s,
            client_cycles,
            lazy_missed,
        });
    }
    terminate(simulator);

    let mean = |m: Mode, f: fn(&Row) -> f64| {
        let v: Vec<f64> = rows.iter().filter(|r| r.mode == m).map(f).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let mut md = format!(
        "| glanced, {seconds} s at 650 Hz | ticks | median µs | p99 µs | max µs | missed | wrench/s | client cycles | lazy client's missed samples |\n|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in &rows {
        md += &format!(
            "| {:?} | {} | {:.0} | {:.0} | {:.0} | {} | {:.1} | {} | {} |\n",
            r.mode,
            r.ticks,
            r.median_us,
            r.p99_us,
            r.max_us,
            r.missed,
            r.wrench_per_s,
            r.client_cycles,
            r.lazy_missed
        );
    }
    for m in [Mode::Churn, Mode::LazyReader] {
        md += &format!(
            "\n{m:?} / alone: lateness median {:.2}, p99 {:.2}; wrench rate {:.3}\n",
            mean(m, |r| r.median_us) / mean(Mode::Alone, |r| r.median_us).max(1.0),
            mean(m, |r| r.p99_us) / mean(Mode::Alone, |r| r.p99_us).max(1.0),
            mean(m, |r| r.wrench_per_s) / mean(Mode::Alone, |r| r.wrench_per_s).max(1.0),
        );
    }
    println!("{md}");
    std::fs::write(out_dir.join("churn.md"), &md).unwrap();
    std::fs::write(
        out_dir.join("churn.json"),
        serde_json::to_string_pretty(&rows).unwrap(),
    )
    .unwrap();
}
