//! Helpers of the client tests: glance's binaries, a live glance (simulator and daemon) under a
//! unique prefix, child processes with watchdogs, and checks of a client's output.
#![allow(dead_code)]

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

/// How long glanced and glance-sim run. Long enough for the clients to attach and read their
/// states on a loaded machine; the processes then stop by themselves, which the tests check.
pub const GLANCE_RUN_S: u32 = 8;
/// States each client reads.
pub const STATES: usize = 400;
/// Fewest consecutive states a client must report.
pub const MIN_STATES: usize = 200;

/// `target/<profile>`, the folder above the test executable (which lies in `deps/`).
pub fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .and_then(Path::parent)
        .expect("test executable lies in target/<profile>/deps")
        .to_path_buf()
}

/// A glance binary: from `$GLANCE_BIN_DIR` if set, else next to this test's `target/<profile>`
/// (where `cargo test --workspace` builds them).
pub fn bin(name: &str) -> PathBuf {
    let (dir, hint) = match std::env::var_os("GLANCE_BIN_DIR") {
        Some(d) => (PathBuf::from(d), "the folder GLANCE_BIN_DIR names"),
        None => (
            profile_dir(),
            "build the workspace's binaries, or set GLANCE_BIN_DIR to their folder",
        ),
    };
    let p = dir.join(name);
    assert!(p.is_file(), "{name} not found in {}: {hint}", dir.display());
    p
}

/// A prefix no other test or glance instance uses.
pub fn unique_prefix(test: &str) -> String {
    format!("cabi-{test}-{}", std::process::id())
}

/// A child process killed when dropped (the watchdog of a failing test).
pub struct Proc {
    name: String,
    child: Child,
}

impl Proc {
    /// Starts `program` with `args`, stdout captured, stderr inherited.
    pub fn spawn(name: &str, program: &Path, args: &[&str]) -> Self {
        let child = Command::new(program)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .env("RUST_LOG", "warn")
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name} ({}): {e}", program.display()));
        Self {
            name: name.into(),
            child,
        }
    }

    /// Waits up to `timeout` for the process to exit; kills it and panics if it does not.
    /// Returns its exit status and everything it wrote to stdout.
    pub fn wait(mut self, timeout: Duration) -> (ExitStatus, String) {
        // Read stdout on a thread so that a chatty child never blocks on a full pipe.
        let mut stdout = self.child.stdout.take().expect("stdout is piped");
        let reader = std::thread::spawn(move || {
            let mut s = String::new();
            let _ = stdout.read_to_string(&mut s);
            s
        });
        let start = Instant::now();
        let status = loop {
            match self.child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) if start.elapsed() < timeout => {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Ok(None) => {
                    let _ = self.child.kill();
                    let _ = self.child.wait();
                    panic!("{} still running after {timeout:?}: killed", self.name);
                }
                Err(e) => panic!("waiting for {}: {e}", self.name),
            }
        };
        let out = reader.join().unwrap_or_default();
        (status, out)
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        if matches!(self.child.try_wait(), Ok(None)) {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A live glance: the simulator playing the manipulation scenario and the daemon with a slip
/// model trained by `glance slip train`, both stopping after [`GLANCE_RUN_S`] seconds.
pub struct LiveGlance {
    /// The service prefix.
    pub prefix: String,
    daemon: Proc,
    sim: Proc,
    _dir: tempfile::TempDir,
}

impl LiveGlance {
    /// Trains the model and starts glanced and glance-sim under a prefix unique to `test`.
    pub fn start(test: &str) -> Self {
        let prefix = unique_prefix(test);
        let dir = tempfile::tempdir().expect("temporary folder");
        let model = dir.path().join("slip-model.toml");
        let model_arg = model.to_str().expect("UTF-8 temporary path");
        let train = Command::new(bin("glance"))
            .args(["slip", "train", "--out", model_arg])
            .stdout(Stdio::null())
            .status()
            .expect("running glance slip train");
        assert!(train.success(), "glance slip train: {train}");
        let duration = GLANCE_RUN_S.to_string();
        let daemon = Proc::spawn(
            "glanced",
            &bin("glanced"),
            &[
                "--prefix",
                &prefix,
                "--model",
                model_arg,
                "--no-rt",
                "--duration",
                &duration,
            ],
        );
        let sim = Proc::spawn(
            "glance-sim",
            &bin("glance-sim"),
            &[
                "--prefix",
                &prefix,
                "--scenario",
                "manipulate",
                "--duration",
                &duration,
            ],
        );
        Self {
            prefix,
            daemon,
            sim,
            _dir: dir,
        }
    }

    /// Waits for glanced and glance-sim to stop by themselves and asserts a clean exit.
    pub fn expect_clean_exit(self) {
        let timeout = Duration::from_secs(u64::from(GLANCE_RUN_S) + 15);
        let (daemon, _) = self.daemon.wait(timeout);
        let (sim, _) = self.sim.wait(timeout);
        assert!(daemon.success(), "glanced: {daemon}");
        assert!(sim.success(), "glance-sim: {sim}");
    }
}

/// Checks a reader's output (`<seq> <margin> <status>` per line): at least [`MIN_STATES`]
/// lines, consecutive sequence numbers, a parsable margin and status. Returns the count.
pub fn check_states(client: &str, stdout: &str) -> usize {
    let mut last: Option<u64> = None;
    let mut n = 0;
    for (i, line) in stdout.lines().enumerate() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        let [seq, margin, status] = fields[..] else {
            panic!(
                "{client}: line {}: expected `seq margin status`, got {line:?}",
                i + 1
            );
        };
        let seq: u64 = seq
            .parse()
            .unwrap_or_else(|e| panic!("{client}: line {}: seq {seq:?}: {e}", i + 1));
        let margin: f64 = margin
            .parse()
            .unwrap_or_else(|e| panic!("{client}: line {}: margin {margin:?}: {e}", i + 1));
        let status = status
            .strip_prefix("0x")
            .and_then(|s| u32::from_str_radix(s, 16).ok())
            .unwrap_or_else(|| panic!("{client}: line {}: status {status:?}", i + 1));
        // A fresh state carries a finite margin (glance never lets a NaN look fresh).
        if status & glance_c::GLANCE_SLIP_STATUS_NOT_FRESH == 0 {
            assert!(
                margin.is_finite(),
                "{client}: line {}: fresh state with margin {margin}",
                i + 1
            );
        }
        if let Some(prev) = last {
            assert_eq!(seq, prev + 1, "{client}: line {}: sequence gap", i + 1);
        }
        last = Some(seq);
        n += 1;
    }
    assert!(
        n >= MIN_STATES,
        "{client}: {n} slip states, expected at least {MIN_STATES}"
    );
    n
}

