//! `glance demo` runs through all four capabilities (short mode), writes its recording and
//! report, and leaves no processes or shared memory behind.

mod common;

#[test]
fn demo_runs_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let (pid, output) = common::run_glance_captured(&[
        "demo",
        "--short",
        "--duration",
        "6.2",
        "--plain",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "demo failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["leftover_services"], 0);
    // Every process of the system (simulator with its renderer, glanced with the slip loop
    // and the pose tracker, touchd, gated, the recorder, the demo) shares two cores here, in
    // debug builds and without real-time privileges: the slip loop then gets 65–90 % of its
    // 650 ticks a second (measured 2450–3900 states in the 6.2 s); a stalled or slow loop
    // gives far fewer. The demo (a normal-priority client) may miss a few states, never more
    // than 1 %.
    let states = summary["states"].as_u64().unwrap();
    assert!(states > 2000, "{summary}");
    assert!(
        summary["sequence_gaps"].as_u64().unwrap() * 100 <= states,
        "{summary}"
    );
    // The boundary is crossed before the simulated object actually slips.
    let lead = summary["warning_lead_ms"]
        .as_f64()
        .expect("a warning before the slip");
    assert!(lead > 0.0, "{summary}");
    assert_eq!(summary["predicted_mode"], "rotation");
    // Every capability ran.
    assert!(
        summary["pose"]["estimates"].as_u64().unwrap() > 10,
        "{summary}"
    );
    assert!(
        summary["pose"]["converged"].as_u64().unwrap() > 0,
        "{summary}"
    );
    let touches = summary["touch"]["touches"].as_u64().unwrap();
    assert!((1..=3).contains(&touches), "{summary}");
    assert_eq!(
        summary["touch"]["best"].as_array().unwrap().len() as u64,
        touches + 1,
        "one category per model update: {summary}"
    );
    assert_eq!(summary["gate"]["passed"], true, "{summary}");
    let last = summary["gate"]["steps"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert!(last["p_executed"].as_f64().unwrap() >= last["threshold"].as_f64().unwrap());
    // The recording holds the run: slip states at 650 Hz, the gate's verdicts, the touches.
    let rec = &summary["recording"];
    assert_eq!(rec["streams"]["slip"]["queue_drops"], 0, "{rec}");
    let mut counts = std::collections::BTreeMap::<String, u64>::new();
    for m in glance::recording::RecordingReader::open(&out.join("demo.mcap"))
        .unwrap()
        .messages()
    {
        *counts
            .entry(m.unwrap().message.stream().name().to_string())
            .or_default() += 1;
    }
    assert!(counts["slip"] > 3000, "{counts:?}");
    assert!(counts["gate-verdict"] >= 2, "{counts:?}");
    assert_eq!(counts["tactile"], touches, "{counts:?}");
    assert!(counts["pose"] > 10, "{counts:?}");
    assert!(
        !counts.contains_key("rgbd"),
        "camera frames only with --record-camera"
    );
    for f in ["report.md", "demo.png", "summary.json", "demo.mcap"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // No process of this demo is left: its prefix appears in no command line.
    let prefix = format!("glance-demo-{pid}");
    common::assert_nothing_left(&prefix);
}
