//! `glance experiment gate`: paper D, Sec. IV–VI on the simulated grasp dataset. Grasps of
//! three bottles and four mugs are generated and labelled; per task a balanced dataset goes
//! through model selection (kernel PCA, HITON + SVM wrapper, states by cross-validation)
//! and 50 hold-out trials compare KLR and the BN under full and partial observation
//! (Table II, Fig. 5), with the t-test "full Δ0.07 > partial", the learned DAGs (Fig. 4)
//! and likelihood maps (Fig. 6). The networks trained on all rows are written as the
//! model file `glance-gated` loads.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::Context;
use glance::task::classify::{Variance, one_sided_t_test};
use glance::task::evaluation::{Condition, TaskEvaluation, TrialParams, evaluate_task};
use glance::task::features::{FeatureGroup, FeatureSet, Task};
use glance::task::gate::{GateModel, TaskModel};
use glance::task::representation::Representation;
use glance::task::selection::{SelectionParams, SelectionReport, select_task};
use glance_sim::grasp::csv::{read_csv, write_csv};
use glance_sim::grasp::dataset::{DatasetParams, GraspDataset, GraspRecord, generate};
use glance_sim::grasp::labels::Task as SimTask;
use glance_sim::grasp::objects::grasp_objects;
use rand::SeedableRng;
use rand::rngs::SmallRng;

use super::experiment_gate_maps as maps;
use super::experiment_gate_plots as plots;

/// Paper D, Table II: mean (sd) AUC per task for KLR full, KLR partial, BN full, BN partial.
pub const PAPER_TABLE_II: [[(f64, f64); 4]; 3] = [
    [(0.97, 0.01), (0.90, 0.01), (0.90, 0.04), (0.86, 0.01)],
    [(0.98, 0.01), (0.90, 0.01), (0.88, 0.02), (0.86, 0.02)],
    [(0.98, 0.01), (0.87, 0.02), (0.92, 0.01), (0.86, 0.02)],
];

/// The hypothesis of paper D's t-test: full observation beats partial by more than this.
pub const T_TEST_DELTA: f64 = 0.07;

/// `glance experiment gate`.
#[derive(clap::Args, Debug)]
pub struct ExperimentGateArgs {
    /// Output folder.
    #[arg(long, default_value = "experiment-gate")]
    pub out: PathBuf,
    /// Grasp hypotheses per object on average (seven objects; mugs get three times the
    /// bottles' share, as only mugs afford dish-washing).
    #[arg(long, default_value_t = 1400)]
    pub hypotheses: usize,
    /// Use this grasp CSV (as written by an earlier run) instead of simulating.
    #[arg(long)]
    pub dataset: Option<PathBuf>,
    /// Largest number of positives (and of negatives) per task dataset (paper D: ~1000).
    #[arg(long, default_value_t = 1000)]
    pub per_class: usize,
    /// Hold-out trials (paper D: 50).
    #[arg(long, default_value_t = 50)]
    pub trials: usize,
    /// Seed of the simulator, the balancing and the splits.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Structure search without the arcs from T to the selected groups (paper D's plain
    /// spanning tree + hill climbing; see `SelectionParams::link_target`).
    #[arg(long)]
    pub free_structure: bool,
}

/// One task's dataset, selection and evaluation.
pub struct TaskResult {
    /// The task.
    pub task: Task,
    /// Rows (balanced).
    pub rows: usize,
    /// The representation of those rows.
    pub representation: Representation,
    /// Labels.
    pub labels: Vec<bool>,
    /// The network trained on all rows.
    pub model: TaskModel,
    /// Model selection.
    pub selection: SelectionReport,
    /// The hold-out trials.
    pub evaluation: TaskEvaluation,
}

