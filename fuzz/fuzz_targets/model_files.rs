//! Model files. First byte: 0 → slip model (`SlipModel::from_toml`), then a monitor and a
//! boundary from it; 1 → gate model (`GateModel::load`), then a `GateEngine` and p(success)
//! of every task at both stages; 2 → BIF network (`parse_bif`; an error's line lies inside
//! the text), then a junction tree and a posterior; 3 → touch reference library
//! (`ReferenceLibrary::load`); 4 → table model (`TableModel::load`), then evidence parsed from
//! the file's own first line and a posterior; 5 → PLY (`read_ply`, an error's line lies
//! inside the text). The readers that only take a path read one scratch file per process.
//! Nothing may panic.
#![no_main]

use std::path::Path;

use glance::slip::{SensorMount, SlipModel, SlipMonitor};
use glance::task::bn::{BnError, JunctionTree, parse_bif};
use glance::task::features::Task;
use glance::task::gate::{GateEngine, GateModel};
use glance::task::table_model::TableModel;
use glance::touch::export::read_ply;
use glance::touch::references::ReferenceLibrary;
use glance_fuzz::{scratch_file, split_selector};
use libfuzzer_sys::fuzz_target;

/// Lines of `text` as an editor counts them (a final line without a newline counts too).
fn line_count(text: &str) -> usize {
    text.matches('\n').count() + 1
}

/// The number after `marker` in `message`, if any.
fn number_after(message: &str, marker: &str) -> Option<usize> {
    let rest = &message[message.find(marker)? + marker.len()..];
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits.parse().ok()
}

fn slip_model(text: &str) {
    let Ok(model) = SlipModel::from_toml(text, Path::new("fuzz.toml")) else {
        return;
    };
    let d = model.features.len();
    let mut monitor = SlipMonitor::new(model, SensorMount::SIMULATED_HAND);
    let b = monitor.boundary_at(&vec![0.0; d]);
    let _ = monitor.evaluate(&[1.0, 2.0, 3.0], &[0.1, 0.2, 0.3], &b);
}

fn gate_model(bytes: &[u8]) {
    let path = scratch_file("gate-model.json", bytes);
    let Ok(model) = GateModel::load(&path) else {
        return;
    };
    let Ok(mut engine) = GateEngine::new(model) else {
        return;
    };
    let raw = [0.0; glance_ipc::GRASP_FEATURES];
    for task in Task::ALL {
        for executed in [false, true] {
            if let Ok((p, threshold)) = engine.p_success(task, executed, &raw) {
                assert!((0.0..=1.0).contains(&threshold), "threshold {threshold}");
                assert!(p.is_nan() || (-1e-9..=1.0 + 1e-9).contains(&p), "p {p}");
            }
        }
    }
}

fn bif(text: &str) {
    let net = match parse_bif(text, "fuzz.bif") {
        Ok(net) => net,
        Err(BnError::Parse { location, .. }) => {
            if let Some(line) = number_after(&location, "fuzz.bif line ") {
                let lines = line_count(text);
                assert!((1..=lines).contains(&line), "{location}: {lines} lines");
            }
            return;
        }
        Err(_) => return,
    };
    if net.is_empty() {
        return;
    }
    let Ok(mut tree) = JunctionTree::new(&net) else {
        return;
    };
    let mut out = vec![0.0; net.cardinality(0)];
    let _ = tree.posterior(&[], 0, &mut out);
}

fn references(bytes: &[u8]) {
    let path = scratch_file("references.json", bytes);
    let _ = ReferenceLibrary::load(&path);
}

fn table_model(bytes: &[u8]) {
    let path = scratch_file("table-model.json", bytes);
    let Ok(model) = TableModel::load(&path) else {
        return;
    };
    let Some(target) = model.network.variables().first().map(|v| v.name.clone()) else {
        return;
    };
    let text = String::from_utf8_lossy(bytes);
    let line = text.lines().next().unwrap_or("");
    let evidence = model.evidence(line).unwrap_or_default();
    let _ = model.posterior(&target, &evidence);
}

fn ply(bytes: &[u8]) {
    let path = scratch_file("mesh.ply", bytes);
    match read_ply(&path) {
        Ok((mesh, variances)) => {
            let n = mesh.vertices.len();
            assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < n));
            assert!(variances.is_empty() || variances.len() == n);
        }
        Err(message) => {
            if let Ok(text) = std::str::from_utf8(bytes)
                && let Some(line) = number_after(&message, "mesh.ply:")
            {
                let lines = line_count(text);
                assert!((1..=lines).contains(&line), "{message}: {lines} lines");
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((selector, rest)) = split_selector(data) else {
        return;
    };
    let text = std::str::from_utf8(rest);
    match selector % 6 {
        0 => {
            if let Ok(text) = text {
                slip_model(text);
            }
        }
        1 => gate_model(rest),
        2 => {
            if let Ok(text) = text {
                bif(text);
            }
        }
        3 => references(rest),
        4 => table_model(rest),
        _ => ply(rest),
    }
});
