use super::cv::{CvMetric, KlrCv, KlrCvConfig};
use super::*;
use crate::task::classify::kernel::gaussian;
use crate::task::classify::roc::auc;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use std::time::Instant;

/// Points in [−2, 2]² with a circular class boundary (r² < 1.6), labels flipped with
/// probability `flip`; the second column is scaled ×10 to exercise standardisation.
fn ring(n: usize, flip: f64, seed: u64) -> (Vec<Vec<f64>>, Vec<bool>) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    for _ in 0..n {
        let (a, b): (f64, f64) = (rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let inside = a * a + b * b < 1.6;
        y.push(inside != rng.random_bool(flip));
        x.push(vec![a, 10.0 * b]);
    }
    (x, y)
}

/// A wiggly boundary x₂ > sin(3x₁) that neither a tiny nor a huge bandwidth captures.
fn wave(n: usize, seed: u64) -> (Vec<Vec<f64>>, Vec<bool>) {
    let mut rng = SmallRng::seed_from_u64(seed);
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| vec![rng.random_range(-2.0..2.0), rng.random_range(-1.5..1.5)])
        .collect();
    let y = x
        .iter()
        .map(|r| (r[1] > (3.0 * r[0]).sin()) != rng.random_bool(0.05))
        .collect();
    (x, y)
}

fn held_out_auc(m: &Klr, x: &[Vec<f64>], y: &[bool]) -> f64 {
    let p: Vec<f64> = x.iter().map(|r| m.probability(r)).collect();
    auc(&p, y).unwrap()
}

fn cfg(eta: f64, max_basis: usize) -> KlrConfig {
    KlrConfig {
        eta,
        max_basis,
        bandwidth: Bandwidth::MedianRelative(0.5),
        ..KlrConfig::default()
    }
}

#[test]
fn exact_and_subset_of_regressors_learn_a_nonlinear_boundary() {
    let (xt, yt) = ring(2000, 0.0, 99);
    let (x, y) = ring(300, 0.05, 1);
    let exact = Klr::fit(&x, &y, &cfg(0.05, 400)).unwrap();
    assert!(exact.report().exact && exact.report().converged);
    let a = held_out_auc(&exact, &xt, &yt);
    assert!(a > 0.95, "exact KLR AUC {a}");
    let (x, y) = ring(1200, 0.05, 2);
    for basis in [BasisSelection::default(), BasisSelection::RandomSubset] {
        let sor = Klr::fit(
            &x,
            &y,
            &KlrConfig {
                basis,
                ..cfg(0.05, 80)
            },
        )
        .unwrap();
        assert!(!sor.report().exact);
        assert_eq!(sor.weights().len(), 80);
        let a = held_out_auc(&sor, &xt, &yt);
        assert!(a > 0.95, "{basis:?} KLR AUC {a}");
    }
}

#[test]
fn objective_decreases_monotonically() {
    let (x, y) = wave(600, 3);
    for max_basis in [600, 100] {
        let m = Klr::fit(&x, &y, &cfg(1e-3, max_basis)).unwrap();
        let h = &m.report().objective_history;
        assert!(h.len() > 2, "Newton took {} steps", h.len() - 1);
        assert!(h.windows(2).all(|w| w[1] <= w[0]), "{h:?}");
        assert!(m.report().converged);
    }
}

#[test]
fn exact_gradient_vanishes_at_the_solution() {
    let (x, y) = ring(250, 0.1, 4);
    let eta = 0.02;
    let m = Klr::fit(&x, &y, &cfg(eta, 400)).unwrap();
    let (d, n) = (m.dim(), x.len());
    let inv = 1.0 / (2.0 * m.bandwidth().powi(2));
    let c = m.centres();
    let k = |i: usize, j: usize| gaussian(&c[i * d..(i + 1) * d], &c[j * d..(j + 1) * d], inv);
    // Gradient of paper D, Eq. 2 (+ bias) w.r.t. w: K(p − y) + 2ηKw; w.r.t. b: Σ(p − y).
    let resid: Vec<f64> = (0..n)
        .map(|i| m.probability(&x[i]) - f64::from(u8::from(y[i])))
        .collect();
    let w = m.weights();
    let (mut g2, mut scale2) = (0.0, 0.0);
    for i in 0..n {
        let kr: f64 = (0..n).map(|j| k(i, j) * resid[j]).sum();
        let kw: f64 = (0..n).map(|j| k(i, j) * w[j]).sum();
        g2 += (kr + 2.0 * eta * kw).powi(2);
        scale2 += kr * kr;
    }
    let gb: f64 = resid.iter().sum();
    assert!(scale2.sqrt() > 0.1, "the data term should be non-trivial");
    assert!(
        g2.sqrt() < 1e-6 * scale2.sqrt(),
        "|g_w| = {}, |K(p−y)| = {}",
        g2.sqrt(),
        scale2.sqrt()
    );
    assert!(gb.abs() < 1e-6, "g_b = {gb}");
}

