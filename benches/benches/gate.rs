//! Task gating (paper D), one core: a junction-tree query of a trained gating network
//! (PLANNED and EXECUTED evidence, encoding of the raw features included), a KLR
//! prediction, structure learning on 2000 samples × 10 variables, and on the ALARM network
//! (37 nodes, 5000 samples) — whose BIC is compared with pgmpy's HillClimbSearch on the
//! same rows in `benches/pgmpy/alarm-5000-seed1.json`.
//!
//! `cargo bench -p glance-benches --bench gate`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glance::task::bn::{
    DiscreteData, HillClimbOptions, JunctionTree, learn_dag, parse_bif, sample,
};
use glance::task::classify::{Bandwidth, Klr, KlrConfig};
use glance::task::features::Task;
use glance::task::gate::{GateEngine, GateModel};
use glance::task::representation::Representation;
use glance::task::selection::{SelectionParams, select_task};
use glance_sim::grasp::dataset::{DatasetParams, generate};
use glance_sim::grasp::labels::Task as SimTask;
use glance_sim::grasp::objects::grasp_objects;
use rand::SeedableRng;
use rand::rngs::SmallRng;

fn alarm(rows: usize) -> (glance::task::bn::Network, DiscreteData) {
    let net = parse_bif(
        include_str!("../../daemon/src/task/bn/bif/alarm.bif"),
        "alarm.bif",
    )
    .expect("embedded ALARM parses");
    let data = sample(&net, rows, &mut SmallRng::seed_from_u64(1));
    (net, data)
}

fn bench(c: &mut Criterion) {
    // A gating network trained on simulated grasps (hand-over: the task with most data).
    let dataset = generate(
        &grasp_objects(),
        &DatasetParams {
            hypotheses_per_object: 300,
            ..DatasetParams::default()
        },
        None,
    );
    let raw: Vec<Vec<f64>> = dataset
        .records
        .iter()
        .map(|r| r.features.values().to_vec())
        .collect();
    let labels: Vec<bool> = dataset
        .records
        .iter()
        .map(|r| r.positive(SimTask::HandOver))
        .collect();
    let params = SelectionParams::default();
    let rep = Representation::fit(&raw, params.kpca_fit, 1).expect("representation");
    let (model, report) = select_task(Task::HandOver, &rep, &labels, &params).expect("selection");
    eprintln!(
        "gating network: {} nodes ({:?})",
        model.network.len(),
        report.selected.iter().map(|g| g.name()).collect::<Vec<_>>()
    );
    let mut engine = GateEngine::new(GateModel::new(vec![model.clone()])).expect("engine");
    let mut jt = JunctionTree::new(&model.network).expect("junction tree");
    let row = raw[0].clone();
    let evidence: Vec<(usize, usize)> = engine
        .evidence(Task::HandOver, true, &row)
        .expect("evidence")
        .to_vec();

    let mut g = c.benchmark_group("gate");
    g.bench_function("junction_tree_query_full", |b| {
        let mut post = [0.0; 2];
        b.iter(|| {
            jt.posterior(black_box(&evidence), 0, &mut post)
                .expect("query");
            post[1]
        })
    });
    g.bench_function("gate_executed_with_encoding", |b| {
        b.iter(|| {
            engine
                .p_success(Task::HandOver, true, black_box(&row))
                .expect("gate")
        })
    });
    g.bench_function("gate_planned_with_encoding", |b| {
        b.iter(|| {
            engine
                .p_success(Task::HandOver, false, black_box(&row))
                .expect("gate")
        })
    });
    let groups: Vec<_> = model.variables.iter().map(|v| v.group).collect();
    let x = rep.design(&groups, &(0..rep.rows).collect::<Vec<_>>());
    let klr = Klr::fit(
        &x,
        &labels,
        &KlrConfig {
            bandwidth: Bandwidth::MedianRelative(1.0),
            eta: 0.01,
            ..KlrConfig::default()
        },
    )
    .expect("klr");
    g.bench_function("klr_predict_400_basis", |b| {
        b.iter(|| klr.probability(black_box(&x[0])))
    });

    let (_, alarm2000) = alarm(2000);
    let ten = alarm2000.select_variables(&(0..10).collect::<Vec<_>>());
    g.sample_size(20);
    g.bench_function("structure_2000x10", |b| {
        b.iter(|| learn_dag(black_box(&ten), 0, &HillClimbOptions::default()).expect("learn"))
    });
    let (_, alarm5000) = alarm(5000);
    let learned = learn_dag(&alarm5000, 0, &HillClimbOptions::default()).expect("learn");
    eprintln!(
        "ALARM 5000: BIC {:.3}, {} moves",
        learned.score,
        learned.moves.len()
    );
    g.bench_function("structure_alarm_5000", |b| {
        b.iter(|| learn_dag(black_box(&alarm5000), 0, &HillClimbOptions::default()).expect("learn"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