/// `(field, offset, size)` of every field of `glance_ipc::SlipState` (header fields as
/// `header.<field>`), then `("sizeof", size, alignment)`: what a client's own definition of
/// the message must reproduce.
pub fn wire_layout() -> Vec<(String, usize, usize)> {
    use core::mem::offset_of;
    use glance_ipc::{Header, SlipState};
    let h = offset_of!(SlipState, header);
    let mut v = Vec::new();
    macro_rules! field {
        ($name:literal, $off:expr, $ty:ty) => {
            v.push(($name.to_string(), $off, size_of::<$ty>()))
        };
    }
    field!("header", h, Header);
    field!("header.seq", h + offset_of!(Header, seq), u64);
    field!("header.stamp_ns", h + offset_of!(Header, stamp_ns), u64);
    field!(
        "header.source_stamp_ns",
        h + offset_of!(Header, source_stamp_ns),
        u64
    );
    field!(
        "header.schema_version",
        h + offset_of!(Header, schema_version),
        u32
    );
    field!("header.reserved", h + offset_of!(Header, reserved), u32);
    field!("wrench_seq", offset_of!(SlipState, wrench_seq), u64);
    field!("grasp_seq", offset_of!(SlipState, grasp_seq), u64);
    field!("f_slip_mean", offset_of!(SlipState, f_slip_mean), f64);
    field!("f_slip_lower", offset_of!(SlipState, f_slip_lower), f64);
    field!("tau_slip_mean", offset_of!(SlipState, tau_slip_mean), f64);
    field!("tau_slip_lower", offset_of!(SlipState, tau_slip_lower), f64);
    field!("f_t", offset_of!(SlipState, f_t), f64);
    field!("tau_n", offset_of!(SlipState, tau_n), f64);
    field!("margin", offset_of!(SlipState, margin), f64);
    field!("mode", offset_of!(SlipState, mode), u32);
    field!(
        "status",
        offset_of!(SlipState, status),
        glance_ipc::SlipStatus
    );
    v.push((
        "sizeof".into(),
        size_of::<SlipState>(),
        align_of::<SlipState>(),
    ));
    v
}

/// Parses `<field> <offset> <size>` lines.
pub fn parse_layout(client: &str, text: &str) -> Vec<(String, usize, usize)> {
    text.lines()
        .map(|line| {
            let f: Vec<&str> = line.split_whitespace().collect();
            match f[..] {
                [name, off, size] => match (off.parse(), size.parse()) {
                    (Ok(o), Ok(s)) => (name.to_string(), o, s),
                    _ => panic!("{client}: bad layout line {line:?}"),
                },
                _ => panic!("{client}: bad layout line {line:?}"),
            }
        })
        .collect()
}
