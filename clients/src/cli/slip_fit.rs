//! `glance slip fit`: a GP (paper B, Eq. 6) fitted to a user's own table.
//!
//! Input CSV: a header row naming the columns, then one row per example; every value numeric;
//! lines starting with `#` are comments. The target column is `--target` (default: the last
//! column); every other column is an input feature. A prediction CSV has the same feature
//! columns (a target column, if present, is ignored).

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use glance::gp::{FitOptions, GpRegression, fit_hyperparameters};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// CSV, hyperparameters as `#` comment lines.
    Csv,
    /// One JSON document.
    Json,
}

/// Arguments of `glance slip fit`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// Training table.
    #[arg(long)]
    pub csv: PathBuf,
    /// Table of inputs to predict at (default: the training inputs).
    #[arg(long)]
    pub predict: Option<PathBuf>,
    /// Target column (default: the last column).
    #[arg(long)]
    pub target: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: Format,
    /// Restarts of the hyperparameter search.
    #[arg(long, default_value_t = 8)]
    pub restarts: usize,
    /// Seed of the random restarts.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
}

/// A numeric table read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of values.
    pub rows: Vec<Vec<f64>>,
}

/// Reads a numeric CSV table; errors name the file, the line and the column.
pub fn read_table(path: &Path) -> anyhow::Result<Table> {
    let file =
        std::fs::File::open(path).with_context(|| format!("{}: cannot open", path.display()))?;
    let mut reader = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(file);
    let columns: Vec<String> = reader
        .headers()
        .with_context(|| format!("{}: reading the header row", path.display()))?
        .iter()
        .map(str::to_string)
        .collect();
    if columns.is_empty() || columns.iter().any(String::is_empty) {
        bail!(
            "{}: line 1: the header row must name every column",
            path.display()
        );
    }
    let mut rows = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            anyhow::anyhow!("{}: line {line}: {e}", path.display())
        })?;
        let line = record.position().map(|p| p.line()).unwrap_or(0);
        let mut row = Vec::with_capacity(columns.len());
        for (field, name) in record.iter().zip(&columns) {
            let v: f64 = field.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}: line {line}, column `{name}`: {field:?} is not a number",
                    path.display()
                )
            })?;
            if !v.is_finite() {
                bail!(
                    "{}: line {line}, column `{name}`: {field:?} is not finite",
                    path.display()
                );
            }
            row.push(v);
        }
        rows.push(row);
    }
    if rows.is_empty() {
        bail!("{}: no data rows", path.display());
    }
    Ok(Table { columns, rows })
}

impl Table {
    fn column(&self, name: &str, path: &Path) -> anyhow::Result<usize> {
        self.columns
            .iter()
            .position(|c| c == name)
            .with_context(|| {
                format!(
                    "{}: no column `{name}` (columns: {})",
                    path.display(),
                    self.columns.join(", ")
                )
            })
    }
}

/// Runs `glance slip fit`.
pub fn run(args: &FitArgs) -> anyhow::Result<()> {
    let table = read_table(&args.csv)?;
    let target = match &args.target {
        Some(t) => table.column(t, &args.csv)?,
        None => table.columns.len() - 1,
    };
    if table.columns.len() < 2 {
        bail!(
            "{}: need at least one feature column besides the target",
            args.csv.display()
        );
    }
    let features: Vec<usize> = (0..table.columns.len()).filter(|&c| c != target).collect();
    let x: Vec<Vec<f64>> = table
        .rows
        .iter()
        .map(|r| features.iter().map(|&c| r[c]).collect())
        .collect();
    let y: Vec<f64> = table.rows.iter().map(|r| r[target]).collect();
    let gp = fit_hyperparameters(
        &x,
        &y,
        &FitOptions {
            restarts: args.restarts,
            seed: args.seed,
            ..FitOptions::default()
        },
    )
    .with_context(|| format!("fitting a GP to {}", args.csv.display()))?;
    let names: Vec<&str> = features
        .iter()
        .map(|&c| table.columns[c].as_str())
        .collect();
    let queries = match &args.predict {
        Some(p) => {
            let t = read_table(p)?;
            let cols = names
                .iter()
                .map(|n| t.column(n, p))
                .collect::<anyhow::Result<Vec<_>>>()?;
            t.rows
                .iter()
                .map(|r| cols.iter().map(|&c| r[c]).collect())
                .collect()
        }
        None => x.clone(),
    };
    print!(
        "{}",
        report(&gp, &names, &table.columns[target], &queries, args.format)
    );
    Ok(())
}

