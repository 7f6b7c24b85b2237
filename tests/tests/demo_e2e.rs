//! `glance demo` runs to completion and leaves no processes or shared memory behind.

mod common;

use std::process::Command;

#[test]
fn demo_runs_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let child = Command::new(common::bin("glance"))
        .args([
            "demo",
            "--duration",
            "6.2",
            "--plain",
            "--out",
            out.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let output = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "demo failed:\n{stdout}\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["leftover_services"], 0);
    assert_eq!(summary["sequence_gaps"], 0);
    assert!(summary["states"].as_u64().unwrap() > 3000, "{summary}");
    // The boundary is crossed before the simulated object actually slips.
    let lead = summary["warning_lead_ms"]
        .as_f64()
        .expect("a warning before the slip");
    assert!(lead > 0.0, "{summary}");
    assert_eq!(summary["predicted_mode"], "rotation");
    // No process of this demo is left: its prefix appears in no command line.
    let prefix = format!("glance-demo-{pid}");
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(entry.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            assert!(!cmd.contains(&prefix), "left running: {cmd}");
        }
    }
    assert!(
        glance_client::cli::demo::services_with_prefix(&prefix)
            .unwrap()
            .is_empty()
    );
}
