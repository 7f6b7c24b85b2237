//! Checking a configuration file: every problem, each with its line, column and key.
//!
//! The `toml` crate parses with recovery ([`DeTable::parse_recoverable`]), so every syntax
//! error is reported and the rest of the file is still checked. Each section is then
//! deserialized on its own; when serde rejects a key (unknown, wrong type, bad variant), the
//! key named by the error's span is reported, removed, and the section deserialized again, so
//! one bad key does not hide the next. Last, every validation rule runs on the typed values
//! and each complaint is placed at its key's value in the file.

use std::ops::Range;
use std::path::Path;

use serde::de::DeserializeOwned;
use toml::Spanned;
use toml::de::{DeTable, DeValue, ValueDeserializer};

use super::{GlanceConfig, Process, Section};

/// One problem in a configuration file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Diagnostic {
    /// Line, from 1.
    pub line: usize,
    /// Column, from 1, in characters.
    pub column: usize,
    /// Byte offset in the file (orders the diagnostics).
    pub offset: usize,
    /// Dotted key path (`slip.sensor.force_limit`), the section for a whole-section problem,
    /// or `-` for a syntax error outside any key.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

impl Diagnostic {
    /// The compiler-style line `FILE:LINE:COL: key: message`.
    pub fn display(&self, file: &Path) -> String {
        format!(
            "{}:{}:{}: {}: {}",
            file.display(),
            self.line,
            self.column,
            self.key,
            self.message
        )
    }
}

/// The outcome of [`check`]: the configuration (defaults where a key was rejected) and every
/// problem found, in file order.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The typed configuration, relative paths resolved.
    pub config: GlanceConfig,
    /// Every problem, in file order; empty when the file is valid.
    pub diagnostics: Vec<Diagnostic>,
}

/// One key or table of the parsed file, flattened, with where it is.
struct Entry {
    path: Vec<String>,
    key: Range<usize>,
    value: Range<usize>,
    /// A table's value span is its header, or after a syntax error whatever the parser
    /// recovered: only its key span locates it.
    table: bool,
}

fn contains(r: &Range<usize>, offset: usize) -> bool {
    r.contains(&offset) || (r.is_empty() && r.start == offset)
}

fn flatten(table: &DeTable<'_>, prefix: &[String], out: &mut Vec<Entry>) {
    for (k, v) in table.iter() {
        let mut path = prefix.to_vec();
        path.push(k.get_ref().to_string());
        out.push(Entry {
            path: path.clone(),
            key: k.span(),
            value: v.span(),
            table: v.get_ref().is_table(),
        });
        if let DeValue::Table(t) = v.get_ref() {
            flatten(t, &path, out);
        }
    }
}

/// Line and column (both from 1, the column in characters) of byte `offset`.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or(text);
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (
        before.matches('\n').count() + 1,
        before[line_start..].chars().count() + 1,
    )
}

/// Collects diagnostics against one text.
struct Report<'a> {
    text: &'a str,
    entries: Vec<Entry>,
    out: Vec<Diagnostic>,
}

impl Report<'_> {
    fn push(&mut self, offset: usize, key: String, message: impl Into<String>) {
        let (line, column) = line_col(self.text, offset);
        self.out.push(Diagnostic {
            line,
            column,
            offset,
            key,
            message: message.into(),
        });
    }

    /// The key a syntax error at `offset` belongs to: the deepest key or value containing it,
    /// else the last key or table header before it on its line.
    fn key_at(&self, offset: usize) -> String {
        let exact = self
            .entries
            .iter()
            .filter(|e| contains(&e.key, offset) || (!e.table && contains(&e.value, offset)))
            .max_by_key(|e| e.path.len());
        let line = line_col(self.text, offset).0;
        let same_line = || {
            self.entries
                .iter()
                .filter(|e| e.key.start <= offset && line_col(self.text, e.key.start).0 == line)
                .max_by_key(|e| (e.key.start, e.path.len()))
        };
        exact
            .or_else(same_line)
            .map_or_else(|| "-".to_string(), |e| e.path.join("."))
    }

    /// Where the value of `key` (dotted) is, or its deepest ancestor present in the file, or
    /// the start of the file.
    fn offset_of(&self, key: &str) -> usize {
        let want: Vec<&str> = key.split('.').collect();
        self.entries
            .iter()
            .filter(|e| e.path.len() <= want.len() && e.path.iter().zip(&want).all(|(a, b)| a == b))
            .max_by_key(|e| e.path.len())
            .map_or(0, |e| {
                // An empty value span is one the parser could not read: use the key.
                if e.table || e.value.is_empty() {
                    e.key.start
                } else {
                    e.value.start
                }
            })
    }
}

