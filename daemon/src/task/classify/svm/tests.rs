use super::*;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

fn xor_data(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<bool>) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| vec![rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
        .collect();
    let y = x.iter().map(|r| r[0] * r[1] > 0.0).collect();
    (x, y)
}

/// Rebuilds the full α vector of the training set from the support vectors.
fn full_alpha(svm: &Svm, n: usize) -> Vec<f64> {
    let mut a = vec![0.0; n];
    for (&i, &c) in svm.support_indices().iter().zip(svm.dual_coefficients()) {
        a[i] = c.abs();
    }
    a
}

#[test]
fn kkt_conditions_hold_at_the_solution() {
    let (x, y) = xor_data(200, 1);
    let cfg = SvmConfig {
        c: 2.0,
        gamma: 2.0,
        ..SvmConfig::default()
    };
    let svm = Svm::fit(&x, &y, &cfg).unwrap();
    assert!(svm.solver_status().1);
    let alpha = full_alpha(&svm, x.len());
    // Feasibility: 0 ≤ α ≤ C and Σ α_i y_i = 0.
    assert!(alpha.iter().all(|&a| (0.0..=cfg.c).contains(&a)));
    let balance: f64 = svm.dual_coefficients().iter().sum();
    assert!(balance.abs() < 1e-9, "Σ α y = {balance}");
    let mut free = 0;
    for (i, r) in x.iter().enumerate() {
        let m = if y[i] { 1.0 } else { -1.0 } * svm.decision(r);
        // Complementary slackness up to the stopping tolerance ε.
        let tol = cfg.tol + 1e-9;
        if alpha[i] == 0.0 {
            assert!(m >= 1.0 - tol, "α=0 but margin {m}");
        } else if alpha[i] == cfg.c {
            assert!(m <= 1.0 + tol, "α=C but margin {m}");
        } else {
            free += 1;
            assert!((m - 1.0).abs() <= tol, "free α but margin {m}");
        }
    }
    assert!(free > 0);
}

#[test]
fn linearly_separable_data_is_classified_perfectly() {
    let mut rng = SmallRng::seed_from_u64(5);
    let mut x = Vec::new();
    let mut y = Vec::new();
    for _ in 0..120 {
        let p: Vec<f64> = vec![rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)];
        let s = p[0] + 0.5 * p[1];
        if s.abs() > 0.3 {
            y.push(s > 0.0);
            x.push(p);
        }
    }
    let cfg = SvmConfig {
        c: 100.0,
        gamma: 0.1,
        ..SvmConfig::default()
    };
    let svm = Svm::fit(&x, &y, &cfg).unwrap();
    assert!(x.iter().zip(&y).all(|(r, &l)| svm.predict(r) == l));
    // Few support vectors for a wide margin.
    assert!(svm.support_indices().len() < x.len() / 3);
}

#[test]
fn xor_is_learned_with_rbf_and_on_demand_kernel_agrees() {
    let (x, y) = xor_data(300, 2);
    let (xt, yt) = xor_data(500, 3);
    let cfg = SvmConfig {
        c: 10.0,
        gamma: 2.0,
        ..SvmConfig::default()
    };
    let svm = Svm::fit(&x, &y, &cfg).unwrap();
    let acc = xt
        .iter()
        .zip(&yt)
        .filter(|(r, l)| svm.predict(r) == **l)
        .count() as f64
        / 500.0;
    assert!(acc > 0.9, "held-out XOR accuracy {acc}");
    // Without the precomputed Gram matrix the same iterations must result.
    let lazy = Svm::fit(
        &x,
        &y,
        &SvmConfig {
            precompute_limit: 0,
            ..cfg
        },
    )
    .unwrap();
    assert_eq!(lazy.support_indices(), svm.support_indices());
    assert!((lazy.decision(&xt[0]) - svm.decision(&xt[0])).abs() < 1e-9);
}

#[test]
fn cross_validated_accuracy_separates_signal_from_noise() {
    let (x, y) = xor_data(300, 4);
    let acc = cross_validated_accuracy(&x, &y, 5, 10.0, 2.0, 7).unwrap();
    assert!(acc > 0.88, "XOR CV accuracy {acc}");
    // Labels independent of x: accuracy near chance.
    let mut rng = SmallRng::seed_from_u64(8);
    let noise: Vec<bool> = (0..300).map(|_| rng.random_bool(0.5)).collect();
    let chance = cross_validated_accuracy(&x, &noise, 5, 10.0, 2.0, 7).unwrap();
    assert!(chance < 0.62, "noise CV accuracy {chance}");
    // Reproducible with the same seed.
    assert_eq!(
        acc,
        cross_validated_accuracy(&x, &y, 5, 10.0, 2.0, 7).unwrap()
    );
}

#[test]
fn invalid_inputs_are_rejected() {
    let x = vec![vec![0.0], vec![1.0]];
    assert!(matches!(
        Svm::fit(&x, &[true, true], &SvmConfig::default()),
        Err(LearnerError::SingleClass(_))
    ));
    let bad = SvmConfig {
        c: -1.0,
        ..SvmConfig::default()
    };
    assert!(matches!(
        Svm::fit(&x, &[true, false], &bad),
        Err(LearnerError::InvalidParameter(_))
    ));
    assert!(cross_validated_accuracy(&x, &[true, false], 1, 1.0, 1.0, 0).is_err());
    let svm = Svm::fit(&x, &[true, false], &SvmConfig::default()).unwrap();
    assert!(svm.decision(&[1.0, 2.0]).is_nan());
}
