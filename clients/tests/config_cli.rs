//! The real `glance config` commands: the committed documented defaults, and `check` on a file
//! with one error of each kind.

use std::path::PathBuf;
use std::process::Command;

fn glance() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glance"))
}

fn committed_defaults() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../docs/glance.toml")
}

#[test]
fn the_committed_docs_glance_toml_is_what_glance_config_defaults_prints() {
    let out = glance().args(["config", "defaults"]).output().unwrap();
    assert!(out.status.success());
    let generated = String::from_utf8(out.stdout).unwrap();
    let committed = std::fs::read_to_string(committed_defaults()).unwrap();
    assert!(
        generated == committed,
        "docs/glance.toml is out of date: run `glance config defaults > docs/glance.toml`"
    );
}

#[test]
fn the_documented_defaults_check_clean() {
    let path = committed_defaults();
    let out = glance()
        .args(["config", "check"])
        .arg(&path)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert_eq!(stdout.trim(), format!("{}: OK", path.display()));
}

/// One error of each kind, each on its own line.
// The same file as the library test of the checker (daemon/src/node/config/tests.rs).
const MANY_ERRORS: &str = include_str!("../../daemon/tests/fixtures/many-errors.toml");

#[test]
fn check_lists_every_error_with_its_line_column_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, MANY_ERRORS).unwrap();
    let out = glance()
        .args(["config", "check"])
        .arg(&path)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stdout = String::from_utf8(out.stdout).unwrap();
    let p = path.display().to_string();
    let located: Vec<String> = stdout
        .lines()
        .map(|l| {
            let rest = l
                .strip_prefix(&format!("{p}:"))
                .expect("lines start with the file");
            let mut parts = rest.splitn(4, ": ");
            let (pos, key) = (parts.next().unwrap(), parts.next().unwrap());
            let pos = pos.split(':').next().unwrap();
            format!("{pos} {key}")
        })
        .collect();
    assert_eq!(
        located,
        [
            "2 ipc.prefix",
            "5 slip.rate_hz",
            "6 slip.stale_periods",
            "7 slip.modle",
            "10 slip.sensor.force_limit",
            "13 rt.priority",
            "16 pose.camera_eye",
            "18 pose.urdf",
            "21 camera.width",
            "24 gate.threshold",
            "25 gate.idle_poll_us",
            "27 gatee",
        ],
        "{stdout}"
    );
    for want in [
        format!("{p}:5:11: slip.rate_hz: must be in 1..=10000 Hz, found 0"),
        format!("{p}:6:17: slip.stale_periods: invalid type: string \"two\", expected f64"),
        format!("{p}:13:12: rt.priority: SCHED_FIFO priority must be 1..=99 (0: none), found 120"),
        format!("{p}:21:9: camera.width: must be 1..=640 px, found 1280"),
    ] {
        assert!(stdout.contains(&want), "missing {want:?} in\n{stdout}");
    }
    // An unreadable file is not a list of errors: exit status 2.
    let out = glance()
        .args(["config", "check"])
        .arg(dir.path().join("nope.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}
