//! The real `glanced` binary on bad input: every error names the file and the line or field.

use std::process::Command;

fn glanced() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glanced"))
}

#[test]
fn prints_a_default_config_that_it_accepts() {
    let out = glanced().arg("--print-config").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("rate_hz = 650.0"), "{text}");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("glance.toml");
    std::fs::write(&p, text).unwrap();
    glance::node::GlancedConfig::load(&p).unwrap();
}

#[test]
fn malformed_config_names_the_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, "[slip]\nrate_hz = 650.0\nstale_periods = \"two\"\n").unwrap();
    let out = glanced().arg("--config").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml") && err.contains("line 3"), "{err}");
}

#[test]
fn malformed_model_names_the_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("model.toml");
    std::fs::write(&p, "format = \"glance-slip-model\"\nversion = 1\ndescription = \"\"\nfeatures = [\"hand_x\"]\nconfidence_k = 2.0\n[f_slip]\naction = \"slide\"\nsignal_std = 1.0\nlength_scales = [0.1, 0.2]\nnoise_std = 0.1\nlog_marginal_likelihood = 0.0\ninputs = [[0.1]]\noutputs = [1.0]\n[tau_slip]\naction = \"push\"\nsignal_std = 1.0\nlength_scales = [0.1]\nnoise_std = 0.1\nlog_marginal_likelihood = 0.0\ninputs = [[0.1]]\noutputs = [1.0]\n").unwrap();
    let out = glanced()
        .arg("--model")
        .arg(&p)
        .arg("--no-rt")
        .arg("--prefix")
        .arg("cli-badmodel")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("model.toml") && err.contains("f_slip.length_scales"),
        "{err}"
    );
    let missing = glanced()
        .arg("--model")
        .arg(dir.path().join("nope.toml"))
        .arg("--no-rt")
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&missing.stderr).contains("nope.toml"));
}
