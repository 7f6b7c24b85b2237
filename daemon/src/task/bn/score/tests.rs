use super::*;
use crate::task::bn::params::fit_cpts;
use crate::task::bn::testgen::{random_dag, random_problem};
use rand::SeedableRng;
use rand::rngs::SmallRng;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn decomposed_bic_equals_direct_likelihood_minus_penalty() {
    let mut rng = SmallRng::seed_from_u64(5);
    for trial in 0..30 {
        let n = 2 + trial % 6;
        let (_, data) = random_problem(n, 50 + 40 * trial, &mut rng);
        // Score both the generating DAG's skeleton variants and unrelated random DAGs.
        let parents = random_dag(n, 0.5, 3, &mut rng);
        let mle = fit_cpts(&data, &parents, 0.0).expect("valid DAG");
        let direct = log_likelihood(&mle, &data).expect("matching data")
            - 0.5 * (data.rows() as f64).ln() * mle.free_parameters() as f64;
        let decomposed = bic(&data, &parents).expect("valid DAG");
        assert!(
            close(direct, decomposed),
            "trial {trial}: {direct} vs {decomposed}"
        );
    }
}

#[test]
fn local_score_matches_the_formula_by_hand() {
    // x: 0 0 1 1 1, y: 0 1 1 1 0 (2 states each, N = 5).
    let vars = vec![
        crate::task::bn::Variable::new("x", &["a", "b"]),
        crate::task::bn::Variable::new("y", &["a", "b"]),
    ];
    let data =
        DiscreteData::new(vars, vec![vec![0, 0, 1, 1, 1], vec![0, 1, 1, 1, 0]]).expect("valid");
    let half_ln5 = 0.5 * 5f64.ln();
    // y | x: x=0 → (1, 1), x=1 → (1, 2).
    let ll = 2.0 * (0.5f64).ln() + (1.0f64 / 3.0).ln() + 2.0 * (2.0f64 / 3.0).ln();
    let expect = ll - half_ln5 * 2.0;
    assert!(close(bic_local(&data, 1, &[0]).expect("valid"), expect));
    // y alone: (2, 3).
    let expect = 2.0 * (0.4f64).ln() + 3.0 * (0.6f64).ln() - half_ln5;
    assert!(close(bic_local(&data, 1, &[]).expect("valid"), expect));
}

#[test]
fn cache_is_order_independent_and_compression_changes_nothing() {
    let mut rng = SmallRng::seed_from_u64(9);
    let (_, data) = random_problem(6, 300, &mut rng);
    let mut scorer = BicScorer::new(&data);
    let a = scorer.local(0, &[3, 1, 5]);
    let b = scorer.local(0, &[5, 3, 1]);
    assert_eq!(a, b);
    assert_eq!(scorer.cached(), 1);
    // Same family counted with renumbering forced at every parent.
    let mut index = Vec::new();
    let configs = config_index(&data, &[1, 3, 5], Some(1), &mut index);
    let mut counts = Vec::new();
    tally(&data, 0, &index, configs, &mut counts);
    let card = data.cardinality(0);
    let mut ll = 0.0;
    for row in counts.chunks_exact(card) {
        let nij: u32 = row.iter().sum();
        ll += row
            .iter()
            .filter(|&&c| c > 0)
            .map(|&c| f64::from(c) * (f64::from(c) / f64::from(nij)).ln())
            .sum::<f64>();
    }
    let q: f64 = [1, 3, 5]
        .iter()
        .map(|&p| data.cardinality(p) as f64)
        .product();
    let expect = ll - 0.5 * (data.rows() as f64).ln() * (card as f64 - 1.0) * q;
    assert!(close(a, expect), "{a} vs {expect}");
}

#[test]
fn invalid_graphs_and_mismatched_data_are_errors() {
    let mut rng = SmallRng::seed_from_u64(1);
    let (net, data) = random_problem(3, 20, &mut rng);
    assert!(matches!(
        bic(&data, &[vec![1], vec![2], vec![0]]),
        Err(BnError::Cycle(_))
    ));
    assert!(bic(&data, &[vec![0], vec![], vec![]]).is_err());
    assert!(bic(&data, &[vec![], vec![]]).is_err());
    assert!(bic_local(&data, 7, &[]).is_err());
    let other = data.select_variables(&[0, 1]);
    assert!(log_likelihood(&net, &other).is_err());
}
