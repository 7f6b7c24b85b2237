//! Child processes of `glance demo`: found next to the running executable, stopped with
//! SIGTERM (then SIGKILL) when dropped, so an error or Ctrl-C leaves nothing running.

use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use anyhow::Context;

/// Path of a sibling executable (`glanced`, `glance-sim`) of the running binary.
pub fn sibling(name: &str) -> anyhow::Result<PathBuf> {
    let me = std::env::current_exe().context("locating the glance executable")?;
    let dir = me.parent().context("glance executable has no folder")?;
    let candidates = [dir.join(name), dir.join("..").join(name)];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .with_context(|| {
            format!(
                "{name} not found next to {} (build the whole workspace: cargo build --release)",
                me.display()
            )
        })
}

/// A child process stopped on drop.
pub struct ChildGuard {
    name: String,
    child: Option<Child>,
}

impl ChildGuard {
    /// Spawns `program` with `args`; stdout piped when `capture_stdout`.
    pub fn spawn(
        name: &str,
        program: &PathBuf,
        args: &[String],
        capture_stdout: bool,
    ) -> anyhow::Result<Self> {
        Self::spawn_logging(name, program, args, capture_stdout, "warn")
    }

    /// [`ChildGuard::spawn`] with the child's log level `log` (unless `RUST_LOG` is set).
    pub fn spawn_logging(
        name: &str,
        program: &PathBuf,
        args: &[String],
        capture_stdout: bool,
        log: &str,
    ) -> anyhow::Result<Self> {
        let mut cmd = Command::new(program);
        cmd.args(args).stdin(Stdio::null()).stderr(Stdio::inherit());
        // Children log at `log` only, unless the user asked for more: their info lines would
        // bury the parent's progress.
        if std::env::var_os("RUST_LOG").is_none() {
            cmd.env("RUST_LOG", log);
        }
        cmd.stdout(if capture_stdout {
            Stdio::piped()
        } else {
            Stdio::null()
        });
        let child = cmd
            .spawn()
            .with_context(|| format!("starting {}", program.display()))?;
        Ok(Self {
            name: name.into(),
            child: Some(child),
        })
    }

    /// The child, for its pipes.
    pub fn child_mut(&mut self) -> &mut Child {
        self.child.as_mut().expect("child present until stopped")
    }

    /// Whether the child has exited.
    pub fn has_exited(&mut self) -> bool {
        self.child
            .as_mut()
            .is_none_or(|c| c.try_wait().ok().flatten().is_some())
    }

    /// The child's process id (`None` once stopped).
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// SIGKILL, as a crash would, and reap it.
    pub fn kill9(&mut self) {
        if let Some(mut c) = self.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }

    /// SIGTERM, then wait up to `grace`, then SIGKILL. Returns the exit status code if any.
    pub fn stop(&mut self, grace: Duration) -> Option<i32> {
        let mut child = self.child.take()?;
        if let Ok(Some(status)) = child.try_wait() {
            return status.code();
        }
        // SAFETY: kill(2) with a pid we own and a valid signal number.
        unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
        let start = Instant::now();
        while start.elapsed() < grace {
            if let Ok(Some(status)) = child.try_wait() {
                return status.code();
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        tracing::warn!(process = %self.name, "did not stop on SIGTERM, killing");
        let _ = child.kill();
        child.wait().ok().and_then(|s| s.code())
    }
}

impl Drop for ChildGuard {
    fn drop(&mut self) {
        self.stop(Duration::from_secs(2));
    }
}
