//! `glance top --once --json` against a running glance-sim + glanced: the wrench and slip
//! services at about 650 Hz, who is attached to each, the slip loop's statistics, and the
//! services nobody created shown as absent (and not created by `glance top`).

mod common;

use std::process::Command;
use std::time::Duration;

use common::{Proc, bin, spawn_glanced, unique_prefix, write_model};
use glance_client::Glance;
use iceoryx2::prelude::{MessagingPattern, ServiceName, ipc};
use iceoryx2::service::Service as _;
use serde_json::Value;

fn top_once(prefix: &str) -> Value {
    let out = Command::new(bin("glance"))
        .args(["--prefix", prefix, "top", "--once", "--json"])
        .env("RUST_LOG", "warn")
        .output()
        .expect("running glance top");
    assert!(
        out.status.success(),
        "glance top failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.lines().count(), 1, "one JSON object: {text}");
    serde_json::from_str(&text).unwrap()
}

fn service<'a>(v: &'a Value, leaf: &str) -> &'a Value {
    v["services"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["service"] == leaf)
        .unwrap_or_else(|| panic!("no {leaf} in {v}"))
}

#[test]
fn top_reports_rates_latencies_and_attached_ports_of_a_running_system() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("top");
    let (model, _) = write_model(dir.path());
    let _glanced = spawn_glanced(&prefix, &model, &["--duration", "60"]);
    let _sim = Proc::spawn(
        "glance-sim",
        &[
            "--prefix",
            &prefix,
            "--scenario",
            "hold",
            "--no-noise",
            "--duration",
            "60",
        ],
    );
    // A client of the slip states, as a controller would be.
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    common::fresh_slip(&mut slip).expect("fresh slip states");
    // The statistics go out at 1 Hz: wait for the second, so top has an interval to show.
    std::thread::sleep(Duration::from_millis(2200));

    let v = top_once(&prefix);
    assert_eq!(v["prefix"], prefix.as_str());
    let window = v["window_s"].as_f64().unwrap();
    assert!((0.9..1.5).contains(&window), "{window}");
    let wrench = service(&v, "ft/wrench");
    let state = service(&v, "slip/state");
    let joints = service(&v, "joints/state");
    for (s, subscribers) in [(wrench, 1), (state, 1), (joints, 0)] {
        assert_eq!(s["state"], "live", "{s}");
        let rate = s["rate_hz"].as_f64().unwrap();
        assert!(
            (550.0..750.0).contains(&rate),
            "{} at {rate} Hz",
            s["service"]
        );
        // glance-sim publishes the wrench and joints, glanced the slip states; glanced
        // subscribes to the wrench, this test to the slip states.
        assert_eq!(s["publishers"], 1, "{s}");
        assert_eq!(s["subscribers"], subscribers, "{s}");
        let latency = s["latency_us"].as_f64().unwrap();
        assert!((0.0..100_000.0).contains(&latency), "{s}");
        assert!(
            s["source_latency_us"].as_f64().unwrap() >= latency - 1.0,
            "{s}"
        );
        assert_eq!(s["gaps"], 0, "{s}");
    }
    // glanced's slip loop at 650 Hz (period 1.538 ms) over its last statistics interval.
    let l = &v["slip_loop"];
    assert_eq!(l["since_start"], false, "{l}");
    let ticks = l["ticks"].as_u64().unwrap();
    let expected = l["window_s"].as_f64().unwrap() * 650.0;
    assert!((ticks as f64 - expected).abs() < 0.1 * expected, "{l}");
    assert!(l["lateness_p50_us"].as_f64().unwrap() <= l["lateness_p99_us"].as_f64().unwrap());
    assert!(l["lateness_p99_us"].as_f64().unwrap() <= l["lateness_max_us"].as_f64().unwrap());
    assert_eq!(l["rejected_samples"], 0, "{l}");
    // Nobody runs the touch planner: its services are absent, and top did not create them.
    let shape = service(&v, "touch/shape");
    assert_eq!(shape["state"], "absent", "{shape}");
    assert!(shape["rate_hz"].is_null());
    let name = ServiceName::new(&format!("{prefix}/touch/shape")).unwrap();
    let exists = ipc::Service::does_exist(
        &name,
        iceoryx2::config::Config::global_config(),
        MessagingPattern::PublishSubscribe,
    )
    .unwrap();
    assert!(!exists, "glance top created {name}");
    // The gate is request–response: servers and clients only.
    let gate = service(&v, "gate/grasp");
    assert_eq!(gate["state"], "absent", "{gate}");
    drop(slip);
}
