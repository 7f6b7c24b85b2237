//! `glance bn`: Bayesian networks on your own data — learn a network from a CSV table,
//! query it, or sample a table from a BIF network (e.g. for benchmarks).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use glance::task::bn::{Network, Table, read_bif, sample, write_bif};
use glance::task::table_model::{ColumnCoding, TableLearnParams, TableModel};
use rand::SeedableRng;
use rand::rngs::SmallRng;

/// `glance bn …`.
#[derive(clap::Subcommand, Debug)]
pub enum BnCommand {
    /// Learn a network from a CSV table (header row, one sample per row): prints the DAG
    /// and its BIC, writes a model file.
    Learn(LearnArgs),
    /// Posterior of a variable given evidence, from a model file.
    Query(QueryArgs),
    /// Forward-sample a CSV table from a BIF network.
    Sample(SampleArgs),
}

/// `glance bn learn`.
#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// The table.
    #[arg(long)]
    pub csv: PathBuf,
    /// Column to predict: the spanning tree's root, and what `--tune-states` optimises.
    #[arg(long)]
    pub target: Option<String>,
    /// Columns to use, comma-separated (default: all).
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// A numeric column with more distinct values than this is continuous and
    /// discretised by a Gaussian mixture.
    #[arg(long, default_value_t = 10)]
    pub max_levels: usize,
    /// Mixture components (states) of a continuous column.
    #[arg(long, default_value_t = 5)]
    pub states: usize,
    /// Choose each continuous column's states from 2, 3, 4, 5, 6, 8 by cross-validated
    /// prediction of `--target`.
    #[arg(long)]
    pub tune_states: bool,
    /// Largest parent set (0: unlimited).
    #[arg(long, default_value_t = 4)]
    pub max_parents: usize,
    /// Dirichlet equivalent sample size of the CPTs.
    #[arg(long, default_value_t = 1.0)]
    pub alpha: f64,
    /// Model file to write.
    #[arg(long, short, default_value = "bn-model.json")]
    pub out: PathBuf,
    /// Also write the network as BIF.
    #[arg(long)]
    pub bif: Option<PathBuf>,
    /// Also write the DAG as Graphviz DOT.
    #[arg(long)]
    pub dot: Option<PathBuf>,
    /// Seed of the mixture fits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

