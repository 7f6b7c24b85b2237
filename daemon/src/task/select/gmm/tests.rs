use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, StandardNormal};

use super::*;

/// Samples from a known 2-D mixture with axis-aligned covariances.
fn mixture(n: usize, means: &[[f64; 2]], sds: &[[f64; 2]], weights: &[f64], seed: u64) -> Vec<f64> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut x = Vec::with_capacity(2 * n);
    for _ in 0..n {
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut j = weights.len() - 1;
        for (t, w) in weights.iter().enumerate() {
            acc += w;
            if u < acc {
                j = t;
                break;
            }
        }
        for a in 0..2 {
            let z: f64 = StandardNormal.sample(&mut rng);
            x.push(means[j][a] + sds[j][a] * z);
        }
    }
    x
}

#[test]
fn em_trace_never_decreases() {
    // Overlapping clusters so EM takes many iterations.
    let x = mixture(
        1500,
        &[[0.0, 0.0], [1.5, 0.5], [3.0, -1.0]],
        &[[1.0, 0.6], [0.7, 1.2], [1.0, 1.0]],
        &[0.3, 0.4, 0.3],
        11,
    );
    for seed in 0..4 {
        let mut rng = SmallRng::seed_from_u64(seed);
        let g = Gmm::fit(&x, 2, 4, 1, 500, 1e-12, &mut rng).unwrap();
        let t = g.trace();
        assert!(t.len() > 5, "too few iterations to test: {}", t.len());
        for w in t.windows(2) {
            assert!(
                w[1] >= w[0] - 1e-9 * w[0].abs(),
                "decrease {} -> {}",
                w[0],
                w[1]
            );
        }
        assert_eq!(g.log_likelihood(), *t.last().unwrap());
    }
}

#[test]
fn recovers_well_separated_clusters() {
    let means = [[-10.0, 0.0], [0.0, 10.0], [10.0, 0.0]];
    let weights = [0.2, 0.3, 0.5];
    let x = mixture(
        3000,
        &means,
        &[[1.0, 1.0], [0.5, 2.0], [1.5, 0.7]],
        &weights,
        3,
    );
    let mut rng = SmallRng::seed_from_u64(5);
    let g = Gmm::fit(&x, 2, 3, 5, 200, 1e-9, &mut rng).unwrap();
    let w = g.weights();
    for j in 0..3 {
        let m = g.mean(j).unwrap();
        assert!(
            (m[0] - means[j][0]).abs() < 0.15 && (m[1] - means[j][1]).abs() < 0.15,
            "{m:?}"
        );
        assert!((w[j] - weights[j]).abs() < 0.03, "{w:?}");
    }
    // Covariance of the second cluster ≈ diag(0.25, 4).
    let c = g.covariance(1).unwrap();
    assert!(
        (c[0] - 0.25).abs() < 0.05 && (c[3] - 4.0).abs() < 0.5 && c[1].abs() < 0.2,
        "{c:?}"
    );
    // MAP states follow the canonical (first-coordinate) order.
    assert_eq!(g.predict(&[-10.0, 0.0]).unwrap(), 0);
    assert_eq!(g.predict(&[0.0, 10.0]).unwrap(), 1);
    assert_eq!(g.predict(&[10.0, 0.0]).unwrap(), 2);
    let r = g.responsibilities(&[9.0, 0.5]).unwrap();
    assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-12 && r[2] > 0.999);
}

