//! One configuration file for every process: glanced, glance-sim, glance-touchd and
//! glance-gated all start from the same file (and nothing else but `--config`), each uses its
//! own sections, and they talk under the file's prefix. Relative paths in the file are found
//! next to it although the processes run elsewhere.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::{Proc, bin, unique_prefix, write_model};
use glance::task::features::{FeatureGroup, Task};
use glance_client::{GateClient, Glance};
use glance_ipc::qos::{self, Qos};
use glance_ipc::{GateVerdict, GraspQuery, RgbdFrame, ShapeSummary, TactileContacts};
use iceoryx2::prelude::{PortFactory, ipc};

/// The gate model `glance experiment gate` trained (the one `glance demo` carries), copied to
/// `dir/gate-model.json`; returns a grasp's features for a query (any finite values within
/// range are a valid query).
fn write_gate_model(dir: &Path) -> Vec<f64> {
    let trained = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/gate/gate-model.json");
    std::fs::copy(&trained, dir.join("gate-model.json"))
        .unwrap_or_else(|e| panic!("copying {}: {e}", trained.display()));
    let mut grasp = vec![0.1; glance_ipc::GRASP_FEATURES];
    grasp[FeatureGroup::Obcl.range().start] = 0.0;
    grasp
}

/// Waits until `count()` is at least 1.
fn wait_attached(what: &str, mut count: impl FnMut() -> usize) {
    common::wait_for(Duration::from_secs(20), || (count() > 0).then_some(()))
        .unwrap_or_else(|| panic!("{what}: nobody attached within 20 s"));
}

#[test]
fn every_process_starts_from_one_shared_file_and_talks_under_its_prefix() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    write_model(dir.path());
    let grasp = write_gate_model(dir.path());
    let prefix = unique_prefix("config");
    let config = dir.path().join("glance.toml");
    // Relative paths: model.toml and gate-model.json lie next to the file, not in the
    // processes' working directory.
    std::fs::write(
        &config,
        format!(
            r#"[ipc]
prefix = "{prefix}"

[slip]
model = "model.toml"

[rt]
priority = 0
lock_memory = false

[camera]
fx = 262.5
fy = 262.5
cx = 159.5
cy = 119.5
width = 320
height = 240

[sim]
scenario = "hold"
noise = false
camera = true

[sim.hold]
grasp_x = 0.15
wrench = [0.0, 1.5, -2.0, 0.03, 0.0, 0.0]

[touch]
strategy = "random"

[gate]
model = "gate-model.json"
threshold = 0.37
"#
        ),
    )
    .unwrap();
    let c = config.to_str().unwrap();
    let _glanced = Proc::spawn("glanced", &["--config", c, "--duration", "60"]);
    let _sim = Proc::spawn("glance-sim", &["--config", c, "--duration", "60"]);
    let _touchd = Proc::spawn("glance-touchd", &["--config", c, "--duration", "60"]);
    let _gated = Proc::spawn("glance-gated", &["--config", c, "--duration", "60"]);

    let glance = Glance::attach(&prefix).unwrap();
    // glanced (its model from the file) on glance-sim's hold wrench ([sim.hold]).
    let mut slip = glance.slip().unwrap();
    let fresh = common::fresh_slip(&mut slip)
        .expect("a fresh slip state (with the file's model) on the file's prefix");
    assert!((fresh.f_t - 2.5).abs() < 0.05, "f_t = {}", fresh.f_t);
    assert!((fresh.tau_n - 0.03).abs() < 0.005, "τ_n = {}", fresh.tau_n);

    // glance-sim's camera with [camera]'s intrinsics.
    let mut frames = glance
        .subscribe_with::<RgbdFrame>(glance.names().rgbd(), Qos::IMAGE)
        .unwrap();
    let k = common::wait_for(Duration::from_secs(20), || {
        frames
            .next_with(Duration::from_millis(100), |f| f.intrinsics)
            .unwrap()
    })
    .expect("an RGB-D frame");
    assert_eq!((k.width, k.height, k.fx, k.cx), (320, 240, 262.5, 159.5));

    // glance-gated with [gate]'s model and threshold.
    let mut client = GateClient::open(&glance).unwrap();
    let mut q = GraspQuery {
        task: Task::Pouring.id(),
        ..GraspQuery::default()
    };
    q.features.copy_from_slice(&grasp);
    let v = client.ask(q, Duration::from_secs(30)).unwrap();
    assert!(
        v.verdict == GateVerdict::ACCEPTED || v.verdict == GateVerdict::REJECTED,
        "{v:?}"
    );
    assert_eq!(v.threshold, 0.37);

    // glance-touchd: subscribed to the tactile contacts, publishing shapes, under the prefix.
    let names = glance.names().clone();
    let tactile =
        qos::open_data::<ipc::Service, TactileContacts>(glance.node(), &names.tactile()).unwrap();
    wait_attached("tactile/contacts", || {
        tactile.dynamic_config().number_of_subscribers()
    });
    let shapes =
        qos::open_data::<ipc::Service, ShapeSummary>(glance.node(), &names.touch_shape()).unwrap();
    wait_attached("touch/shape", || {
        shapes.dynamic_config().number_of_publishers()
    });
}

#[test]
fn an_unknown_key_in_any_section_stops_every_process_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("shared.toml");
    std::fs::write(
        &config,
        "[ipc]\nprefix = \"e2e-cfg-bad\"\n\n[gate]\nthresold = 0.5\n",
    )
    .unwrap();
    for name in ["glanced", "glance-sim", "glance-touchd", "glance-gated"] {
        let out = Command::new(bin(name))
            .arg("--config")
            .arg(&config)
            .env("RUST_LOG", "warn")
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(&format!(
                "{}:5:1: gate.thresold: unknown field",
                config.display()
            )),
            "{name}: {err}"
        );
    }
}

#[test]
fn every_process_prints_the_same_documented_defaults() {
    let defaults = Command::new(bin("glance"))
        .args(["config", "defaults"])
        .output()
        .unwrap();
    assert!(defaults.status.success());
    for name in ["glanced", "glance-sim", "glance-touchd", "glance-gated"] {
        let out = Command::new(bin(name))
            .arg("--print-config")
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}");
        assert!(
            out.stdout == defaults.stdout,
            "{name} --print-config differs"
        );
    }
}