fn dataset(
    args: &ExperimentGateArgs,
    threads: usize,
) -> anyhow::Result<(Vec<GraspRecord>, String)> {
    if let Some(path) = &args.dataset {
        let records = read_csv(path).with_context(|| format!("reading {}", path.display()))?;
        return Ok((records, format!("read from `{}`", path.display())));
    }
    let objects = grasp_objects();
    let params = DatasetParams {
        hypotheses_per_object: args.hypotheses,
        seed: args.seed,
        threads,
        ..DatasetParams::default()
    };
    let total = args.hypotheses * objects.len();
    let step = (total / 20).max(1);
    let t0 = Instant::now();
    let report = |p: glance_sim::grasp::dataset::Progress| {
        if p.done.is_multiple_of(step) || p.done == p.total {
            eprintln!(
                "  grasps {:>5}/{} ({:.0} s)",
                p.done,
                p.total,
                t0.elapsed().as_secs_f64()
            );
        }
    };
    let GraspDataset { records, failed } = generate(&objects, &params, Some(&report));
    let failed: usize = failed.iter().map(|f| f.1).sum();
    Ok((
        records,
        format!(
            "{total} hypotheses on {} objects simulated in {:.0} s, {failed} failed (fewer than two fingers in contact)",
            objects.len(),
            t0.elapsed().as_secs_f64()
        ),
    ))
}