#[test]
fn huge_eta_predicts_the_class_prior() {
    let (x, y) = ring(300, 0.0, 5);
    let prior = y.iter().filter(|&&v| v).count() as f64 / y.len() as f64;
    let m = Klr::fit(&x, &y, &cfg(1e9, 400)).unwrap();
    assert!((m.bias() - (prior / (1.0 - prior)).ln()).abs() < 1e-6);
    let (xt, _) = ring(50, 0.0, 6);
    for r in &xt {
        assert!((m.probability(r) - prior).abs() < 1e-6);
    }
}

#[test]
fn decision_in_raw_units_equals_standardised_kernel_sum() {
    let (x, y) = ring(700, 0.05, 7);
    let m = Klr::fit(&x, &y, &cfg(0.1, 50)).unwrap();
    let (d, inv) = (m.dim(), 1.0 / (2.0 * m.bandwidth().powi(2)));
    for r in x.iter().take(20) {
        let mut z = vec![0.0; d];
        m.standardiser().transform_into(r, &mut z).unwrap();
        let f: f64 = m
            .centres()
            .chunks_exact(d)
            .zip(m.weights())
            .map(|(c, w)| w * gaussian(&z, c, inv))
            .sum::<f64>()
            + m.bias();
        assert!((f - m.decision(r)).abs() < 1e-9 * (1.0 + f.abs()));
    }
    // Deterministic given the seed.
    assert_eq!(m, Klr::fit(&x, &y, &cfg(0.1, 50)).unwrap());
}

#[test]
fn cv_rejects_too_small_and_too_large_bandwidths() {
    let (x, y) = wave(500, 8);
    let (xt, yt) = wave(1000, 9);
    for metric in [CvMetric::LogLoss, CvMetric::Auc] {
        let cv = KlrCv::new(KlrCvConfig {
            bandwidth_factors: vec![0.01, 0.25, 20.0],
            etas: vec![1e-2, 1.0],
            metric,
            max_basis: 150,
            ..KlrCvConfig::default()
        });
        let r = cv.fit(&x, &y).unwrap();
        assert_eq!(r.best.bandwidth_factor, 0.25, "{metric:?}: {:?}", r.grid);
        assert_eq!(r.grid.len(), 6);
        assert!((r.model.bandwidth() - 0.25 * r.median_distance).abs() < 1e-12);
        let a = held_out_auc(&r.model, &xt, &yt);
        assert!(a > 0.9, "{metric:?}: held-out AUC {a}");
    }
}

#[test]
fn invalid_inputs_are_rejected() {
    let (x, y) = ring(20, 0.0, 10);
    assert!(matches!(
        Klr::fit(&x, &[true; 20], &cfg(1.0, 10)),
        Err(LearnerError::SingleClass(_))
    ));
    assert!(matches!(
        Klr::fit(&x, &y, &cfg(0.0, 10)),
        Err(LearnerError::InvalidParameter(_))
    ));
    assert!(matches!(
        Klr::fit(&x[..5], &y, &cfg(1.0, 10)),
        Err(LearnerError::Shape(_))
    ));
    let m = Klr::fit(&x, &y, &cfg(1.0, 10)).unwrap();
    assert!(m.probability(&[1.0]).is_nan());
    assert!(matches!(
        m.checked_probability(&[1.0]),
        Err(LearnerError::Shape(_))
    ));
    assert!(matches!(
        m.checked_probability(&[1.0, f64::NAN]),
        Err(LearnerError::NotFinite(_))
    ));
    let cv = KlrCv::new(KlrCvConfig {
        folds: 1,
        ..KlrCvConfig::default()
    });
    assert!(cv.fit(&x, &y).is_err());
}

/// Rough timings for paper D's scale; run with
/// `cargo test --release -p learners -- --ignored --nocapture timing`.
#[test]
#[ignore = "timing report, not a correctness test"]
fn timing_report() {
    let mut rng = SmallRng::seed_from_u64(11);
    let n = 1600;
    let x: Vec<Vec<f64>> = (0..n)
        .map(|_| (0..15).map(|_| rng.random_range(-1.0..1.0)).collect())
        .collect();
    let y: Vec<bool> = x
        .iter()
        .map(|r| {
            ((r[0] * r[1] + (2.0 * r[2]).sin() + 0.3 * r[3] * r[3]) > 0.1) != rng.random_bool(0.1)
        })
        .collect();
    let t = Instant::now();
    let m = Klr::fit(&x, &y, &KlrConfig::default()).unwrap();
    let fit = t.elapsed();
    let steps = m.report().objective_history.len() - 1;
    let t = Instant::now();
    let mut acc = 0.0;
    let calls = 20_000;
    for i in 0..calls {
        acc += m.probability(&x[i % n]);
    }
    let per_call = t.elapsed() / calls as u32;
    let t = Instant::now();
    let r = KlrCv::new(KlrCvConfig::default()).fit(&x, &y).unwrap();
    let cvt = t.elapsed();
    println!(
        "KLR fit 1600x15, 400 basis: {fit:?} ({steps} Newton steps, rank {}); probability(): {per_call:?}/call (sum {acc:.1}); \
         CV 5 folds x {} bandwidths x {} etas + refit: {cvt:?}, best {:?}",
        m.report().rank,
        r.grid.len() / 5,
        5,
        (r.best.bandwidth_factor, r.best.eta)
    );
}
