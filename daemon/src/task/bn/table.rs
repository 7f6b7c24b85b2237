//! CSV input for users' own data: a header row of column names, then one record per row.
//! Cells are kept as trimmed text and converted on demand, to categorical
//! ([`Table::discrete`]) or numeric ([`Table::numeric`]) columns. Errors name the file,
//! the row (numbered as in the file, the header being row 1) and the column.

use std::cmp::Ordering;
use std::path::Path;

use crate::task::bn::{BnError, DiscreteData, Variable};

/// A CSV file held as text cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    source: String,
    names: Vec<String>,
    /// `(row number in the file, cells)`.
    rows: Vec<(usize, Vec<String>)>,
}

fn parse_error(location: String, message: String) -> BnError {
    BnError::Parse { location, message }
}

impl Table {
    /// Read a CSV file (see [`Table::parse`]).
    pub fn read(path: &Path) -> Result<Self, BnError> {
        let source = path.display().to_string();
        let file = std::fs::File::open(path)
            .map_err(|e| parse_error(source.clone(), format!("cannot open: {e}")))?;
        Self::from_reader(file, &source)
    }

    /// Parse CSV text; `source` names it in errors.
    pub fn parse(text: &str, source: &str) -> Result<Self, BnError> {
        Self::from_reader(text.as_bytes(), source)
    }

    /// Parse CSV from any reader. Ragged rows (a field count other than the header's), an
    /// empty input, empty or duplicate column names are errors.
    pub fn from_reader<R: std::io::Read>(mut reader: R, source: &str) -> Result<Self, BnError> {
        let mut bytes = Vec::new();
        reader
            .read_to_end(&mut bytes)
            .map_err(|e| parse_error(source.to_string(), format!("cannot read: {e}")))?;
        // The csv crate's line counter does not count blank lines, so rows are numbered from
        // the byte offset of each record instead (after the blank lines it skipped): 1 +
        // the newlines before it.
        let newlines: Vec<usize> = bytes
            .iter()
            .enumerate()
            .filter(|(_, b)| **b == b'\n')
            .map(|(i, _)| i)
            .collect();
        let line_at = |pos: Option<&csv::Position>, fallback: usize| {
            pos.map_or(fallback, |p| {
                let mut at = usize::try_from(p.byte())
                    .unwrap_or(usize::MAX)
                    .min(bytes.len());
                while at < bytes.len() && (bytes[at] == b'\n' || bytes[at] == b'\r') {
                    at += 1;
                }
                1 + newlines.partition_point(|&i| i < at)
            })
        };
        // `flexible` so that a ragged row reaches us and gets a message with its row number.
        let mut csv = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(bytes.as_slice());
        let mut names: Option<Vec<String>> = None;
        let mut rows = Vec::new();
        for (k, record) in csv.records().enumerate() {
            let record = record.map_err(|e| {
                let row = line_at(e.position(), k + 1);
                parse_error(format!("{source} row {row}"), e.to_string())
            })?;
            let row = line_at(record.position(), k + 1);
            let cells: Vec<String> = record.iter().map(str::to_string).collect();
            match &names {
                None => {
                    check_header(&cells, source, row)?;
                    names = Some(cells);
                }
                Some(header) => {
                    if cells.len() != header.len() {
                        return Err(parse_error(
                            format!("{source} row {row}"),
                            format!("expected {} fields, found {}", header.len(), cells.len()),
                        ));
                    }
                    rows.push((row, cells));
                }
            }
        }
        let names =
            names.ok_or_else(|| BnError::Empty(format!("{source} is empty (no header row)")))?;
        Ok(Self {
            source: source.to_string(),
            names,
            rows,
        })
    }

    /// Column names, in file order.
    pub fn column_names(&self) -> &[String] {
        &self.names
    }

    /// Number of data rows (the header not counted).
    pub fn rows(&self) -> usize {
        self.rows.len()
    }

    /// Cell text of data row `row` (0-based) and column `col`, if both exist.
    pub fn cell(&self, row: usize, col: usize) -> Option<&str> {
        self.rows
            .get(row)
            .and_then(|(_, cells)| cells.get(col))
            .map(String::as_str)
    }

