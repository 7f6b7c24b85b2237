//! Task gating end to end, as a user runs it: `glance experiment gate` simulates grasps,
//! selects and evaluates the models and writes the gate model; `glance-gated` serves it
//! over request–response; this test asks it about grasps from the experiment's own CSV
//! (answers must equal the library's engine on the same model), sends bad queries (each
//! answered INVALID, none crashing it), runs `glance gate demo` against it, and stops it.

mod common;

use std::time::Duration;

use common::{Proc, bin, unique_prefix};
use glance::task::features::Task;
use glance::task::gate::{GateEngine, GateModel};
use glance_client::{GateClient, Glance};
use glance_ipc::{GateStage, GateVerdict, GraspQuery, PLANNED_FEATURES};
use glance_sim::grasp::csv::read_csv;

#[test]
fn experiment_model_served_by_glance_gated() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("gate");
    let status = std::process::Command::new(bin("glance"))
        .args([
            "experiment",
            "gate",
            "--hypotheses",
            "150",
            "--trials",
            "3",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("RUST_LOG", "warn")
        .output()
        .expect("running glance experiment gate");
    assert!(
        status.status.success(),
        "glance experiment gate failed: {}\n{}",
        status.status,
        String::from_utf8_lossy(&status.stderr)
    );
    for f in [
        "table.md",
        "auc.csv",
        "roc.csv",
        "roc.png",
        "dags.png",
        "dag_pouring.dot",
        "npos_maps.png",
        "grasps.csv",
        "selection.json",
        "gate-model.json",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let table = std::fs::read_to_string(out.join("table.md")).unwrap();
    assert!(table.contains("Table II") && table.contains("BN partial"));
    let model_path = out.join("gate-model.json");
    let mut engine = GateEngine::new(GateModel::load(&model_path).unwrap()).unwrap();
    let records = read_csv(&out.join("grasps.csv")).unwrap();
    assert!(records.len() > 50);

    let prefix = unique_prefix("gate");
    let mut gated = Proc::spawn(
        "glance-gated",
        &["--model", model_path.to_str().unwrap(), "--prefix", &prefix],
    );
    let glance = Glance::attach(&prefix).unwrap();
    let mut client = GateClient::open(&glance).unwrap();
    let mut asked = 0;
    for (i, r) in records.iter().enumerate().step_by(records.len() / 20) {
        let values = r.features.values();
        for task in Task::ALL {
            for (stage, executed) in [(GateStage::PLANNED, false), (GateStage::EXECUTED, true)] {
                let mut q = GraspQuery {
                    hypothesis: i as u64,
                    task: task.id(),
                    stage,
                    ..GraspQuery::default()
                };
                q.features.copy_from_slice(&values);
                // The first answer waits for glance-gated to start and load the model.
                let timeout = Duration::from_secs(if asked == 0 { 30 } else { 2 });
                let v = client.ask(q, timeout).unwrap();
                asked += 1;
                assert_eq!(v.hypothesis, i as u64);
                assert!(
                    v.verdict == GateVerdict::ACCEPTED || v.verdict == GateVerdict::REJECTED,
                    "{v:?}"
                );
                let (p, threshold) = engine.p_success(task, executed, &values).unwrap();
                assert_eq!(v.p_success, p, "gate and library disagree");
                assert_eq!(v.verdict == GateVerdict::ACCEPTED, p >= threshold);
            }
        }
    }
    // Bad queries are answered INVALID and the gate keeps serving.
    let mut bad = GraspQuery {
        stage: GateStage::EXECUTED,
        ..GraspQuery::default()
    };
    bad.features[PLANNED_FEATURES + 1] = f64::NAN;
    assert_eq!(
        client.ask(bad, Duration::from_secs(2)).unwrap().verdict,
        GateVerdict::INVALID
    );
    let wrong_task = GraspQuery {
        task: 7,
        ..GraspQuery::default()
    };
    let v = client.ask(wrong_task, Duration::from_secs(2)).unwrap();
    assert_eq!(v.verdict, GateVerdict::INVALID);
    assert!(v.p_success.is_nan());
    let good = GraspQuery {
        features: {
            let mut f = [0.0; glance_ipc::GRASP_FEATURES];
            f.copy_from_slice(&records[0].features.values());
            f
        },
        ..GraspQuery::default()
    };
    let v = client.ask(good, Duration::from_secs(2)).unwrap();
    assert!(v.verdict == GateVerdict::ACCEPTED || v.verdict == GateVerdict::REJECTED);

    // The double-guarded loop against the running gate.
    let demo = std::process::Command::new(bin("glance"))
        .args([
            "--prefix",
            &prefix,
            "gate",
            "demo",
            "--task",
            "hand-over",
            "--object",
            "water",
            "--max-hypotheses",
            "200",
        ])
        .env("RUST_LOG", "warn")
        .output()
        .expect("running glance gate demo");
    let text = String::from_utf8_lossy(&demo.stdout);
    assert!(
        demo.status.success(),
        "demo failed: {text}\n{}",
        String::from_utf8_lossy(&demo.stderr)
    );
    assert!(
        text.contains("EXECUTED p =") && text.contains("accepted: lift"),
        "{text}"
    );

    assert_eq!(
        gated.terminate(),
        Some(0),
        "glance-gated did not stop cleanly"
    );
}
