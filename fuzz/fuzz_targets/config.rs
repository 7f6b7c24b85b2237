//! The configuration checker `glance::node::config::check` on arbitrary UTF-8, for a process
//! chosen by the first byte. Nothing may panic, and the diagnostics must be usable: each names
//! a line inside the text (1 ≤ line ≤ the text's line count) and a column from 1, at a byte
//! offset inside the text on a character boundary, whose line and column it matches; they
//! come in file order. A file that passes the full check (`glance config check`, every
//! section) passes the chosen process's check too.
#![no_main]

use std::path::Path;

use glance::node::config::{Checked, Process, check};
use glance_fuzz::{scratch_dir, split_selector};
use libfuzzer_sys::fuzz_target;

fn check_diagnostics(text: &str, checked: &Checked) {
    let lines = text.matches('\n').count() + 1;
    let mut last = 0;
    for d in &checked.diagnostics {
        let shown = d.display(Path::new("fuzz.toml"));
        assert!((1..=lines).contains(&d.line), "{shown}: {lines} lines");
        assert!(d.column >= 1, "{shown}");
        assert!(
            d.offset <= text.len(),
            "{shown}: offset {} of {}",
            d.offset,
            text.len()
        );
        assert!(
            text.is_char_boundary(d.offset),
            "{shown}: offset {} inside a character",
            d.offset
        );
        let before = &text[..d.offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        assert_eq!(d.line, before.matches('\n').count() + 1, "{shown}");
        assert_eq!(
            d.column,
            before[line_start..].chars().count() + 1,
            "{shown}"
        );
        assert!(d.offset >= last, "{shown}: not in file order");
        last = d.offset;
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((selector, rest)) = split_selector(data) else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let process = match selector % 5 {
        0 => Process::Glanced,
        1 => Process::Sim,
        2 => Process::Touchd,
        3 => Process::Gated,
        _ => Process::All,
    };
    // Relative paths resolve into an empty folder: existence checks fail, nothing is read.
    let base = scratch_dir();
    let all = check(text, base, Process::All);
    check_diagnostics(text, &all);
    if process != Process::All {
        let one = check(text, base, process);
        check_diagnostics(text, &one);
        if all.diagnostics.is_empty() {
            assert!(
                one.diagnostics.is_empty(),
                "accepted by the full check, not for {process:?}: {:?}",
                one.diagnostics
            );
        }
    }
});
