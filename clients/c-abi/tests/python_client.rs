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
