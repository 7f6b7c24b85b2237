//! End to end, with real processes and real shared memory: glance-sim → glanced → a client.

mod common;

use std::time::{Duration, Instant};

use common::{Proc, unique_prefix, write_model};
use glance::rt::monotonic_ns;
use glance::slip::{SensorMount, SlipMonitor};
use glance_client::{Glance, Subscription};
use glance_ipc::{SlipState, SlipStatus};

const HOLD_WRENCH: [f64; 6] = [0.0, 1.5, -2.0, 0.03, 0.0, 0.0];

/// The first fresh slip state within 10 s, if any.
fn wait_fresh(slip: &mut Subscription<SlipState>) -> Option<SlipState> {
    common::wait_for(Duration::from_secs(10), || {
        slip.next(Duration::from_millis(50))
            .unwrap()
            .filter(|s| s.status.is_fresh())
    })
}

fn start_daemon(prefix: &str, model: &std::path::Path, rt: bool) -> Proc {
    let m = model.to_str().unwrap();
    let mut args = vec!["--prefix", prefix, "--model", m];
    if !rt {
        args.push("--no-rt");
    }
    Proc::spawn("glanced", &args)
}

fn start_hold_sim(prefix: &str, extra: &[&str]) -> Proc {
    let w = HOLD_WRENCH.map(|v| v.to_string()).join(",");
    let mut args = vec![
        "--prefix",
        prefix,
        "--scenario",
        "hold",
        "--no-noise",
        "--grasp-x",
        "0.15",
        "--wrench",
    ];
    args.push(&w);
    args.extend_from_slice(extra);
    Proc::spawn("glance-sim", &args)
}

#[test]
fn slip_states_stream_at_650_hz_with_consecutive_sequence_numbers_and_the_right_margin() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("rate");
    let (model_path, model) = write_model(dir.path());
    let _daemon = start_daemon(&prefix, &model_path, false);
    let _sim = start_hold_sim(&prefix, &[]);
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    // Wait until fresh states flow.
    let first = wait_fresh(&mut slip).expect("fresh slip states within 10 s");

    // The expected margin for the scripted wrench, computed by the library from the same file.
    let mut monitor = SlipMonitor::new(model, SensorMount::SIMULATED_HAND);
    let boundary = monitor.boundary_at(&[0.15]);
    let (fs, ts) = SensorMount::SIMULATED_HAND.to_sensor(
        &[HOLD_WRENCH[0], HOLD_WRENCH[1], HOLD_WRENCH[2]],
        &[HOLD_WRENCH[3], HOLD_WRENCH[4], HOLD_WRENCH[5]],
    );
    let expected = monitor.evaluate(&fs, &ts, &boundary);

    // Rate and staleness over 2-s windows, up to three until one is steady: a stall of this
    // shared VM's scheduler (seen in CI: 560 states/s once; 66 of 1250 stale once, the
    // unprivileged simulator paused ~100 ms) spoils one window, a loop that runs slow or a
    // simulator that keeps missing periods spoils all.
    let mut last = first.header.seq;
    let mut windows = Vec::new();
    let mut steady = false;
    for _window in 0..3 {
        let start = Instant::now();
        let (mut in_window, mut stale) = (0u64, 0u64);
        while start.elapsed() < Duration::from_secs(2) {
            let s = slip
                .next(Duration::from_millis(100))
                .unwrap()
                .expect("a state every tick");
            assert_eq!(s.header.seq, last + 1, "consecutive sequence numbers");
            last = s.header.seq;
            in_window += 1;
            // The simulator runs without real-time priority: on a loaded machine it can miss
            // two periods, and then the state must say STALE (and carry no margin), not look
            // fresh.
            if s.status.has(SlipStatus::STALE_WRENCH) {
                assert!(s.margin.is_nan(), "a stale state carries no margin");
                stale += 1;
                continue;
            }
            assert!(s.status.is_fresh(), "status {:?}", s.status.names());
            assert!(
                (s.margin - expected.margin).abs() < 1e-9,
                "margin {} expected {}",
                s.margin,
                expected.margin
            );
            assert!((s.f_t - expected.f_t).abs() < 1e-9 && (s.tau_n - expected.tau_n).abs() < 1e-9);
            assert!((s.f_slip_lower - boundary.f_lower).abs() < 1e-9);
            assert_eq!(s.mode, expected.mode as u32);
        }
        let rate = in_window as f64 / start.elapsed().as_secs_f64();
        windows.push((rate.round(), stale, in_window));
        // At least 600 states a second, fewer than 2 % of them stale.
        if rate >= 600.0 && stale * 50 < in_window {
            steady = true;
            break;
        }
    }
    assert!(
        steady,
        "no steady 2-s window: (states/s, stale, states) {windows:?}"
    );
}