/// The fit and its predictions in `format`.
pub fn report(
    gp: &GpRegression,
    features: &[&str],
    target: &str,
    queries: &[Vec<f64>],
    format: Format,
) -> String {
    let k = gp.kernel();
    let preds: Vec<_> = queries.iter().map(|q| gp.predict(q)).collect();
    match format {
        Format::Json => {
            let p: Vec<_> = queries
                .iter()
                .zip(&preds)
                .map(|(q, p)| serde_json::json!({"x": q, "mean": p.mean, "std": p.std_observed(), "std_latent": p.var_latent.sqrt()}))
                .collect();
            let ls: serde_json::Map<_, _> = features
                .iter()
                .zip(&k.length_scales)
                .map(|(n, l)| (n.to_string(), serde_json::json!(l)))
                .collect();
            let doc = serde_json::json!({
                "target": target,
                "n": gp.len(),
                "kernel": "squared_exponential+noise",
                "signal_std": k.signal_std,
                "length_scales": ls,
                "noise_std": k.noise_std,
                "log_marginal_likelihood": gp.log_marginal_likelihood(),
                "predictions": p,
            });
            serde_json::to_string_pretty(&doc).expect("json") + "\n"
        }
        Format::Csv => {
            let mut s = format!(
                "# GP fit of `{target}` on {} rows: squared exponential + noise (paper B, Eq. 6)\n",
                gp.len()
            );
            s += &format!("# signal_std = {}\n", k.signal_std);
            for (n, l) in features.iter().zip(&k.length_scales) {
                s += &format!("# length_scale[{n}] = {l}\n");
            }
            s += &format!(
                "# noise_std = {}\n# log_marginal_likelihood = {}\n",
                k.noise_std,
                gp.log_marginal_likelihood()
            );
            s += &format!("{},mean,std\n", features.join(","));
            for (q, p) in queries.iter().zip(&preds) {
                let xs: Vec<String> = q.iter().map(|v| v.to_string()).collect();
                s += &format!("{},{},{}\n", xs.join(","), p.mean, p.std_observed());
            }
            s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn bad_tables_name_the_file_line_and_column() {
        let d = tempfile::tempdir().unwrap();
        let p = write(d.path(), "t.csv", "x,y\n0.1,2\n0.2,abc\n");
        let e = read_table(&p).unwrap_err().to_string();
        assert!(
            e.contains("t.csv") && e.contains("line 3") && e.contains("`y`"),
            "{e}"
        );
        let p = write(d.path(), "r.csv", "x,y\n0.1,2\n0.2\n");
        let e = read_table(&p).unwrap_err().to_string();
        assert!(e.contains("r.csv") && e.contains("line 3"), "{e}");
        let p = write(d.path(), "n.csv", "x,y\n0.1,NaN\n");
        let e = read_table(&p).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("not finite"), "{e}");
        let p = write(d.path(), "e.csv", "x,y\n");
        assert!(
            read_table(&p)
                .unwrap_err()
                .to_string()
                .contains("no data rows")
        );
    }

    #[test]
    fn comments_and_whitespace_are_accepted() {
        let d = tempfile::tempdir().unwrap();
        let p = write(d.path(), "ok.csv", "# my data\nx , y\n0.1, 2\n0.2 ,3\n");
        let t = read_table(&p).unwrap();
        assert_eq!(t.columns, vec!["x", "y"]);
        assert_eq!(t.rows, vec![vec![0.1, 2.0], vec![0.2, 3.0]]);
    }
}
