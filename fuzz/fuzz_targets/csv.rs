//! CSV input and recorded training profiles. First byte: 0 → `Table::parse` (users' CSV
//! tables for the Bayesian-network tools), then every column as categorical and as numbers;
//! an error that names a row names one inside the text. 1 → the grasp-dataset reader
//! `glance_sim::grasp::csv::parse_csv`; a row error's line lies inside the text. 2 → the rest
//! as f64 samples of a six-axis F/T profile through the slip trainer's `load_signal` and
//! `extract_peak`. Nothing may panic.
#![no_main]

use std::path::Path;

use glance::slip::training::{TARE_SAMPLES, load_signal};
use glance::slip::{PeakOptions, SensorMount, TrainingAction, extract_peak};
use glance::task::bn::{BnError, Table};
use glance_fuzz::split_selector;
use glance_sim::grasp::csv::{CsvError, parse_csv};
use libfuzzer_sys::fuzz_target;

/// Lines of `text` as an editor counts them (a final line without a newline counts too).
fn line_count(text: &str) -> usize {
    text.matches('\n').count() + 1
}

fn table(text: &str) {
    let table = match Table::parse(text, "fuzz.csv") {
        Ok(table) => table,
        Err(BnError::Parse { location, .. }) => {
            if let Some(row) = location.strip_prefix("fuzz.csv row ") {
                let row: usize = row
                    .split(',')
                    .next()
                    .and_then(|r| r.parse().ok())
                    .unwrap_or_else(|| panic!("row number in {location:?}"));
                let lines = line_count(text);
                assert!((1..=lines).contains(&row), "{location}: {lines} lines");
            }
            return;
        }
        Err(_) => return,
    };
    let columns = table.column_names().len();
    for row in 0..table.rows() {
        for col in 0..columns {
            assert!(table.cell(row, col).is_some(), "row {row} column {col}");
        }
    }
    let all: Vec<usize> = (0..columns).collect();
    let _ = table.discrete(&all);
    for col in 0..columns {
        let _ = table.numeric(col);
    }
}

fn grasp_dataset(text: &str) {
    match parse_csv(text, Path::new("grasps.csv")) {
        Err(CsvError::Row { row, .. }) => {
            assert!((2..=line_count(text)).contains(&row), "row {row}");
        }
        Ok(records) => assert!(records.len() < line_count(text)),
        Err(_) => {}
    }
}

fn profile(action: u8, bytes: &[u8]) {
    let profile: Vec<[f64; 6]> = bytes
        .chunks_exact(48)
        .map(|s| {
            std::array::from_fn(|i| f64::from_le_bytes(s[8 * i..8 * i + 8].try_into().unwrap()))
        })
        .collect();
    let action = match action % 3 {
        0 => TrainingAction::Slide,
        1 => TrainingAction::Push,
        _ => TrainingAction::Rotate,
    };
    let signal = load_signal(&profile, action, &SensorMount::SIMULATED_HAND, TARE_SAMPLES);
    assert_eq!(signal.len(), profile.len());
    let _ = extract_peak(&signal, &PeakOptions::default());
}

fuzz_target!(|data: &[u8]| {
    let Some((selector, rest)) = split_selector(data) else {
        return;
    };
    match selector % 3 {
        0 => {
            if let Ok(text) = std::str::from_utf8(rest) {
                table(text);
            }
        }
        1 => {
            if let Ok(text) = std::str::from_utf8(rest) {
                grasp_dataset(text);
            }
        }
        _ => profile(selector / 3, rest),
    }
});
