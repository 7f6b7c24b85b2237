//! Structure learning on the ALARM network (37 nodes) from 5000 forward samples (seed 1):
//! glance's spanning-tree start plus hill climbing must reach a BIC at least that of
//! pgmpy's HillClimbSearch on the same rows (recorded in
//! `benches/pgmpy/alarm-5000-seed1.json` by `benches/pgmpy/hill_climb.py`).

use glance::task::bn::{HillClimbOptions, bic, learn_dag, parse_bif, sample};
use rand::SeedableRng;
use rand::rngs::SmallRng;

#[test]
fn alarm_bic_at_least_pgmpy() {
    let net = parse_bif(include_str!("../src/task/bn/bif/alarm.bif"), "alarm.bif").unwrap();
    let data = sample(&net, 5000, &mut SmallRng::seed_from_u64(1));
    let recorded: serde_json::Value =
        serde_json::from_str(include_str!("../../benches/pgmpy/alarm-5000-seed1.json")).unwrap();
    let pgmpy = recorded["bic"].as_f64().unwrap();
    let learned = learn_dag(&data, 0, &HillClimbOptions::default()).unwrap();
    let ours = bic(&data, &learned.parents).unwrap();
    assert!((ours - learned.score).abs() < 1e-6 * ours.abs());
    assert!(ours >= pgmpy, "glance BIC {ours} below pgmpy's {pgmpy}");
    // And not above the generating DAG by more than sampling noise would explain: the
    // true structure is a sanity anchor for the score itself.
    let truth = bic(&data, net.parent_sets()).unwrap();
    assert!(
        ours < truth + 500.0 && ours > truth - 1000.0,
        "{ours} vs true {truth}"
    );
}
