use glance_ipc::RtGrant;

/// Real-time set-up a loop asks for; each part is tried and may be refused.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RtRequest {
    /// `SCHED_FIFO` priority (1–99), or none for the default scheduler.
    pub priority: Option<i32>,
    /// CPU to pin the loop thread to.
    pub cpu: Option<usize>,
    /// Lock all current and future memory (`mlockall`) against page faults.
    pub lock_memory: bool,
}

impl Default for RtRequest {
    fn default() -> Self {
        Self {
            priority: Some(80),
            cpu: None,
            lock_memory: true,
        }
    }
}

/// What [`apply_rt`] obtained.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RtOutcome {
    /// Granted parts.
    pub grant: RtGrant,
    /// CPU pinned to, or -1.
    pub cpu: i32,
    /// One human-readable line per part: granted or why not.
    pub notes: Vec<String>,
}

impl RtOutcome {
    /// A one-line summary for the log.
    pub fn summary(&self) -> String {
        self.notes.join("; ")
    }
}

fn errno_text() -> String {
    std::io::Error::last_os_error().to_string()
}

/// Applies `request` to the calling thread. Never fails: each refusal is noted instead, so the
/// loop runs (less deterministically) on machines without real-time permissions.
pub fn apply_rt(request: &RtRequest) -> RtOutcome {
    let mut grant = 0;
    let mut notes = Vec::new();
    let mut cpu = -1;
    if request.lock_memory {
        // SAFETY: mlockall has no memory-safety preconditions.
        let rc = unsafe { libc::mlockall(libc::MCL_CURRENT | libc::MCL_FUTURE) };
        if rc == 0 {
            grant |= RtGrant::LOCKED_MEMORY;
            notes.push("memory locked".into());
        } else {
            notes.push(format!("memory not locked ({})", errno_text()));
        }
    }
    if let Some(c) = request.cpu {
        // SAFETY: `set` is a properly initialised cpu_set_t and its size is passed.
        let rc = unsafe {
            let mut set: libc::cpu_set_t = std::mem::zeroed();
            libc::CPU_SET(c, &mut set);
            libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
        };
        if rc == 0 {
            grant |= RtGrant::PINNED;
            cpu = c as i32;
            notes.push(format!("pinned to CPU {c}"));
        } else {
            notes.push(format!("not pinned to CPU {c} ({})", errno_text()));
        }
    }
    if let Some(p) = request.priority {
        let param = libc::sched_param { sched_priority: p };
        // SAFETY: `param` is a valid sched_param; pid 0 means the calling thread.
        let rc = unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) };
        if rc == 0 {
            grant |= RtGrant::FIFO;
            notes.push(format!("SCHED_FIFO priority {p}"));
        } else {
            notes.push(format!(
                "SCHED_FIFO {p} refused ({}), default scheduler",
                errno_text()
            ));
        }
    } else {
        notes.push("default scheduler (no priority requested)".into());
    }
    RtOutcome {
        grant: RtGrant(grant),
        cpu,
        notes,
    }
}
