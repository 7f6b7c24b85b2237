//! `glance soak`, short: the whole system under client churn and SIGKILL restarts passes its
//! own verdict (every restart recovered, nothing lost, no client error), counts the
//! simulator's NaN samples as rejected, and leaves no process or shared memory behind. The
//! memory-growth verdict needs runs of two minutes or more (the README's figure is ten).

mod common;

#[test]
fn a_short_soak_with_restarts_and_churn_passes_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("soak");
    let (pid, output) = common::run_glance_captured(&[
        "soak",
        "--minutes",
        "0.4",
        "--restart-every",
        "4",
        "--no-camera",
        "--out",
        out.to_str().unwrap(),
    ]);
    let report = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "soak failed:\n{report}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(report.contains("Verdict: **passed**"), "{report}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("soak.json")).unwrap()).unwrap();
    let restarts = s["restarts"].as_array().unwrap();
    assert!(restarts.len() >= 4, "{s}");
    assert!(
        restarts.iter().all(|r| r["recovered_ms"].is_number()),
        "{s}"
    );
    assert!(s["client_cycles"].as_u64().unwrap() >= 50, "{s}");
    assert_eq!(s["client_errors"], 0);
    assert!(s["slip_ticks"].as_u64().unwrap() > 5_000, "{s}");
    // glance-sim sends a NaN wrench every 997 samples: rejected, counted, not lost.
    let wrench = s["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|i| i["process"] == "glanced" && i["input"] == "ft/wrench")
        .unwrap()
        .clone();
    assert!(wrench["rejected"].as_u64().unwrap() >= 1, "{wrench}");
    assert_eq!(wrench["lost"], 0, "{wrench}");
    assert!(s["samples"].as_array().unwrap().len() >= 20);
    for f in ["soak.md", "soak.png"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let prefix = format!("glance-soak-{pid}");
    common::assert_nothing_left(&prefix);
}
