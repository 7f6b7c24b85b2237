//! The real `glance-sim` binary: bad arguments are refused with a clear message.

use std::process::Command;

#[test]
fn rejects_a_bad_prefix_and_a_non_finite_wrench() {
    let out = Command::new(env!("CARGO_BIN_EXE_glance-sim"))
        .args(["--prefix", "a b", "--duration", "0.1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--prefix"));
    let out = Command::new(env!("CARGO_BIN_EXE_glance-sim"))
        .args([
            "--scenario",
            "hold",
            "--wrench",
            "0,NaN,0,0,0,0",
            "--duration",
            "0.1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("finite"));
}
