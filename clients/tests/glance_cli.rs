//! The real `glance` binary on users' own data.

use std::process::Command;

fn glance() -> Command {
    Command::new(env!("CARGO_BIN_EXE_glance"))
}

#[test]
fn slip_fit_fits_a_users_table_and_predicts() {
    let dir = tempfile::tempdir().unwrap();
    let train = dir.path().join("train.csv");
    let mut text = String::from("# hand x (m), f_slip (N)\nx,f_slip\n");
    for i in 0..15 {
        let x = i as f64 * 0.02;
        text += &format!("{x},{}\n", 6.0 + 1.5 * (10.0 * x).sin());
    }
    std::fs::write(&train, text).unwrap();
    let query = dir.path().join("q.csv");
    std::fs::write(&query, "x\n0.05\n0.13\n5.0\n").unwrap();
    let out = glance()
        .args(["slip", "fit", "--csv"])
        .arg(&train)
        .arg("--predict")
        .arg(&query)
        .args(["--format", "json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let p = v["predictions"].as_array().unwrap();
    assert_eq!(p.len(), 3);
    let truth = 6.0 + 1.5 * (10.0f64 * 0.13).sin();
    assert!((p[1]["mean"].as_f64().unwrap() - truth).abs() < 0.1, "{v}");
    // Far from the data the GP returns its zero prior mean.
    assert!(p[2]["mean"].as_f64().unwrap().abs() < 1e-6);
    assert!(v["log_marginal_likelihood"].is_f64() && v["length_scales"]["x"].is_f64());
    let csv = glance()
        .args(["slip", "fit", "--csv"])
        .arg(&train)
        .output()
        .unwrap();
    let text = String::from_utf8(csv.stdout).unwrap();
    assert!(
        text.contains("# noise_std = ") && text.contains("x,mean,std"),
        "{text}"
    );
}

#[test]
fn slip_fit_bad_csv_names_the_line_and_column() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("bad.csv");
    std::fs::write(&p, "x,f\n0.1,2\n0.2,oops\n").unwrap();
    let out = glance()
        .args(["slip", "fit", "--csv"])
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.csv") && err.contains("line 3") && err.contains("`f`"),
        "{err}"
    );
    let good = dir.path().join("good.csv");
    std::fs::write(&good, "x,f\n0.1,2\n0.2,3\n").unwrap();
    let out = glance()
        .args(["slip", "fit", "--csv"])
        .arg(&good)
        .args(["--target", "zz"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("good.csv") && err.contains("no column `zz`"),
        "{err}"
    );
}

#[test]
fn slip_train_writes_a_model_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.toml");
    let out = glance()
        .args(["slip", "train", "--out"])
        .arg(&p)
        .args(["--restarts", "3"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let m = glance::slip::SlipModel::load(&p).unwrap();
    assert_eq!((m.f_slip.len(), m.tau_slip.len()), (14, 10));
    // The simulated box's f_slip at 12 N lies between 4.8 and 8.4 N.
    let f = m.f_slip.predict(&[0.15]).mean;
    assert!((4.0..9.0).contains(&f), "{f}");
}

#[test]
fn slip_add_updates_a_model_online() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("m.toml");
    let out = glance()
        .args(["slip", "train", "--out"])
        .arg(&p)
        .args(["--restarts", "2"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let before = glance::slip::SlipModel::load(&p).unwrap();
    let out = glance()
        .args(["slip", "add", "--model"])
        .arg(&p)
        .args(["--action", "slide", "--features", "0.29", "--value", "9.5"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let after = glance::slip::SlipModel::load(&p).unwrap();
    assert_eq!(after.f_slip.len(), before.f_slip.len() + 1);
    assert_eq!(after.tau_slip.len(), before.tau_slip.len());
    let (b, a) = (
        before.f_slip.predict(&[0.29]),
        after.f_slip.predict(&[0.29]),
    );
    assert!(
        (a.mean - 9.5).abs() < (b.mean - 9.5).abs(),
        "the model moved towards the new example"
    );
    let bad = glance()
        .args(["slip", "add", "--model"])
        .arg(&p)
        .args([
            "--action",
            "push",
            "--features",
            "0.1,0.2",
            "--value",
            "0.1",
        ])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("features"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}

#[test]
fn render_writes_the_three_maps_and_checks_the_joint_count() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("r.png");
    let out = glance()
        .args(["render", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // Three 640×480 panels side by side, plus a title strip.
    let (w, h) = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!((w, h), (1920, 508));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("glance_arm") && text.contains("pixels covered"),
        "{text}"
    );
    let bad = glance()
        .args(["render", "--joints", "0.1,0.2", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("13 joints"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
    let missing = glance()
        .args(["render", "--urdf", "/nonexistent/robot.urdf", "--out"])
        .arg(&png)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&missing.stderr).contains("/nonexistent/robot.urdf"));
}
