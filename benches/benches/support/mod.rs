//! Shared by the whole-process benchmarks (not a benchmark itself: Cargo discovers only files
//! directly in `benches/`).
// Each benchmark compiles this module and uses only part of it.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// A release binary of the workspace, next to this benchmark's executable; exits with a hint
/// when it has not been built.
pub fn release_bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("the benchmark's executable");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps");
    let p = dir.join(name);
    if !p.is_file() {
        eprintln!(
            "{} is missing: run `cargo build --release --workspace` first",
            p.display()
        );
        std::process::exit(2);
    }
    p
}

/// `target/glance-bench`, created.
pub fn out_dir() -> PathBuf {
    let dir = std::env::current_exe()
        .expect("the benchmark's executable")
        .parent()
        .and_then(Path::parent)
        .and_then(Path::parent)
        .expect("target/")
        .join("glance-bench");
    std::fs::create_dir_all(&dir).expect("creating target/glance-bench");
    dir
}

/// Each run's length, s: `GLANCE_BENCH_SECONDS`, default 15.
pub fn bench_seconds() -> u64 {
    std::env::var("GLANCE_BENCH_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(15)
}

/// A slip model trained by `glance slip train` (the release binary), written to
/// `out_dir/<name>`.
pub fn train_slip_model(out_dir: &Path, name: &str) -> PathBuf {
    let model = out_dir.join(name);
    let st = std::process::Command::new(release_bin("glance"))
        .args(["slip", "train", "--out"])
        .arg(&model)
        .stderr(std::process::Stdio::null())
        .status()
        .expect("running glance slip train");
    assert!(st.success(), "glance slip train failed");
    model
}
