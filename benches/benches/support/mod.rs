//! Shared by the whole-process benchmarks (not a benchmark itself: Cargo discovers only files
//! directly in `benches/`).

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