#[test]
fn one_component_is_sample_mean_and_covariance() {
    let x = mixture(400, &[[1.0, -2.0]], &[[2.0, 0.5]], &[1.0], 8);
    let n = 400.0;
    let mean = [
        x.iter().step_by(2).sum::<f64>() / n,
        x.iter().skip(1).step_by(2).sum::<f64>() / n,
    ];
    let mut cov = [0.0; 4];
    for p in x.chunks_exact(2) {
        for a in 0..2 {
            for b in 0..2 {
                cov[a * 2 + b] += (p[a] - mean[a]) * (p[b] - mean[b]) / n;
            }
        }
    }
    cov[0] += DEFAULT_REG;
    cov[3] += DEFAULT_REG;
    let mut rng = SmallRng::seed_from_u64(1);
    let g = Gmm::fit(&x, 2, 1, 2, 50, 1e-10, &mut rng).unwrap();
    let (m, c) = (g.mean(0).unwrap(), g.covariance(0).unwrap());
    for a in 0..2 {
        assert!((m[a] - mean[a]).abs() < 1e-12);
    }
    for t in 0..4 {
        assert!((c[t] - cov[t]).abs() < 1e-12, "{c:?} vs {cov:?}");
    }
    // log-density matches the closed-form bivariate normal.
    let det = cov[0] * cov[3] - cov[1] * cov[2];
    let p = [0.3, -1.0];
    let (u, v) = (p[0] - mean[0], p[1] - mean[1]);
    let q = (cov[3] * u * u - 2.0 * cov[1] * u * v + cov[0] * v * v) / det;
    let expect = -(2.0 * std::f64::consts::PI).ln() - 0.5 * det.ln() - 0.5 * q;
    assert!((g.log_density(&p).unwrap() - expect).abs() < 1e-10);
}

#[test]
fn degenerate_data_gives_error_or_valid_model() {
    let mut rng = SmallRng::seed_from_u64(2);
    // Two distinct points, each repeated: k = 2 is valid, k = 3 is not.
    let x: Vec<f64> = (0..100)
        .flat_map(|i| if i % 2 == 0 { [0.0, 0.0] } else { [1.0, 3.0] })
        .collect();
    let g = Gmm::fit(&x, 2, 2, 3, 100, 1e-8, &mut rng).unwrap();
    assert!(g.log_likelihood().is_finite());
    assert!(g.weights().iter().all(|w| (w - 0.5).abs() < 1e-9));
    assert!(g.log_density(&[0.5, 0.5]).unwrap().is_finite());
    assert_eq!(g.predict(&[1.0, 3.0]).unwrap(), 1);
    assert_eq!(
        Gmm::fit(&x, 2, 3, 3, 100, 1e-8, &mut rng),
        Err(FeatureError::TooFewDistinct { distinct: 2, k: 3 })
    );
    // All points identical with k = 1: covariance is reg·I, density finite.
    let same = vec![4.0; 20];
    let g1 = Gmm::fit(&same, 2, 1, 1, 10, 1e-8, &mut rng).unwrap();
    assert!((g1.covariance(0).unwrap()[0] - DEFAULT_REG).abs() < 1e-15);
    assert!(g1.log_density(&[4.0, 4.0]).unwrap().is_finite());
    // Fewer points than components.
    assert!(Gmm::fit(&[1.0, 2.0], 1, 3, 1, 10, 1e-8, &mut rng).is_err());
    // reg = 0 on a duplicate-only cluster: a clean error, not NaN.
    let p0 = GmmParams {
        k: 2,
        reg: 0.0,
        ..GmmParams::default()
    };
    assert!(matches!(
        Gmm::fit_with(&x, 2, &p0, &mut rng),
        Err(FeatureError::Numerical(_))
    ));
    // Bad shapes and values.
    assert!(matches!(
        Gmm::fit(&x[..5], 2, 1, 1, 10, 1e-8, &mut rng),
        Err(FeatureError::Shape { .. })
    ));
    assert!(g.predict(&[f64::NAN, 0.0]).is_err());
    assert!(g.log_density(&[1.0]).is_err());
}

#[test]
fn serde_roundtrip_and_validation() {
    let x = mixture(
        300,
        &[[0.0, 0.0], [5.0, 5.0]],
        &[[1.0, 1.0], [1.0, 1.0]],
        &[0.5, 0.5],
        4,
    );
    let mut rng = SmallRng::seed_from_u64(3);
    let g = Gmm::fit(&x, 2, 2, 2, 100, 1e-8, &mut rng).unwrap();
    let json = serde_json::to_string(&g).unwrap();
    let back: Gmm = serde_json::from_str(&json).unwrap();
    for p in x.chunks_exact(2).take(50) {
        assert_eq!(g.predict(p).unwrap(), back.predict(p).unwrap());
        assert!((g.log_density(p).unwrap() - back.log_density(p).unwrap()).abs() < 1e-9);
    }
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["components"][0]["cov"] = serde_json::json!([1.0, 2.0, 2.0, 1.0]); // indefinite
    assert!(serde_json::from_value::<Gmm>(v).is_err());
}
