//! What `glance record` costs the 650 Hz slip loop, what it keeps, and how closely
//! `glance replay` reproduces the recorded timing.
//!
//! The simulator streams everything a recorder sees on a live robot (650 Hz wrench and joint
//! states, 30 Hz RGB-D at 640×480) and `glanced` runs its slip loop and pose tracker. Runs of
//! `glanced` alternate without and with `glance record` attached (A B A B), so both see the
//! same machine; then the last recording is replayed into a fresh `glanced` and the replay's
//! timing error against the recorded stamps is read from its summary.
//!
//! `cargo build --release --workspace && cargo bench -p glance-benches --bench record`
//! (`GLANCE_BENCH_SECONDS` sets each run's length, default 15). Not a criterion benchmark:
//! the figures are distributions over long runs. Results go to stdout and
//! `target/glance-bench/record.{json,md}`.

mod support;

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use glance::rt::LoopSummary;
use serde_json::Value;
use support::{out_dir, release_bin};

fn terminate(mut child: Child) {
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let _ = child.wait();
}

#[derive(Debug, serde::Serialize)]
struct LoopRow {
    recorder: bool,
    ticks: u64,
    median_us: f64,
    p99_us: f64,
    max_us: f64,
    missed: u64,
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        println!("record: benchmark");
        return;
    }
    let seconds = support::bench_seconds();
    let (glanced, sim, glance) = (
        release_bin("glanced"),
        release_bin("glance-sim"),
        release_bin("glance"),
    );
    let out_dir = out_dir();
    let model = support::train_slip_model(&out_dir, "record-slip-model.toml");

    let prefix = format!("bench-record-{}", std::process::id());
    let simulator = Command::new(&sim)
        .args(["--prefix", &prefix, "--scenario", "manipulate", "--camera"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(800));
    let mut rows = Vec::new();
    let mut recordings = Vec::new();
    for (round, with_recorder) in [false, true, false, true].into_iter().enumerate() {
        eprintln!(
            "run {}: glanced for {seconds} s {} the recorder …",
            round + 1,
            if with_recorder { "with" } else { "without" }
        );
        let stats = out_dir.join(format!("record-glanced-{round}.json"));
        let daemon = Command::new(&glanced)
            .args(["--prefix", &prefix, "--model"])
            .arg(&model)
            .args(["--pose", "--duration", &seconds.to_string(), "--stats-json"])
            .arg(&stats)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let recorder = with_recorder.then(|| {
            let file = out_dir.join(format!("record-{round}.mcap"));
            let summary = out_dir.join(format!("record-{round}.json"));
            let child = Command::new(&glance)
                .args(["--prefix", &prefix, "record"])
                .arg(&file)
                .args([
                    "--quiet",
                    "--duration",
                    &(seconds - 1).to_string(),
                    "--summary",
                ])
                .arg(&summary)
                .stderr(Stdio::null())
                .spawn()
                .unwrap();
            recordings.push((file, summary));
            child
        });
        let out = daemon.wait_with_output().unwrap();
        assert!(out.status.success(), "glanced failed");
        if let Some(r) = recorder {
            assert!(
                r.wait_with_output().unwrap().status.success(),
                "glance record failed"
            );
        }
        let s: LoopSummary =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        rows.push(LoopRow {
            recorder: with_recorder,
            ticks: s.ticks,
            median_us: s.lateness_median_us,
            p99_us: s.lateness_p99_us,
            max_us: s.lateness_max_us,
            missed: s.missed_ticks,
        });
    }
    terminate(simulator);

    // Replay the last recording into a fresh glanced.
    let (file, summary) = recordings.last().unwrap();
    let replay_prefix = format!("{prefix}-replay");
    let daemon = Command::new(&glanced)
        .args(["--prefix", &replay_prefix, "--model"])
        .arg(&model)
        .args(["--duration", &(seconds + 2).to_string()])
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    let replay_summary = out_dir.join("replay.json");
    let st = Command::new(&glance)
        .args(["--prefix", &replay_prefix, "replay"])
        .arg(file)
        .arg("--summary")
        .arg(&replay_summary)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(st.success(), "glance replay failed");
    terminate(daemon);

    let rec: Value = serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    let rep: Value =
        serde_json::from_str(&std::fs::read_to_string(&replay_summary).unwrap()).unwrap();
    let mean = |with: bool, f: fn(&LoopRow) -> f64| {
        let v: Vec<f64> = rows.iter().filter(|r| r.recorder == with).map(f).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let mut md = format!(
        "| glanced, {seconds} s at 650 Hz | ticks | median µs | p99 µs | max µs | missed |\n|---|---|---|---|---|---|\n"
    );
    for r in &rows {
        md += &format!(
            "| {} | {} | {:.0} | {:.0} | {:.0} | {} |\n",
            if r.recorder {
                "with recorder"
            } else {
                "without"
            },
            r.ticks,
            r.median_us,
            r.p99_us,
            r.max_us,
            r.missed
        );
    }
    md += &format!(
        "\nlateness ratio with / without recorder: median {:.2}, p99 {:.2} (target ≤ 1.10)\n",
        mean(true, |r| r.median_us) / mean(false, |r| r.median_us).max(1.0),
        mean(true, |r| r.p99_us) / mean(false, |r| r.p99_us).max(1.0),
    );
    let secs = rec["seconds"].as_f64().unwrap_or(1.0);
    let mut total = 0u64;
    let mut lost = 0u64;
    md += "\n| stream | recorded | per s | gaps | queue drops |\n|---|---|---|---|---|\n";
    for (name, s) in rec["streams"].as_object().unwrap() {
        let w = s["written"].as_u64().unwrap_or(0);
        if w == 0 {
            continue;
        }
        total += w;
        lost += s["sequence_gaps"].as_u64().unwrap_or(0) + s["queue_drops"].as_u64().unwrap_or(0);
        md += &format!(
            "| {name} | {w} | {:.1} | {} | {} |\n",
            w as f64 / secs,
            s["sequence_gaps"],
            s["queue_drops"]
        );
    }
    md += &format!(
        "\nrecorder: {total} messages in {secs:.1} s ({:.0}/s), {:.1} MB/s of JSON, {:.1} MB/s to disk (zstd), {lost} lost\n",
        total as f64 / secs,
        rec["encoded_bytes"].as_f64().unwrap_or(0.0) / secs / 1e6,
        rec["file_bytes"].as_f64().unwrap_or(0.0) / secs / 1e6,
    );
    md += &format!(
        "replay timing error against the recorded stamps: median {:.0} µs, p99 {:.0} µs, max {:.0} µs\n",
        rep["timing_error_median_us"].as_f64().unwrap_or(f64::NAN),
        rep["timing_error_p99_us"].as_f64().unwrap_or(f64::NAN),
        rep["timing_error_max_us"].as_f64().unwrap_or(f64::NAN),
    );
    print!("{md}");
    std::fs::write(out_dir.join("record.md"), &md).unwrap();
    std::fs::write(
        out_dir.join("record.json"),
        serde_json::to_string_pretty(&(rows, rec, rep)).unwrap(),
    )
    .unwrap();
}