/// `glance bn query`.
#[derive(clap::Args, Debug)]
pub struct QueryArgs {
    /// Model file from `glance bn learn`.
    #[arg(long, short)]
    pub model: PathBuf,
    /// Evidence `A=x,B=y` (state names; numbers for continuous columns).
    #[arg(long, default_value = "")]
    pub evidence: String,
    /// Variable whose posterior to print.
    #[arg(long)]
    pub target: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `glance bn sample`.
#[derive(clap::Args, Debug)]
pub struct SampleArgs {
    /// The network (BIF).
    #[arg(long)]
    pub bif: PathBuf,
    /// Rows to draw.
    #[arg(long, default_value_t = 5000)]
    pub rows: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// CSV to write.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs `glance bn …`.
pub fn run(command: &BnCommand) -> anyhow::Result<()> {
    match command {
        BnCommand::Learn(a) => learn(a),
        BnCommand::Query(a) => query(a),
        BnCommand::Sample(a) => sample_table(a),
    }
}

/// The DAG as `parents -> child` lines.
pub fn dag_text(net: &Network) -> String {
    let mut s = String::new();
    for v in 0..net.len() {
        let name = &net.variables()[v].name;
        let ps: Vec<&str> = net
            .parents(v)
            .iter()
            .map(|&p| net.variables()[p].name.as_str())
            .collect();
        if ps.is_empty() {
            let _ = writeln!(s, "  {name}");
        } else {
            let _ = writeln!(s, "  {} -> {name}", ps.join(", "));
        }
    }
    s
}

fn dot(net: &Network) -> String {
    let mut s = String::from("digraph bn {\n");
    for v in net.variables() {
        let _ = writeln!(s, "  \"{}\";", v.name);
    }
    for v in 0..net.len() {
        for &p in net.parents(v) {
            let _ = writeln!(
                s,
                "  \"{}\" -> \"{}\";",
                net.variables()[p].name,
                net.variables()[v].name
            );
        }
    }
    s.push_str("}\n");
    s
}

fn learn(a: &LearnArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let table = Table::read(&a.csv)?;
    let columns = a
        .columns
        .iter()
        .map(|c| table.index_of(c))
        .collect::<Result<Vec<_>, _>>()?;
    let target = a.target.as_deref().map(|t| table.index_of(t)).transpose()?;
    if let (Some(t), false) = (target, a.columns.is_empty()) {
        anyhow::ensure!(
            columns.contains(&t),
            "--target {} is not among --columns",
            a.target.as_deref().unwrap_or_default()
        );
    }
    let params = TableLearnParams {
        max_levels: a.max_levels,
        states: a.states,
        tune_states: a.tune_states.then(|| vec![2, 3, 4, 5, 6, 8]),
        max_parents: (a.max_parents > 0).then_some(a.max_parents),
        alpha: a.alpha,
        seed: a.seed,
    };
    anyhow::ensure!(
        !a.tune_states || target.is_some(),
        "--tune-states needs --target"
    );
    let model = TableModel::learn(&table, &columns, target, &params)?;
    let net = &model.network;
    println!(
        "{} rows, {} variables, {} arcs; BIC {:.3} (natural log); learned in {:.2} s",
        model.rows,
        net.len(),
        net.parent_sets().iter().map(Vec::len).sum::<usize>(),
        model.bic,
        t0.elapsed().as_secs_f64()
    );
    for (v, c) in model.codings.iter().enumerate() {
        if let ColumnCoding::Continuous(d) = c {
            let means: Vec<String> = (0..d.states())
                .map(|s| {
                    d.gmm()
                        .mean(s)
                        .map_or("?".into(), |m| format!("c{s}≈{:.4}", m[0]))
                })
                .collect();
            println!(
                "  {} continuous: {}",
                net.variables()[v].name,
                means.join(", ")
            );
        }
    }
    print!("{}", dag_text(net));
    model.save(&a.out)?;
    if let Some(p) = &a.bif {
        std::fs::write(p, write_bif(net)).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.dot {
        std::fs::write(p, dot(net)).with_context(|| format!("writing {}", p.display()))?;
    }
    eprintln!("wrote {}", a.out.display());
    Ok(())
}

fn query(a: &QueryArgs) -> anyhow::Result<()> {
    let model = TableModel::load(&a.model)?;
    let evidence = model.evidence(&a.evidence)?;
    let post = model.posterior(&a.target, &evidence)?;
    let t = model.network.index_of(&a.target)?;
    let states = &model.network.variables()[t].states;
    if a.json {
        let map: serde_json::Map<String, serde_json::Value> = states
            .iter()
            .zip(&post)
            .map(|(s, p)| (s.clone(), serde_json::json!(p)))
            .collect();
        println!("{}", serde_json::Value::Object(map));
    } else {
        let given = if a.evidence.trim().is_empty() {
            "no evidence"
        } else {
            a.evidence.as_str()
        };
        println!("p({} | {given})", a.target);
        for (s, p) in states.iter().zip(&post) {
            println!("  {s:<16} {p:.6}");
        }
    }
    Ok(())
}

fn sample_table(a: &SampleArgs) -> anyhow::Result<()> {
    let net = read_bif(&a.bif)?;
    let data = sample(&net, a.rows, &mut SmallRng::seed_from_u64(a.seed));
    let mut out = String::new();
    let names: Vec<&str> = net.variables().iter().map(|v| v.name.as_str()).collect();
    out.push_str(&names.join(","));
    out.push('\n');
    for r in 0..data.rows() {
        let row: Vec<&str> = (0..data.width())
            .map(|v| net.variables()[v].states[data.column(v)[r] as usize].as_str())
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    std::fs::write(&a.out, out).with_context(|| format!("writing {}", a.out.display()))?;
    eprintln!(
        "{} rows of {} variables → {}",
        a.rows,
        net.len(),
        a.out.display()
    );
    Ok(())
}
