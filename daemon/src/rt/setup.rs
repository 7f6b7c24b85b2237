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

/// Puts the calling thread on the default scheduler, free to run on any CPU, and lowers its
/// scheduling weight to `nice` (0–19; 10 gets about a tenth of the CPU of a nice-0 thread
/// when both want it): for work that must yield to the 650 Hz loops
/// when they run on the default scheduler (no real-time privileges), such as the 30 Hz pose
/// tracker or the simulator's renderer. Returns whether the kernel accepted it.
pub fn lower_thread_priority(nice: i32) -> bool {
    // A thread inherits its creator's policy and CPU affinity: spawned after the real-time
    // set-up it would run SCHED_FIFO at the 650 Hz loop's priority, pinned to its CPU, and
    // a 30 ms tracker frame would hold the loop off (equal FIFO priorities do not preempt).
    // Back to the default scheduler on every CPU; both calls only ever lower privileges.
    // SAFETY: `param` is a valid sched_param and `set` a properly initialised cpu_set_t whose
    // size is passed; pid 0 means the calling thread.
    unsafe {
        let param = libc::sched_param { sched_priority: 0 };
        libc::sched_setscheduler(0, libc::SCHED_OTHER, &param);
        let cpus = libc::sysconf(libc::_SC_NPROCESSORS_ONLN).clamp(1, libc::CPU_SETSIZE as i64);
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        for c in 0..cpus as usize {
            libc::CPU_SET(c, &mut set);
        }
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set);
    }
    // SAFETY: gettid has no preconditions; setpriority with PRIO_PROCESS and a thread id
    // changes only that thread on Linux.
    let rc = unsafe {
        let tid = libc::gettid();
        libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice.clamp(0, 19))
    };
    rc == 0
}

#[cfg(test)]
mod lowering_tests {
    use super::*;

    /// A thread that inherited SCHED_FIFO (where the machine grants it) and a single-CPU pin
    /// ends on the default scheduler at the asked nice value, free to run on every CPU.
    #[test]
    fn a_lowered_thread_leaves_the_real_time_policy_and_pin_it_inherited() {
        std::thread::spawn(|| {
            // SAFETY: valid sched_param / cpu_set_t; pid 0 is this thread.
            unsafe {
                let param = libc::sched_param { sched_priority: 10 };
                libc::sched_setscheduler(0, libc::SCHED_FIFO, &param); // may be refused
                let mut one: libc::cpu_set_t = std::mem::zeroed();
                libc::CPU_SET(0, &mut one);
                libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &one);
            }
            assert!(lower_thread_priority(10));
            // SAFETY: as above; gettid has no preconditions.
            let (policy, nice, cpus) = unsafe {
                let mut set: libc::cpu_set_t = std::mem::zeroed();
                libc::sched_getaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &mut set);
                (
                    libc::sched_getscheduler(0),
                    libc::getpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t),
                    libc::CPU_COUNT(&set),
                )
            };
            // SAFETY: sysconf has no preconditions.
            let online = unsafe { libc::sysconf(libc::_SC_NPROCESSORS_ONLN) };
            assert_eq!(policy, libc::SCHED_OTHER);
            assert_eq!(nice, 10);
            assert_eq!(cpus as i64, online, "affinity restored to every online CPU");
        })
        .join()
        .unwrap();
    }
}
