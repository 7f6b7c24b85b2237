//! A table model learned from a CSV with a categorical target, a categorical feature and a
//! continuous one: the network finds the dependencies, continuous evidence is discretised,
//! and bad evidence names what is wrong.

use std::fmt::Write as _;

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::*;

/// `grip` (weak/firm) and `force` (N, continuous) both predict `held` (yes/no).
fn csv(rows: usize) -> String {
    let mut rng = SmallRng::seed_from_u64(5);
    let mut s = String::from("grip,force,held,noise\n");
    for _ in 0..rows {
        let firm = rng.random_bool(0.5);
        let force: f64 = if firm {
            rng.random_range(8.0..12.0)
        } else {
            rng.random_range(1.0..5.0)
        };
        let held = if rng.random_bool(0.9) { firm } else { !firm };
        let noise = rng.random_range(0..3);
        let _ = writeln!(
            s,
            "{},{force:.3},{},{noise}",
            if firm { "firm" } else { "weak" },
            if held { "yes" } else { "no" }
        );
    }
    s
}

#[test]
fn learns_queries_and_rejects_bad_evidence() {
    let table = Table::parse(&csv(800), "grips.csv").unwrap();
    let target = table.index_of("held").unwrap();
    let model = TableModel::learn(&table, &[], Some(target), &TableLearnParams::default()).unwrap();
    assert!(matches!(model.codings[1], ColumnCoding::Continuous(_)));
    assert!(matches!(model.codings[0], ColumnCoding::Categorical));
    // `held` depends on grip (or force): it is not isolated.
    let held = model.network.index_of("held").unwrap();
    let connected = !model.network.parents(held).is_empty()
        || (0..model.network.len()).any(|v| model.network.parents(v).contains(&held));
    assert!(connected);
    let firm = model
        .posterior("held", &model.evidence("grip=firm").unwrap())
        .unwrap();
    let weak = model
        .posterior("held", &model.evidence("grip=weak").unwrap())
        .unwrap();
    let yes = model.network.variables()[held].state_index("yes").unwrap();
    assert!(firm[yes] > 0.8 && weak[yes] < 0.2, "{firm:?} {weak:?}");
    // A number for the continuous column is discretised.
    let strong = model
        .posterior("held", &model.evidence("force=10.5").unwrap())
        .unwrap();
    assert!(strong[yes] > 0.7, "{strong:?}");

    // Save, load, same answers.
    let file = tempfile::NamedTempFile::new().unwrap();
    model.save(file.path()).unwrap();
    let back = TableModel::load(file.path()).unwrap();
    assert_eq!(back.network.parent_sets(), model.network.parent_sets());
    let again = back
        .posterior("held", &back.evidence("force=10.5").unwrap())
        .unwrap();
    assert!((again[yes] - strong[yes]).abs() < 1e-12);

    let e = model.evidence("grip=medium").unwrap_err().to_string();
    assert!(
        e.contains("medium") && e.contains("firm") && e.contains("weak"),
        "{e}"
    );
    let e = model.evidence("colour=red").unwrap_err().to_string();
    assert!(e.contains("colour"), "{e}");
    let e = model.evidence("grip").unwrap_err().to_string();
    assert!(e.contains("NAME=VALUE"), "{e}");
    let e = model.posterior("nothing", &[]).unwrap_err().to_string();
    assert!(e.contains("nothing"), "{e}");
}

#[test]
fn ragged_rows_name_the_row() {
    let e = Table::parse("a,b\n1,2\n3\n", "t.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("t.csv") && e.contains("row 3"), "{e}");
}

#[test]
fn tuned_states_stay_in_the_grid() {
    let table = Table::parse(&csv(300), "grips.csv").unwrap();
    let target = table.index_of("held").unwrap();
    let params = TableLearnParams {
        tune_states: Some(vec![2, 3]),
        ..TableLearnParams::default()
    };
    let model = TableModel::learn(&table, &[], Some(target), &params).unwrap();
    let ColumnCoding::Continuous(d) = &model.codings[1] else {
        panic!("force is continuous");
    };
    assert!([2, 3].contains(&d.states()));
}
