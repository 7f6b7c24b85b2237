//! Helpers of the end-to-end tests: the workspace's binaries, child processes killed on drop,
//! unique service prefixes, a deterministic slip model.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use glance::gp::FitOptions;
use glance::slip::{Feature, SlipModel, TrainingAction, TrainingExample};

/// A workspace binary, built by `cargo test --workspace` (each binary's package has an
/// integration test, which makes Cargo build it).
pub fn bin(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>");
    let p = dir.join(name);
    assert!(
        p.is_file(),
        "{} not built: run `cargo test --workspace` (or `cargo build --workspace`) first",
        p.display()
    );
    p
}

/// Runs the `glance` CLI to its end: whether it succeeded, and its stdout and stderr.
pub fn run_glance(args: &[&str]) -> (bool, String) {
    let out = Command::new(bin("glance"))
        .args(args)
        .env("RUST_LOG", "warn")
        .output()
        .expect("running glance");
    (
        out.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        ),
    )
}

/// `glanced` under `prefix` with the slip model `model`, no real-time set-up, and `extra`
/// flags.
pub fn spawn_glanced(prefix: &str, model: &Path, extra: &[&str]) -> Proc {
    let mut args = vec![
        "--prefix",
        prefix,
        "--model",
        model.to_str().unwrap(),
        "--no-rt",
    ];
    args.extend_from_slice(extra);
    Proc::spawn("glanced", &args)
}

/// Runs the `glance` CLI to its end with its output captured: its pid (the name of the
/// private prefix `demo` and `soak` run under) and its output.
pub fn run_glance_captured(args: &[&str]) -> (u32, std::process::Output) {
    let child = Command::new(bin("glance"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting glance");
    let pid = child.id();
    (pid, child.wait_with_output().expect("waiting for glance"))
}

/// Serialises the end-to-end tests of one test binary: each starts a real 650 Hz system, and
/// several at once on a two-core machine would starve each other's loops.
pub fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());
    LOCK.lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A prefix no other test or instance uses.
pub fn unique_prefix(test: &str) -> String {
    format!("e2e-{test}-{}", std::process::id())
}

/// A child process that is killed when dropped (watchdog for failing tests).
pub struct Proc {
    pub child: Child,
}

impl Proc {
    pub fn spawn(name: &str, args: &[&str]) -> Self {
        let child = Command::new(bin(name))
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .env("RUST_LOG", "warn")
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        Self { child }
    }

    pub fn pid(&self) -> i32 {
        self.child.id() as i32
    }

    /// SIGKILL, as a crash would.
    pub fn kill9(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// SIGTERM and wait (with a watchdog) for a clean exit; returns the exit code.
    pub fn terminate(&mut self) -> Option<i32> {
        // SAFETY: kill(2) on our own child with a valid signal.
        unsafe { libc::kill(self.pid(), libc::SIGTERM) };
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(5) {
            if let Ok(Some(s)) = self.child.try_wait() {
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        self.kill9();
        None
    }

    pub fn is_running(&mut self) -> bool {
        matches!(self.child.try_wait(), Ok(None))
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if self.is_running() {
            self.kill9();
        }
    }
}

/// A slip model trained on fixed synthetic examples (f_slip ≈ 8 N, τ_slip ≈ 0.12 N·m with a
/// gentle variation along x), written to `dir`.
pub fn write_model(dir: &Path) -> (PathBuf, SlipModel) {
    let mut ex = Vec::new();
    for i in 0..14 {
        let x = 0.02 + 0.26 * i as f64 / 13.0;
        ex.push(TrainingExample {
            action: TrainingAction::Slide,
            features: vec![x],
            value: 8.0 + 1.0 * (8.0 * x).sin(),
        });
    }
    for i in 0..10 {
        let x = 0.03 + 0.24 * i as f64 / 9.0;
        ex.push(TrainingExample {
            action: TrainingAction::Push,
            features: vec![x],
            value: 0.12 + 0.02 * (6.0 * x).cos(),
        });
    }
    let model = SlipModel::train(vec![Feature::HandX], &ex, &FitOptions::default()).expect("model");
    let path = dir.join("model.toml");
    model.save(&path).expect("write model");
    // What glanced will load: the file, not the in-memory model.
    let loaded = SlipModel::load(&path).expect("reload model");
    (path, loaded)
}

/// Retries `f` until it returns `Some` or `timeout` passes.
pub fn wait_for<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if let Some(v) = f() {
            return Some(v);
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    None
}

/// The first fresh slip state on `slip` within 20 s.
pub fn fresh_slip(
    slip: &mut glance_client::Subscription<glance_ipc::SlipState>,
) -> Option<glance_ipc::SlipState> {
    wait_for(Duration::from_secs(20), || {
        slip.next(Duration::from_millis(50))
            .unwrap()
            .filter(|s| s.status.is_fresh())
    })
}

/// No process with `prefix` in its command line is left, and no iceoryx2 service of it.
pub fn assert_nothing_left(prefix: &str) {
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        if let Ok(cmd) = std::fs::read(entry.path().join("cmdline")) {
            let cmd = String::from_utf8_lossy(&cmd).replace('\0', " ");
            assert!(!cmd.contains(prefix), "left running: {cmd}");
        }
    }
    assert_eq!(
        glance_client::cli::demo::services_with_prefix(prefix).unwrap(),
        Vec::<String>::new()
    );
}
