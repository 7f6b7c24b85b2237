//! Model selection and the gate engine on synthetic grasps whose success depends on the
//! grasp direction (a planned feature) and on a haptic feature.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::*;
use crate::task::evaluation::{Condition, TrialParams, evaluate_task};
use crate::task::gate::{GateEngine, GateModel};

/// Rows of 77 raw features and labels: success needs a side grasp (npos.z < 0.3) and a
/// firm contact (first aNV component > 0); 5 % of labels flipped.
pub(crate) fn synthetic(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<bool>) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut rows = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    for _ in 0..n {
        let mut r = vec![0.0; glance_ipc::GRASP_FEATURES];
        for v in r.iter_mut() {
            *v = rng.random_range(-1.0..1.0);
        }
        let mug = rng.random_bool(0.5);
        r[FeatureGroup::Obcl.range().start] = f64::from(u8::from(mug));
        let z: f64 = rng.random_range(-1.0..1.0);
        let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let s = (1.0 - z * z).sqrt();
        let npos = FeatureGroup::Npos.range().start;
        r[npos..npos + 3].copy_from_slice(&[s * phi.cos(), s * phi.sin(), z]);
        let anv = FeatureGroup::ANV.range().start;
        let firm: f64 = rng.random_range(-1.0..1.0);
        r[anv] = firm;
        let mut ok = z < 0.3 && firm > 0.0;
        if rng.random_bool(0.05) {
            ok = !ok;
        }
        rows.push(r);
        labels.push(ok);
    }
    (rows, labels)
}

fn quick_params() -> SelectionParams {
    SelectionParams {
        kpca_fit: 200,
        gmm_starts: 1,
        wrapper_rows: 300,
        state_grid: vec![2, 5],
        ..SelectionParams::default()
    }
}

#[test]
fn selection_finds_the_informative_groups_and_both_guards_work() {
    let (rows, labels) = synthetic(600, 3);
    let params = quick_params();
    let rep = Representation::fit(&rows, params.kpca_fit, 1).unwrap();
    let (model, report) = select_task(Task::Pouring, &rep, &labels, &params).unwrap();
    assert!(report.selected.contains(&FeatureGroup::Obcl));
    assert!(report.selected.contains(&FeatureGroup::Npos));
    assert!(
        report.selected.contains(&FeatureGroup::ANV),
        "aNV decides success: {report:?}"
    );
    assert!(
        report.markov_blanket.contains(&FeatureGroup::Npos),
        "{:?}",
        report.markov_blanket
    );
    // At most two groups per set (paper D's heuristic).
    for set in [FeatureSet::O, FeatureSet::A, FeatureSet::H] {
        assert!(set_count(&report.selected, set) <= params.max_per_set);
    }

    // The engine reproduces the network's answer, and the EXECUTED guard knows more.
    let file = tempfile::NamedTempFile::new().unwrap();
    GateModel::new(vec![model.clone()])
        .save(file.path())
        .unwrap();
    let mut engine = GateEngine::new(GateModel::load(file.path()).unwrap()).unwrap();
    let (mut hits_full, mut hits_partial) = (0, 0);
    for (r, &l) in rows.iter().zip(&labels) {
        let (pf, t) = engine.p_success(Task::Pouring, true, r).unwrap();
        let (pp, _) = engine.p_success(Task::Pouring, false, r).unwrap();
        assert!((0.0..=1.0).contains(&pf) && (0.0..=1.0).contains(&pp));
        hits_full += usize::from((pf >= t) == l);
        hits_partial += usize::from((pp >= t) == l);
    }
    assert!(hits_full > hits_partial, "{hits_full} vs {hits_partial}");
    assert!(hits_full as f64 > 0.8 * rows.len() as f64, "{hits_full}");
    assert!(matches!(
        engine.p_success(Task::HandOver, true, &rows[0]),
        Err(crate::task::gate::GateError::NoTask(Task::HandOver))
    ));
    assert!(
        engine
            .p_success(Task::Pouring, true, &rows[0][..10])
            .is_err()
    );

    // Hold-out trials: full observation beats partial for both model families.
    let trial_params = TrialParams {
        trials: 3,
        threads: 2,
        klr_bandwidths: vec![0.5, 1.0],
        klr_etas: vec![1e-2, 1e-1],
        klr_basis: 150,
        ..TrialParams::default()
    };
    let eval = evaluate_task(&rep, &labels, &model, &params, &trial_params, &|| {}).unwrap();
    assert_eq!(eval.trials.len(), 3);
    let mean = |c| eval.aucs(c).iter().sum::<f64>() / 3.0;
    assert!(mean(Condition::BnFull) > mean(Condition::BnPartial));
    assert!(mean(Condition::KlrFull) > mean(Condition::KlrPartial));
    assert!(
        mean(Condition::BnFull) > 0.85,
        "{}",
        mean(Condition::BnFull)
    );
    assert_eq!(eval.mean_roc.len(), 4);
    assert!(eval.best_dag().is_some());
}

#[test]
fn one_class_data_is_an_error_naming_the_task() {
    let (rows, _) = synthetic(100, 4);
    let labels = vec![true; 100];
    let params = quick_params();
    let rep = Representation::fit(&rows, params.kpca_fit, 1).unwrap();
    let e = select_task(Task::DishWashing, &rep, &labels, &params)
        .unwrap_err()
        .to_string();
    assert!(e.contains("dish_washing") && e.contains("one class"), "{e}");
}

#[test]
fn folds_partition_the_rows() {
    let f = folds(10, 3, 1);
    let mut all: Vec<usize> = f.concat();
    all.sort_unstable();
    assert_eq!(all, (0..10).collect::<Vec<_>>());
    assert_eq!(f.len(), 3);
}