/// Removes the key of `table` (at any depth) whose key or value contains `offset`; returns its
/// path below `table` and where the key starts.
fn remove_key_at(table: &mut DeTable<'_>, offset: usize) -> Option<(Vec<String>, usize)> {
    // Nested tables first: a table defined by a `[header]` spans only its header, so its keys
    // lie outside its span.
    let mut found = None;
    for (k, v) in table.iter_mut() {
        if let DeValue::Table(t) = v.get_mut()
            && let Some((mut below, at)) = remove_key_at(t, offset)
        {
            below.insert(0, k.get_ref().to_string());
            found = Some((below, at));
            break;
        }
    }
    if found.is_some() {
        return found;
    }
    let (name, at) = table
        .iter()
        .find(|(k, v)| contains(&k.span(), offset) || contains(&v.span(), offset))
        .map(|(k, _)| (k.get_ref().to_string(), k.span().start))?;
    table.remove(name.as_str());
    Some((vec![name], at))
}

/// Deserializes one section, reporting and removing each key serde rejects until the rest
/// deserializes; a problem that names no key gives the section's defaults.
fn section<T: DeserializeOwned + Default>(
    value: &Spanned<DeValue<'_>>,
    name: &str,
    report: &mut Report<'_>,
) -> T {
    let mut value = value.clone();
    loop {
        let err = match T::deserialize(ValueDeserializer::from(value.clone())) {
            Ok(t) => return t,
            Err(e) => e,
        };
        let span = err.span();
        let removed = match (value.get_mut(), &span) {
            (DeValue::Table(t), Some(s)) => remove_key_at(t, s.start),
            _ => None,
        };
        match (removed, span) {
            // A value the parser could not read has an empty span: point at its key.
            (Some((path, key_at)), span) => report.push(
                span.filter(|s| !s.is_empty()).map_or(key_at, |s| s.start),
                format!("{name}.{}", path.join(".")),
                err.message(),
            ),
            (None, span) => {
                let at = span.map_or(value.span().start, |s| s.start);
                report.push(at, name.to_string(), err.message());
                return T::default();
            }
        }
    }
}

/// Checks config `text` for `process`: syntax, unknown sections and keys and wrong types in
/// every section, and the values of `process`'s sections. Relative paths are resolved against
/// `base` (the file's folder) before paths are checked for existence.
pub fn check(text: &str, base: &Path, process: Process) -> Checked {
    let (root, syntax) = DeTable::parse_recoverable(text);
    let mut entries = Vec::new();
    flatten(root.get_ref(), &[], &mut entries);
    let mut report = Report {
        text,
        entries,
        out: Vec::new(),
    };
    let mut bad_lines = std::collections::HashSet::new();
    for e in &syntax {
        let offset = e.span().map_or(0, |s| s.start);
        // Further syntax errors on a line are the parser's recovery tripping over the first.
        if bad_lines.insert(line_col(text, offset).0) {
            let key = report.key_at(offset);
            report.push(offset, key, e.message());
        }
    }
    let syntax_count = report.out.len();

    let mut config = GlanceConfig::default();
    let expected = Section::ALL.map(|s| format!("`{}`", s.name())).join(", ");
    for (k, v) in root.get_ref().iter() {
        let name = k.get_ref().as_ref();
        let Some(which) = Section::from_name(name) else {
            let message = if v.get_ref().is_table() {
                format!("unknown section `[{name}]`, expected one of {expected}")
            } else {
                format!(
                    "unknown top-level key `{name}`: every key belongs in a section, one of \
                     {expected}"
                )
            };
            report.push(k.span().start, name.to_string(), message);
            continue;
        };
        if !v.get_ref().is_table() {
            report.push(
                v.span().start,
                name.to_string(),
                format!(
                    "must be a table (`[{name}]`), found {}",
                    v.get_ref().type_str()
                ),
            );
            continue;
        }
        match which {
            Section::Ipc => config.ipc = section(v, name, &mut report),
            Section::Slip => config.slip = section(v, name, &mut report),
            Section::Rt => config.rt = section(v, name, &mut report),
            Section::Pose => config.pose = section(v, name, &mut report),
            Section::Camera => config.camera = section(v, name, &mut report),
            Section::Sim => config.sim = section(v, name, &mut report),
            Section::Touch => config.touch = section(v, name, &mut report),
            Section::Gate => config.gate = section(v, name, &mut report),
        }
    }

    config.resolve_paths(base);
    for issue in config.issues(process.sections()) {
        let offset = report.offset_of(&issue.key);
        report.push(offset, issue.key, issue.message);
    }

    // On a line with a syntax error the recovered values are guesses: report only the syntax
    // error there.
    let mut diagnostics = report.out;
    if !bad_lines.is_empty() {
        let mut i = 0;
        diagnostics.retain(|d| {
            i += 1;
            i <= syntax_count || !bad_lines.contains(&d.line)
        });
    }
    diagnostics.sort_by_key(|d| d.offset);
    Checked {
        config,
        diagnostics,
    }
}