/// Runs the experiment.
pub fn run(args: &ExperimentGateArgs) -> anyhow::Result<()> {
    let start = Instant::now();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let threads = args
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    eprintln!("grasp dataset…");
    let (records, origin) = dataset(args, threads)?;
    let dataset = GraspDataset {
        records,
        failed: Vec::new(),
    };
    let records = &dataset.records;
    let csv_path = args.out.join("grasps.csv");
    if args.dataset.is_none() {
        write_csv(&csv_path, records).with_context(|| format!("writing {}", csv_path.display()))?;
    }
    let t_data = start.elapsed().as_secs_f64();

    let selection = SelectionParams {
        seed: args.seed,
        link_target: !args.free_structure,
        ..SelectionParams::default()
    };
    let trial_params = TrialParams {
        trials: args.trials,
        threads,
        seed: args.seed,
        ..TrialParams::default()
    };
    let mut results = Vec::new();
    for task in Task::ALL {
        let t_task = Instant::now();
        let mut rng = SmallRng::seed_from_u64(args.seed ^ u64::from(task.id() + 1));
        let idx = dataset.balanced(SimTask::from(task), args.per_class, &mut rng);
        if idx.len() < 20 {
            anyhow::bail!(
                "task {}: only {} balanced grasps; simulate more hypotheses (--hypotheses)",
                task.column(),
                idx.len()
            );
        }
        let raw: Vec<Vec<f64>> = idx
            .iter()
            .map(|&i| records[i].features.values().to_vec())
            .collect();
        let labels: Vec<bool> = idx
            .iter()
            .map(|&i| records[i].positive(SimTask::from(task)))
            .collect();
        eprintln!("{}: {} grasps, model selection…", task.column(), idx.len());
        let representation = Representation::fit(&raw, selection.kpca_fit, args.seed)
            .with_context(|| format!("task {}: kernel PCA", task.column()))?;
        let (model, report) = select_task(task, &representation, &labels, &selection)
            .with_context(|| format!("task {}: model selection", task.column()))?;
        eprintln!(
            "  selected {:?} (blanket {:?}), {} trials…",
            report.selected.iter().map(|g| g.name()).collect::<Vec<_>>(),
            report
                .markov_blanket
                .iter()
                .map(|g| g.name())
                .collect::<Vec<_>>(),
            args.trials
        );
        let done = AtomicUsize::new(0);
        let progress = || {
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if d.is_multiple_of(10) || d == args.trials {
                eprintln!("  trial {d}/{}", args.trials);
            }
        };
        let evaluation = evaluate_task(
            &representation,
            &labels,
            &model,
            &selection,
            &trial_params,
            &progress,
        )
        .with_context(|| format!("task {}: hold-out trials", task.column()))?;
        eprintln!("  {:.0} s", t_task.elapsed().as_secs_f64());
        results.push(TaskResult {
            task,
            rows: idx.len(),
            representation,
            labels,
            model,
            selection: report,
            evaluation,
        });
    }
    let t_learn = start.elapsed().as_secs_f64() - t_data;

    let model = GateModel::new(results.iter().map(|r| r.model.clone()).collect());
    let model_path = args.out.join("gate-model.json");
    model.save(&model_path)?;
    write_outputs(args, &results)?;
    let md = table(
        &results,
        records,
        &origin,
        t_data,
        t_learn,
        start.elapsed().as_secs_f64(),
    );
    std::fs::write(args.out.join("table.md"), &md)?;
    println!("{md}");
    eprintln!(
        "wrote {} (model: {}) in {:.0} s",
        args.out.display(),
        model_path.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn write_outputs(args: &ExperimentGateArgs, results: &[TaskResult]) -> anyhow::Result<()> {
    // AUC per trial.
    let mut csv = String::from("task,trial,klr_full,klr_partial,bn_full,bn_partial\n");
    for r in results {
        for (t, trial) in r.evaluation.trials.iter().enumerate() {
            let _ = writeln!(
                csv,
                "{},{t},{:.6},{:.6},{:.6},{:.6}",
                r.task.column(),
                trial.auc[0],
                trial.auc[1],
                trial.auc[2],
                trial.auc[3]
            );
        }
    }
    std::fs::write(args.out.join("auc.csv"), csv)?;
    // Averaged ROC curves.
    let mut roc = String::from("task,condition,fpr,tpr_mean,tpr_sd\n");
    let mut panels = Vec::new();
    for r in results {
        let e = &r.evaluation;
        let mut bands = Vec::new();
        for (k, c) in Condition::ALL.iter().enumerate() {
            let (mean, sd) = &e.mean_roc[k];
            for i in 0..e.fpr.len() {
                let _ = writeln!(
                    roc,
                    "{},{},{:.4},{:.6},{:.6}",
                    r.task.column(),
                    c.label(),
                    e.fpr[i],
                    mean[i],
                    sd[i]
                );
            }
            bands.push(plots::RocBand {
                label: c.label().to_string(),
                colour: plots::ROC_COLOURS[k],
                fpr: e.fpr.clone(),
                mean: mean.clone(),
                sd: sd.clone(),
            });
        }
        panels.push((r.task.title().to_string(), bands));
    }
    std::fs::write(args.out.join("roc.csv"), roc)?;
    plots::roc_panels(&args.out.join("roc.png"), &panels)?;
    // DAGs (Fig. 4): the trial DAG with the best BN AUC, thick border on groups not
    // selected for every task.
    let everywhere: Vec<FeatureGroup> = FeatureGroup::ALL
        .into_iter()
        .filter(|g| results.iter().all(|r| r.selection.selected.contains(g)))
        .collect();
    let mut pictures = Vec::new();
    for r in results {
        let Some(best) = r.evaluation.best_dag() else {
            continue;
        };
        let names = r.evaluation.nodes.clone();
        let square: Vec<bool> = names.iter().map(|n| n == "T" || n == "obcl").collect();
        let highlight: Vec<bool> = names
            .iter()
            .map(|n| FeatureGroup::from_name(n).is_some_and(|g| !everywhere.contains(&g)))
            .collect();
        let pic = plots::DagPicture {
            title: format!("{} (BN AUC {:.3})", r.task.title(), best.auc[2]),
            names,
            parents: best.parents.clone(),
            square,
            highlight,
        };
        std::fs::write(
            args.out.join(format!("dag_{}.dot", r.task.column())),
            plots::dag_dot(&pic),
        )?;
        pictures.push(pic);
    }
    plots::dags(&args.out.join("dags.png"), &pictures)?;
    maps::likelihood_maps(&args.out, results)?;
    let reports: Vec<&SelectionReport> = results.iter().map(|r| &r.selection).collect();
    std::fs::write(
        args.out.join("selection.json"),
        serde_json::to_string_pretty(&reports)?,
    )?;
    Ok(())
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (m, var.sqrt())
}

fn table(
    results: &[TaskResult],
    records: &[GraspRecord],
    origin: &str,
    t_data: f64,
    t_learn: f64,
    total: f64,
) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "# Task gating (paper D) — `glance experiment gate`\n");
    let _ = writeln!(md, "Grasp dataset: {} grasps, {origin}.\n", records.len());
    let _ = writeln!(
        md,
        "| task | positives | negatives | balanced rows |\n|---|---|---|---|"
    );
    for r in results {
        let p = records
            .iter()
            .filter(|g| g.positive(SimTask::from(r.task)))
            .count();
        let _ = writeln!(
            md,
            "| {} | {p} | {} | {} |",
            r.task.title(),
            records.len() - p,
            r.rows
        );
    }
    let _ = writeln!(
        md,
        "\n## Table II — AUC mean (sd) over {} trials of 20 % hold-out\n",
        results.first().map_or(0, |r| r.evaluation.trials.len())
    );
    let _ = writeln!(
        md,
        "| task | | KLR full | KLR partial | BN full | BN partial |\n|---|---|---|---|---|---|"
    );
    for (i, r) in results.iter().enumerate() {
        let ours: Vec<String> = Condition::ALL
            .iter()
            .map(|&c| {
                let (m, s) = mean_sd(&r.evaluation.aucs(c));
                format!("{m:.3} ({s:.3})")
            })
            .collect();
        let paper: Vec<String> = PAPER_TABLE_II[i]
            .iter()
            .map(|(m, s)| format!("{m:.2} ({s:.2})"))
            .collect();
        let _ = writeln!(md, "| {} | glance | {} |", r.task.title(), ours.join(" | "));
        let _ = writeln!(md, "| | paper | {} |", paper.join(" | "));
    }
    let _ = writeln!(
        md,
        "\n## t-test \"full Δ{T_TEST_DELTA} > partial\" (one-sided Welch, α = 0.05)\n\nPaper: accepted for KLR on every task, rejected for the BN.\n"
    );
    let _ = writeln!(
        md,
        "| task | model | mean full − partial | t | p | hypothesis |\n|---|---|---|---|---|---|"
    );
    for r in results {
        for (name, full, partial) in [
            ("KLR", Condition::KlrFull, Condition::KlrPartial),
            ("BN", Condition::BnFull, Condition::BnPartial),
        ] {
            let a = r.evaluation.aucs(full);
            let b = r.evaluation.aucs(partial);
            match one_sided_t_test(&a, &b, T_TEST_DELTA, Variance::Welch) {
                Ok(t) => {
                    let _ = writeln!(
                        md,
                        "| {} | {name} | {:.3} | {:.2} | {:.3} | {} |",
                        r.task.title(),
                        t.mean_difference,
                        t.t,
                        t.p_value,
                        if t.p_value < 0.05 {
                            "accepted"
                        } else {
                            "rejected"
                        }
                    );
                }
                Err(e) => {
                    let _ = writeln!(
                        md,
                        "| {} | {name} | – | – | – | not computed: {e} |",
                        r.task.title()
                    );
                }
            }
        }
    }
    let _ = writeln!(md, "\n## Model selection (Table I, Fig. 4)\n");
    let _ = writeln!(
        md,
        "| task | Markov blanket (HITON) | selected | states M | wrapper accuracy |\n|---|---|---|---|---|"
    );
    for r in results {
        let s = &r.selection;
        let names = |g: &[FeatureGroup]| g.iter().map(|g| g.name()).collect::<Vec<_>>().join(", ");
        let states: Vec<String> = s
            .states
            .iter()
            .map(|(g, m)| format!("{} {m}", g.name()))
            .collect();
        let acc = s.wrapper_steps.last().map_or(f64::NAN, |w| w.1);
        let added = s.added_haptic.map_or(String::new(), |g| {
            format!(" (+{} added: no haptic group picked)", g.name())
        });
        let _ = writeln!(
            md,
            "| {} | {} | {}{added} | {} | {acc:.3} |",
            r.task.title(),
            names(&s.markov_blanket),
            names(&s.selected),
            states.join(", ")
        );
    }
    let h: Vec<String> = results
        .iter()
        .map(|r| {
            let hs: Vec<&str> = r
                .selection
                .selected
                .iter()
                .filter(|g| g.set() == FeatureSet::H)
                .map(|g| g.name())
                .collect();
            format!("{}: {}", r.task.title(), hs.join(", "))
        })
        .collect();
    let _ = writeln!(
        md,
        "\nHaptic groups selected — {} (paper: hand-over iC, pouring and dish-washing aNV).",
        h.join("; ")
    );
    let _ = writeln!(
        md,
        "\nFigures: `roc.png` (Fig. 5), `dags.png` and `dag_<task>.dot` (Fig. 4), `npos_maps.png` and `haptic_<task>.png` (Fig. 6). Data: `auc.csv`, `roc.csv`, `grasps.csv`, `selection.json`; model: `gate-model.json`.\n"
    );
    let _ = writeln!(
        md,
        "Time: dataset {t_data:.0} s, selection and trials {t_learn:.0} s, total {total:.0} s."
    );
    md
}
