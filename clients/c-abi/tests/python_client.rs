//! The Python example (PyPI `iceoryx2` binding, no glance code) reads slip states from a live
//! glance. Runs when `$GLANCE_PYTHON` (default `python3`) can import `iceoryx2`; otherwise
//! each test prints why it is skipped and passes.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

use common::{LiveGlance, Proc, STATES, check_states, parse_layout, wire_layout};

/// The example script.
fn script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/python/slip_reader.py")
}

/// The interpreter, if it can import `iceoryx2`; prints a `skipped:` line otherwise.
fn python(test: &str) -> Option<String> {
    let python = std::env::var("GLANCE_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&python)
        .args(["-c", "import iceoryx2"])
        .output();
    match probe {
        Ok(out) if out.status.success() => Some(python),
        Ok(out) => {
            eprintln!(
                "skipped: {test}: `{python}` cannot import iceoryx2 (set GLANCE_PYTHON to a \
                 Python with `pip install iceoryx2==0.10.0`): {}",
                String::from_utf8_lossy(&out.stderr)
                    .lines()
                    .last()
                    .unwrap_or("")
            );
            None
        }
        Err(e) => {
            eprintln!("skipped: {test}: cannot run `{python}` (set GLANCE_PYTHON): {e}");
            None
        }
    }
}

#[test]
fn python_structures_have_the_wire_layout_of_slip_state() {
    let Some(python) = python("python layout") else {
        return;
    };
    let output = Command::new(&python)
        .arg(script())
        .arg("--layout")
        .output()
        .expect("running slip_reader.py --layout");
    assert!(
        output.status.success(),
        "slip_reader.py --layout: {}\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let py = parse_layout("python", &String::from_utf8_lossy(&output.stdout));
    assert_eq!(py, wire_layout());
}

#[test]
fn python_example_reads_consecutive_slip_states_from_a_live_glance() {
    let Some(python) = python("python live") else {
        return;
    };
    let glance = LiveGlance::start("py");
    let script = script();
    let script = script.to_str().expect("UTF-8 script path");
    let n = STATES.to_string();
    let reader = Proc::spawn(
        "slip_reader.py",
        Path::new(&python),
        &[script, "--prefix", &glance.prefix, "-n", &n],
    );
    let (status, stdout) = reader.wait(Duration::from_secs(60));
    let got = check_states("python", &stdout);
    assert_eq!(status.code(), Some(0), "slip_reader.py: {status}");
    assert_eq!(got, STATES, "slip_reader.py printed {got} states");
    eprintln!("slip_reader.py: {got} consecutive slip states");
    glance.expect_clean_exit();
}

#[test]
fn python_example_accepts_exactly_what_the_rust_validation_accepts() {
    use glance_ipc::{Header, SlipState, SlipStatus, Validate};
    let Some(python) = python("python validation") else {
        return;
    };
    let fresh = SlipState {
        header: Header::new(3, 10, 9),
        f_slip_mean: 8.0,
        f_slip_lower: 6.0,
        tau_slip_mean: 0.2,
        tau_slip_lower: 0.1,
        f_t: 2.0,
        tau_n: 0.01,
        margin: 0.5,
        ..SlipState::default()
    };
    let stale = SlipState {
        margin: f64::NAN,
        f_t: f64::NAN,
        tau_n: f64::NAN,
        status: SlipStatus(SlipStatus::STALE_WRENCH),
        ..fresh
    };
    let mut cases = vec![fresh, stale];
    let mut bad = |f: &dyn Fn(&mut SlipState)| {
        let mut s = fresh;
        f(&mut s);
        cases.push(s);
    };
    bad(&|s| s.f_t = f64::INFINITY);
    bad(&|s| s.tau_slip_lower = -f64::INFINITY);
    bad(&|s| s.f_slip_mean = 2e4);
    bad(&|s| s.status = SlipStatus(1 << 9));
    bad(&|s| s.mode = 5);
    bad(&|s| s.status = SlipStatus(SlipStatus::STALE_WRENCH));
    bad(&|s| s.tau_n = f64::NAN);
    bad(&|s| s.header.schema_version = 7);
    let hex: Vec<String> = cases
        .iter()
        .map(|s| {
            // SAFETY: SlipState is #[repr(C)] of integers and floats without padding (its
            // layout is the one the layout test compares); reading its bytes is sound.
            let bytes = unsafe {
                std::slice::from_raw_parts(
                    (s as *const SlipState).cast::<u8>(),
                    std::mem::size_of::<SlipState>(),
                )
            };
            bytes.iter().map(|b| format!("{b:02x}")).collect()
        })
        .collect();
    let dir = script();
    let dir = dir.parent().unwrap().to_str().unwrap();
    let program = format!(
        "import sys\nsys.path.insert(0, {dir:?})\nimport slip_reader as r\n\
         for h in sys.argv[1:]:\n    \
         s = r.SlipState.from_buffer_copy(bytes.fromhex(h))\n    \
         print('ok' if r.check(s) is None else 'rejected: ' + r.check(s))\n"
    );
    let out = Command::new(&python)
        .arg("-c")
        .arg(program)
        .args(&hex)
        .output()
        .expect("running python");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<String> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(lines.len(), cases.len(), "{lines:?}");
    for (i, (s, line)) in cases.iter().zip(&lines).enumerate() {
        assert_eq!(
            s.check().is_ok(),
            line == "ok",
            "case {i}: Rust says {:?}, Python {line}",
            s.check()
        );
    }
    assert_eq!(lines.iter().filter(|l| *l == "ok").count(), 2, "{lines:?}");
}