#[test]
fn a_killed_simulator_is_stale_within_10_ms_and_a_restarted_one_is_picked_up() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("stale");
    let (model_path, _) = write_model(dir.path());
    let mut daemon = start_daemon(&prefix, &model_path, true);
    let mut sim = start_hold_sim(&prefix, &[]);
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    wait_fresh(&mut slip).expect("fresh states");
    // Let the stream settle, then crash the sensor driver.
    std::thread::sleep(Duration::from_millis(300));
    let _ = slip.latest().unwrap();
    let killed_at = monotonic_ns();
    sim.kill9();
    let stale = common::wait_for(Duration::from_secs(2), || {
        slip.next(Duration::from_millis(50))
            .unwrap()
            .filter(|s| s.status.has(SlipStatus::STALE_WRENCH))
    })
    .expect("a STALE state after the kill");
    let delay_ms = (stale.header.stamp_ns as f64 - killed_at as f64) * 1e-6;
    assert!(delay_ms <= 10.0, "STALE {delay_ms:.2} ms after the kill");
    assert!(
        stale.margin.is_nan(),
        "a stale state must not carry a fresh-looking margin"
    );

    let _sim2 = start_hold_sim(&prefix, &[]);
    let fresh = wait_fresh(&mut slip);
    assert!(fresh.is_some(), "fresh again after the simulator restarted");
    assert!(daemon.is_running(), "glanced was not restarted");
    assert_eq!(
        daemon.terminate(),
        Some(0),
        "glanced exits cleanly on SIGTERM"
    );
}

#[test]
fn nan_samples_are_rejected_counted_and_the_loop_goes_on() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("nan");
    let (model_path, _) = write_model(dir.path());
    let _daemon = start_daemon(&prefix, &model_path, false);
    let _sim = start_hold_sim(&prefix, &["--nan-every", "10"]);
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    let mut stats = glance.slip_stats().unwrap();
    wait_fresh(&mut slip).expect("fresh states");
    let mut flagged = 0;
    let mut last = None;
    for _ in 0..1300 {
        let s = slip
            .next(Duration::from_millis(100))
            .unwrap()
            .expect("states keep coming");
        if let Some(p) = last {
            assert_eq!(s.header.seq, p + 1);
        }
        last = Some(s.header.seq);
        if s.status.has(SlipStatus::REJECTED_INPUT) {
            flagged += 1;
        }
        assert!(
            !s.status.is_fresh() || s.margin.is_finite(),
            "a NaN never reaches the margin"
        );
    }
    assert!(flagged > 50, "{flagged} states flagged REJECTED_INPUT");
    // The simulator sent about 130 NaN samples by now. Statistics samples queue up in the
    // subscriber's buffer, so the first one in order may be from early on (seen in CI on a
    // loaded VM: 40): wait for the newest count to reach 50.
    let mut seen = 0;
    let st = common::wait_for(Duration::from_secs(3), || {
        let s = stats.latest().unwrap()?;
        seen = s.rejected_samples;
        (s.rejected_samples >= 50).then_some(s)
    });
    assert!(
        st.is_some(),
        "statistics count at least 50 rejected samples within 3 s (last count {seen})"
    );
}

#[test]
fn monitor_prints_one_json_object_per_line() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("monitor");
    let (model_path, _) = write_model(dir.path());
    let _daemon = start_daemon(&prefix, &model_path, false);
    let _sim = start_hold_sim(&prefix, &[]);
    // Wait until the daemon publishes, then run the real CLI.
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    wait_fresh(&mut slip).expect("fresh states");
    let out = std::process::Command::new(common::bin("glance"))
        .args([
            "monitor", "slip", "--count", "20", "--json", "--prefix", &prefix,
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<_> = text.lines().collect();
    assert_eq!(lines.len(), 20);
    let mut ok = 0;
    for l in lines {
        let v: serde_json::Value = serde_json::from_str(l).unwrap();
        assert!(v["seq"].is_u64(), "{l}");
        if v["status"][0] == "OK" {
            assert!(v["margin"].is_f64() && v["mode"].is_string(), "{l}");
            ok += 1;
        } else {
            assert_eq!(v["status"][0], "STALE", "{l}");
            assert!(v["margin"].is_null(), "a stale margin prints as null: {l}");
        }
    }
    assert!(ok >= 15, "{ok} of 20 states fresh");
}

#[test]
fn monitor_without_a_daemon_says_what_is_missing() {
    let _serial = common::serial();
    let prefix = unique_prefix("nodaemon");
    let out = std::process::Command::new(common::bin("glance"))
        .args([
            "monitor",
            "slip",
            "--count",
            "1",
            "--timeout",
            "0.3",
            "--prefix",
            &prefix,
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("{prefix}/slip/state")) && err.contains("glanced"),
        "{err}"
    );
}
