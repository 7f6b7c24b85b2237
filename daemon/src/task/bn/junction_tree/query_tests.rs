//! Error cases, name lookup, and independence of successive queries on one tree.

use crate::task::bn::BnError;

use super::JunctionTree;
use super::tests::asia;

#[test]
fn bad_evidence_is_rejected_with_typed_errors() {
    let net = asia();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let mut out = [0.0; 2];
    assert!(matches!(
        jt.posterior(&[(3, 2)], 0, &mut out),
        Err(BnError::StateIndex {
            index: 2,
            cardinality: 2,
            ..
        })
    ));
    assert!(matches!(
        jt.posterior(&[(8, 0)], 0, &mut out),
        Err(BnError::UnknownVariable(_))
    ));
    assert!(matches!(
        jt.posterior(&[], 8, &mut out),
        Err(BnError::UnknownVariable(_))
    ));
    assert!(matches!(
        jt.posterior(&[], 0, &mut [0.0; 3]),
        Err(BnError::Shape {
            expected: 2,
            got: 3,
            ..
        })
    ));
    assert!(matches!(
        jt.marginals(&[(2, 0), (4, 1), (2, 1)]),
        Err(BnError::Duplicate(_))
    ));
    assert!(matches!(
        jt.evidence_probability(&[(2, 5)]),
        Err(BnError::StateIndex { .. })
    ));
    // Repeating a variable with the same state is allowed and changes nothing.
    let twice = jt.evidence_probability(&[(2, 0), (2, 0)]).expect("valid");
    assert!((twice - 0.5).abs() < 1e-15);
}

#[test]
fn names_are_mapped_and_unknown_ones_reported() {
    let net = asia();
    let mut jt = JunctionTree::new(&net).expect("compiles");
    let by_name = jt
        .posterior_by_name(&net, &[("asia", "yes"), ("dysp", "yes")], "tub")
        .expect("valid names");
    let mut out = [0.0; 2];
    jt.posterior(&[(0, 0), (7, 0)], 1, &mut out)
        .expect("possible");
    assert_eq!(by_name, out.to_vec());
    assert_eq!(
        jt.posterior_by_name(&net, &[("asia", "maybe")], "tub"),
        Err(BnError::UnknownState {
            variable: "asia".into(),
            state: "maybe".into(),
            known: "yes, no".into(),
        })
    );
    assert_eq!(
        jt.posterior_by_name(&net, &[], "cough"),
        Err(BnError::UnknownVariable("cough".into()))
    );
}

#[test]
fn repeated_queries_equal_fresh_trees_exactly() {
    let net = asia();
    let mut reused = JunctionTree::new(&net).expect("compiles");
    let queries: [&[(usize, usize)]; 6] = [
        &[(7, 0), (0, 0)],
        &[(3, 0), (5, 1)], // impossible
        &[(6, 1)],
        &[(2, 0), (2, 1)], // conflicting
        &[],
        &[(1, 0), (4, 1), (6, 0)],
    ];
    for round in 0..3 {
        for (i, e) in queries.iter().enumerate() {
            let target = (i + round) % 8;
            let mut fresh = JunctionTree::new(&net).expect("compiles");
            let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
            assert_eq!(
                reused.posterior(e, target, &mut a),
                fresh.posterior(e, target, &mut b)
            );
            assert_eq!(a, b, "posterior differs from a fresh tree");
            let mut fresh = JunctionTree::new(&net).expect("compiles");
            let ra = reused.marginals(e).map(<[Vec<f64>]>::to_vec);
            let rb = fresh.marginals(e).map(<[Vec<f64>]>::to_vec);
            assert_eq!(ra, rb, "marginals differ from a fresh tree");
            let mut fresh = JunctionTree::new(&net).expect("compiles");
            assert_eq!(
                reused.log_evidence_probability(e),
                fresh.log_evidence_probability(e)
            );
        }
    }
}
