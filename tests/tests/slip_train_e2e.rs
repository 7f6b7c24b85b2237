//! Training a slip model from recordings with real processes: `glance-sim --scenario training`
//! plays paper B's slides and pushes live, `glance
//! record` writes them, `glance slip train --slides-from … --pushes-from …` trains on the
//! grasp episodes. The model must know the true f_slip of the simulated box and agree with
//! a model trained on the same campaign simulated offline; a recording without the grasp
//! stream is refused with its name.

mod common;

use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{Proc, run_glance, serial, unique_prefix, wait_for};
use glance::slip::SlipModel;
use glance_sim::campaign::Campaign;
use glance_sim::object::FrictionBox;

/// Records `count` actions of the training scenario of `action` (the given services) until
/// the simulator ends.
fn record(dir: &Path, action: &str, count: &str, services: &str) -> PathBuf {
    let prefix = unique_prefix(&format!("train-{action}"));
    let file = dir.join(format!("{action}.mcap"));
    let mut recorder = Proc::spawn(
        "glance",
        &[
            "--prefix",
            &prefix,
            "record",
            file.to_str().unwrap(),
            "--services",
            services,
            "--quiet",
        ],
    );
    // The recorder subscribes before the first action starts (0.3 s of release first).
    std::thread::sleep(Duration::from_millis(500));
    let args = [
        "--prefix",
        &prefix,
        "--scenario",
        "training",
        "--training-action",
        action,
        "--training-count",
        count,
    ];
    let mut sim = Proc::spawn("glance-sim", &args);
    let ended = wait_for(Duration::from_secs(60), || {
        (!sim.is_running()).then_some(())
    });
    assert!(ended.is_some(), "the training scenario did not end");
    assert_eq!(sim.child.wait().unwrap().code(), Some(0));
    std::thread::sleep(Duration::from_millis(200));
    assert_eq!(recorder.terminate(), Some(0), "glance record");
    file
}

#[test]
fn a_model_trained_from_recorded_actions_knows_the_simulated_box() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let slides = record(dir.path(), "slide", "6", "wrench,grasp");
    let pushes = record(dir.path(), "push", "6", "wrench,grasp");
    let out = dir.path().join("model.toml");
    let (ok, log) = run_glance(&[
        "slip",
        "train",
        "--slides-from",
        slides.to_str().unwrap(),
        "--pushes-from",
        pushes.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "glance slip train: {log}");
    assert!(
        log.contains("slides: 6 grasp episodes, 6 examples, 0 left out, 0 samples rejected"),
        "{log}"
    );
    assert!(
        log.contains("pushes: 6 grasp episodes, 6 examples, 0 left out, 0 samples rejected"),
        "{log}"
    );
    let recorded = SlipModel::load(&out).unwrap();
    assert!(recorded.description.contains("6 recorded slides"));
    let offline = glance_client::cli::slip_train::train(
        &Campaign {
            slides: 6,
            pushes: 6,
            rotations: 6,
            tests: 0,
            ..Campaign::default()
        }
        .run(),
        glance_client::cli::slip_train::TauAction::Push,
        &Default::default(),
    )
    .unwrap();
    let object = FrictionBox::default();
    for x in [0.04, 0.09, 0.14, 0.19, 0.24] {
        let f = recorded.f_slip.predict(&[x]).mean;
        let truth = object.f_slip(x, 12.0);
        // Grip force varies by 3 % per trial and the GP smooths six examples.
        assert!(
            (f / truth - 1.0).abs() < 0.12,
            "f_slip({x}) {f} vs true {truth}"
        );
        let f_off = offline.f_slip.predict(&[x]).mean;
        assert!(
            (f / f_off - 1.0).abs() < 0.12,
            "f_slip({x}) {f} vs offline {f_off}"
        );
        let tau = recorded.tau_slip.predict(&[x]).mean;
        let tau_off = offline.tau_slip.predict(&[x]).mean;
        assert!(
            (tau / tau_off - 1.0).abs() < 0.1,
            "tau_slip({x}) {tau} vs offline {tau_off}"
        );
    }
}

#[test]
fn a_recording_without_grasp_states_is_refused_by_name() {
    let _serial = serial();
    let dir = tempfile::tempdir().unwrap();
    let wrench_only = record(dir.path(), "slide", "1", "wrench");
    let (ok, log) = run_glance(&[
        "slip",
        "train",
        "--slides-from",
        wrench_only.to_str().unwrap(),
        "--pushes-from",
        wrench_only.to_str().unwrap(),
        "--out",
        dir.path().join("m.toml").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        log.contains("slide.mcap") && log.contains("grasp"),
        "the error names the file and what is missing: {log}"
    );
    let (ok, log) = run_glance(&[
        "slip",
        "train",
        "--pushes-from",
        wrench_only.to_str().unwrap(),
    ]);
    assert!(!ok && log.contains("--slides-from"), "{log}");
}
