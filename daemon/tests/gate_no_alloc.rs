//! The gate answers a query without allocating: raw features → kernel PCA → mixture
//! state → junction tree, for both stages, on a model selected from synthetic grasps; and
//! a model file whose network is broken is rejected at load, never a panic later.

use glance::task::features::{FeatureGroup, Task};
use glance::task::gate::{GateEngine, GateModel};
use glance::task::representation::Representation;
use glance::task::selection::{SelectionParams, select_task};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

/// Success needs a side grasp (npos.z < 0.3) and a firm contact (aNV₀ > 0).
fn synthetic(n: usize) -> (Vec<Vec<f64>>, Vec<bool>) {
    let mut rng = SmallRng::seed_from_u64(9);
    let mut rows = Vec::new();
    let mut labels = Vec::new();
    for _ in 0..n {
        let mut r: Vec<f64> = (0..glance_ipc::GRASP_FEATURES)
            .map(|_| rng.random_range(-1.0..1.0))
            .collect();
        r[FeatureGroup::Obcl.range().start] = f64::from(u8::from(rng.random_bool(0.5)));
        let z: f64 = rng.random_range(-1.0..1.0);
        let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let s = (1.0 - z * z).sqrt();
        let npos = FeatureGroup::Npos.range().start;
        r[npos..npos + 3].copy_from_slice(&[s * phi.cos(), s * phi.sin(), z]);
        let anv = FeatureGroup::ANV.range().start;
        labels.push(z < 0.3 && r[anv] > 0.0);
        rows.push(r);
    }
    (rows, labels)
}

#[test]
fn gate_queries_allocate_nothing_and_broken_models_are_rejected() {
    let (rows, labels) = synthetic(500);
    let params = SelectionParams {
        kpca_fit: 200,
        gmm_starts: 1,
        wrapper_rows: 300,
        state_grid: vec![2, 5],
        ..SelectionParams::default()
    };
    let rep = Representation::fit(&rows, params.kpca_fit, 1).unwrap();
    let (model, report) = select_task(Task::Pouring, &rep, &labels, &params).unwrap();
    assert!(
        report.selected.iter().any(|g| !g.planned()),
        "a haptic group is selected: {report:?}"
    );
    let file = GateModel::new(vec![model]);
    let mut engine = GateEngine::new(file.clone()).unwrap();
    // Warm up (first-use paths), then count.
    for r in &rows[..5] {
        engine.p_success(Task::Pouring, true, r).unwrap();
    }
    counting_alloc::reset();
    let mut sum = 0.0;
    counting_alloc::counted(|| {
        for r in &rows {
            sum += engine.p_success(Task::Pouring, true, r).unwrap().0;
            sum += engine.p_success(Task::Pouring, false, r).unwrap().0;
        }
    });
    assert!(sum > 0.0);
    assert_eq!(
        counting_alloc::allocations(),
        0,
        "allocations on the query path"
    );

    // A CPT row that does not sum to one, written into the file: load fails naming it.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("broken.json");
    let mut json: serde_json::Value = serde_json::to_value(&file).unwrap();
    json["models"][0]["network"]["cpts"][0][0] = serde_json::json!(3.0);
    std::fs::write(&path, json.to_string()).unwrap();
    let e = GateModel::load(&path).unwrap_err().to_string();
    assert!(e.contains("broken.json") && e.contains("CPT"), "{e}");
    // A parent index out of range.
    let mut json: serde_json::Value = serde_json::to_value(&file).unwrap();
    json["models"][0]["network"]["parents"][1] = serde_json::json!([99]);
    std::fs::write(&path, json.to_string()).unwrap();
    assert!(GateModel::load(&path).is_err());
}
