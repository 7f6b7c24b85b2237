//! CSV export and import of a grasp dataset (schema in the `grasp` module documentation and
//! `docs/gate/dataset.md`).
//!
//! One header line, then one line per grasp, comma-separated, no quoting: the 77 feature
//! columns of [`GraspFeatures::names`], then `n_pads, n_cells, object, hypothesis`, the final
//! labels `hand_over, pouring, dish_washing` (0/1), the geometric parts `geom_hand_over,
//! geom_pouring, geom_dish_washing`, the stability parts `stable_tr, stable_r90,
//! stable_r180` (0/1) and `margin_tr, margin_r90, margin_r180`. Numbers are written with
//! Rust's shortest round-trip formatting, so export then import is exact.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::dataset::GraspRecord;
use super::features::{FEATURE_COUNT, GraspFeatures};

/// Column names after the features.
const TAIL: [&str; 16] = [
    "n_pads",
    "n_cells",
    "object",
    "hypothesis",
    "hand_over",
    "pouring",
    "dish_washing",
    "geom_hand_over",
    "geom_pouring",
    "geom_dish_washing",
    "stable_tr",
    "stable_r90",
    "stable_r180",
    "margin_tr",
    "margin_r90",
    "margin_r180",
];

/// Why a dataset CSV cannot be written or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CsvError {
    /// Reading or writing the file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The header is not the documented schema.
    #[error("{path}: header does not match the grasp-dataset schema: {detail}")]
    Header {
        /// The file.
        path: PathBuf,
        /// The first difference.
        detail: String,
    },
    /// A data row is malformed.
    #[error("{path}: row {row}: {detail}")]
    Row {
        /// The file.
        path: PathBuf,
        /// Line number (1-based; the header is line 1).
        row: usize,
        /// What is wrong.
        detail: String,
    },
    /// An object name cannot be written without quoting.
    #[error("object name {0:?} contains a comma, quote or line break")]
    Name(String),
}

/// All column names, in order.
pub fn columns() -> Vec<String> {
    let mut c = GraspFeatures::names();
    c.extend(TAIL.iter().map(|s| (*s).to_owned()));
    c
}

/// The dataset as CSV text.
pub fn to_csv(records: &[GraspRecord]) -> Result<String, CsvError> {
    let mut s = columns().join(",");
    s.push('\n');
    let b = |v: bool| if v { "1" } else { "0" };
    for r in records {
        if r.object.contains([',', '"', '\n', '\r']) {
            return Err(CsvError::Name(r.object.clone()));
        }
        for v in r.features.values() {
            let _ = write!(s, "{v},");
        }
        let _ = write!(
            s,
            "{},{},{},{}",
            r.features.n_pads, r.features.n_cells, r.object, r.hypothesis
        );
        for flags in [r.label, r.geometric, r.stable] {
            for f in flags {
                let _ = write!(s, ",{}", b(f));
            }
        }
        for m in r.margin {
            let _ = write!(s, ",{m}");
        }
        s.push('\n');
    }
    Ok(s)
}

/// Write the dataset to `path`.
pub fn write_csv(path: &Path, records: &[GraspRecord]) -> Result<(), CsvError> {
    let text = to_csv(records)?;
    std::fs::write(path, text).map_err(|source| CsvError::Io {
        path: path.to_owned(),
        source,
    })
}

/// Read a dataset from `path`.
pub fn read_csv(path: &Path) -> Result<Vec<GraspRecord>, CsvError> {
    let text = std::fs::read_to_string(path).map_err(|source| CsvError::Io {
        path: path.to_owned(),
        source,
    })?;
    parse_csv(&text, path)
}

/// Parse CSV text; `path` only names the source in errors.
pub fn parse_csv(text: &str, path: &Path) -> Result<Vec<GraspRecord>, CsvError> {
    let mut lines = text.lines().enumerate();
    let expected = columns();
    let header = lines.next().map(|(_, l)| l).unwrap_or("");
    let got: Vec<&str> = header.split(',').map(str::trim).collect();
    if got.len() != expected.len() || got.iter().zip(&expected).any(|(g, e)| g != e) {
        let detail = match got.iter().zip(&expected).position(|(g, e)| g != e) {
            Some(i) => format!(
                "column {} is {:?}, expected {:?}",
                i + 1,
                got[i],
                expected[i]
            ),
            None => format!("{} columns, expected {}", got.len(), expected.len()),
        };
        return Err(CsvError::Header {
            path: path.to_owned(),
            detail,
        });
    }
    let mut out = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        out.push(parse_row(line, &expected).map_err(|detail| CsvError::Row {
            path: path.to_owned(),
            row: i + 1,
            detail,
        })?);
    }
    Ok(out)
}

fn parse_row(line: &str, names: &[String]) -> Result<GraspRecord, String> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    if fields.len() != names.len() {
        return Err(format!("{} fields, expected {}", fields.len(), names.len()));
    }
    let num = |j: usize| -> Result<f64, String> {
        let v: f64 = fields[j]
            .parse()
            .map_err(|_| format!("column {}: {:?} is not a number", names[j], fields[j]))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("column {}: {v} is not finite", names[j]))
        }
    };
    let int = |j: usize| -> Result<u64, String> {
        fields[j]
            .parse()
            .map_err(|_| format!("column {}: {:?} is not a count", names[j], fields[j]))
    };
    let flag = |j: usize| -> Result<bool, String> {
        match fields[j] {
            "0" => Ok(false),
            "1" => Ok(true),
            f => Err(format!("column {}: {f:?} is not 0 or 1", names[j])),
        }
    };
    let mut values = [0.0; FEATURE_COUNT];
    for (j, v) in values.iter_mut().enumerate() {
        *v = num(j)?;
    }
    let t = FEATURE_COUNT;
    let flags =
        |o: usize| -> Result<[bool; 3], String> { Ok([flag(o)?, flag(o + 1)?, flag(o + 2)?]) };
    let object = fields[t + 2];
    if object.is_empty() {
        return Err("column object: empty".to_owned());
    }
    Ok(GraspRecord {
        features: GraspFeatures::from_values(&values, int(t)? as usize, int(t + 1)? as usize),
        object: object.to_owned(),
        hypothesis: int(t + 3)?,
        label: flags(t + 4)?,
        geometric: flags(t + 7)?,
        stable: flags(t + 10)?,
        margin: [num(t + 13)?, num(t + 14)?, num(t + 15)?],
    })
}