    /// Index of the column called `name`; the error lists the available names.
    pub fn index_of(&self, name: &str) -> Result<usize, BnError> {
        self.names.iter().position(|n| n == name).ok_or_else(|| {
            parse_error(
                self.source.clone(),
                format!("no column '{name}' (columns: {})", self.names.join(", ")),
            )
        })
    }

    fn check_column(&self, col: usize) -> Result<(), BnError> {
        if col < self.names.len() {
            Ok(())
        } else {
            Err(parse_error(
                self.source.clone(),
                format!(
                    "column index {col} out of range ({} columns: {})",
                    self.names.len(),
                    self.names.join(", ")
                ),
            ))
        }
    }

    fn location(&self, file_row: usize, col: usize) -> String {
        format!(
            "{} row {file_row}, column '{}'",
            self.source, self.names[col]
        )
    }

    /// The given columns as categorical variables, in that order. Each distinct cell text
    /// is a state; states are sorted numerically when every cell of the column parses as a
    /// finite number (ties between spellings like `1` and `1.0` by text), otherwise
    /// lexicographically. Empty cells (missing values) are errors.
    pub fn discrete(&self, columns: &[usize]) -> Result<DiscreteData, BnError> {
        if self.rows.is_empty() {
            return Err(BnError::Empty(format!("{} has no data rows", self.source)));
        }
        let mut variables = Vec::with_capacity(columns.len());
        let mut data = Vec::with_capacity(columns.len());
        for (k, &col) in columns.iter().enumerate() {
            self.check_column(col)?;
            if columns[..k].contains(&col) {
                return Err(BnError::Duplicate(format!(
                    "column '{}' requested twice",
                    self.names[col]
                )));
            }
            let mut states: Vec<&str> = Vec::new();
            for (file_row, cells) in &self.rows {
                if cells[col].is_empty() {
                    return Err(parse_error(
                        self.location(*file_row, col),
                        "empty cell (missing values are not supported)".into(),
                    ));
                }
                states.push(&cells[col]);
            }
            states.sort_unstable();
            states.dedup();
            let numbers: Option<Vec<f64>> = states.iter().map(|s| finite(s)).collect();
            if let Some(values) = numbers {
                let mut order: Vec<usize> = (0..states.len()).collect();
                order.sort_by(|&a, &b| {
                    values[a]
                        .partial_cmp(&values[b])
                        .unwrap_or(Ordering::Equal)
                        .then(states[a].cmp(states[b]))
                });
                states = order.into_iter().map(|k| states[k]).collect();
            }
            let column = self
                .rows
                .iter()
                .map(|(_, cells)| {
                    states
                        .iter()
                        .position(|s| *s == cells[col])
                        .expect("every cell's text is one of the collected states")
                        as u32
                })
                .collect();
            variables.push(Variable::new(self.names[col].clone(), &states));
            data.push(column);
        }
        DiscreteData::new(variables, data)
    }

    /// Column `col` as finite numbers; the error names the row and column of the first
    /// cell that is not a number, NaN or infinite.
    pub fn numeric(&self, col: usize) -> Result<Vec<f64>, BnError> {
        self.check_column(col)?;
        self.rows
            .iter()
            .map(|(file_row, cells)| {
                let text = &cells[col];
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    Ok(_) => Err(parse_error(
                        self.location(*file_row, col),
                        format!("'{text}' is not a finite number"),
                    )),
                    Err(_) => Err(parse_error(
                        self.location(*file_row, col),
                        format!("'{text}' is not a number"),
                    )),
                }
            })
            .collect()
    }
}

/// The value of a cell when it is a finite number.
fn finite(text: &str) -> Option<f64> {
    text.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn check_header(names: &[String], source: &str, row: usize) -> Result<(), BnError> {
    for (k, name) in names.iter().enumerate() {
        if name.is_empty() {
            return Err(parse_error(
                format!("{source} row {row}"),
                format!("column {} has an empty name", k + 1),
            ));
        }
        if let Some(first) = names[..k].iter().position(|n| n == name) {
            return Err(parse_error(
                format!("{source} row {row}"),
                format!(
                    "duplicate column name '{name}' (columns {} and {})",
                    first + 1,
                    k + 1
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
