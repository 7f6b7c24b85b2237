use faer::{Mat, Side};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use super::*;

/// Correlated 2-D-ish data in `d` dimensions: a few latent factors mixed linearly plus noise.
fn sample(n: usize, d: usize, seed: u64) -> Vec<f64> {
    let mut rng = SmallRng::seed_from_u64(seed);
    let mix: Vec<f64> = (0..3 * d).map(|_| rng.random_range(-2.0..2.0)).collect();
    let mut x = Vec::with_capacity(n * d);
    for _ in 0..n {
        let f: [f64; 3] = [
            rng.random_range(-3.0..3.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-0.3..0.3),
        ];
        for j in 0..d {
            let v: f64 = (0..3).map(|l| f[l] * mix[l * d + j]).sum();
            x.push(v + 5.0 + rng.random_range(-0.05..0.05));
        }
    }
    x
}

fn assert_close_up_to_sign(a: &[f64], b: &[f64], tol: f64) {
    let same: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let flip: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x + y).abs())
        .fold(0.0, f64::max);
    assert!(
        same.min(flip) < tol,
        "max deviation {} (tol {tol})",
        same.min(flip)
    );
}

#[test]
fn linear_kernel_matches_covariance_pca() {
    let (n, d, k) = (120, 5, 3);
    let x = sample(n, d, 1);
    let params = KpcaParams {
        kernel: Kernel::Linear,
        components: k,
        max_fit: n,
        seed: 0,
    };
    let kpca = Kpca::fit(&x, d, &params).unwrap();
    let proj = kpca.project(&x).unwrap();

    // Direct PCA: eigenvectors of the (1/n) covariance, scores = centred data · w.
    let mean: Vec<f64> = (0..d)
        .map(|j| (0..n).map(|i| x[i * d + j]).sum::<f64>() / n as f64)
        .collect();
    let cov = Mat::<f64>::from_fn(d, d, |a, b| {
        (0..n)
            .map(|i| (x[i * d + a] - mean[a]) * (x[i * d + b] - mean[b]))
            .sum::<f64>()
            / n as f64
    });
    let eig = cov.as_ref().self_adjoint_eigen(Side::Lower).unwrap();
    let new_points = sample(30, d, 99);
    for c in 0..k {
        let col = d - 1 - c;
        let w: Vec<f64> = (0..d).map(|j| eig.U()[(j, col)]).collect();
        let score = |p: &[f64]| -> f64 { (0..d).map(|j| (p[j] - mean[j]) * w[j]).sum() };
        let direct: Vec<f64> = x.chunks_exact(d).map(score).collect();
        let ours: Vec<f64> = (0..n).map(|i| proj[i * k + c]).collect();
        assert_close_up_to_sign(&ours, &direct, 1e-8);
        // KPCA eigenvalue = n · covariance eigenvalue.
        let lam = eig.S().column_vector()[col] * n as f64;
        assert!((kpca.eigenvalues()[c] - lam).abs() < 1e-8 * lam.max(1.0));
        // Out-of-sample points too (tests the test-centring).
        let newp = kpca.project(&new_points).unwrap();
        let ours_new: Vec<f64> = (0..30).map(|i| newp[i * k + c]).collect();
        let direct_new: Vec<f64> = new_points.chunks_exact(d).map(score).collect();
        // Sign must agree with the training sign.
        let sign = if (ours[0] - direct[0]).abs() < 1e-6 {
            1.0
        } else {
            -1.0
        };
        for (o, dn) in ours_new.iter().zip(&direct_new) {
            assert!((o - sign * dn).abs() < 1e-8, "{o} vs {}", sign * dn);
        }
    }
}

/// `project` is the out-of-sample path (test-centred kernel row), so this also checks that a
/// training point projected as a new point lands on its training score √λ_k · v_k.
#[test]
fn training_projection_is_sqrt_lambda_times_eigenvector() {
    let (n, d, k) = (60, 4, 3);
    let x = sample(n, d, 2);
    let params = KpcaParams {
        kernel: Kernel::Gaussian { bandwidth: None },
        components: k,
        max_fit: n,
        seed: 0,
    };
    let kpca = Kpca::fit(&x, d, &params).unwrap();
    let sigma = kpca.bandwidth().unwrap();
    // Independent construction of the centred Gram: H K H with H = I − 11ᵀ/n.
    let kmat = Mat::<f64>::from_fn(n, n, |i, j| {
        let s: f64 = (0..d).map(|t| (x[i * d + t] - x[j * d + t]).powi(2)).sum();
        (-s / (2.0 * sigma * sigma)).exp()
    });
    let h = Mat::<f64>::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) - 1.0 / n as f64);
    let centred = &h * &kmat * &h;
    let eig = centred.as_ref().self_adjoint_eigen(Side::Lower).unwrap();
    let proj = kpca.project(&x).unwrap();
    for c in 0..k {
        let col = n - 1 - c;
        let lam = eig.S().column_vector()[col];
        assert!((kpca.eigenvalues()[c] - lam).abs() < 1e-9 * lam.max(1.0));
        let expect: Vec<f64> = (0..n).map(|i| lam.sqrt() * eig.U()[(i, col)]).collect();
        let ours: Vec<f64> = (0..n).map(|i| proj[i * k + c]).collect();
        assert_close_up_to_sign(&ours, &expect, 1e-8);
    }
}

#[test]
fn eigenvalues_descend_and_explained_variance_is_a_fraction() {
    let x = sample(200, 6, 3);
    let params = KpcaParams {
        components: 5,
        ..KpcaParams::default()
    };
    let kpca = Kpca::fit(&x, 6, &params).unwrap();
    let ev = kpca.eigenvalues();
    assert!(ev.windows(2).all(|w| w[0] >= w[1]), "{ev:?}");
    assert!(ev[0] > 0.0);
    let ratio = kpca.explained_variance_ratio();
    let total: f64 = ratio.iter().sum();
    assert!(ratio.iter().all(|r| (0.0..=1.0).contains(r)));
    assert!(total > 0.0 && total <= 1.0 + 1e-12, "{total}");
    // Latent structure is three-factor, so the top component dominates.
    assert!(ratio[0] > ratio[4]);
}

#[test]
fn subset_fit_projects_all_points_and_is_seeded() {
    let (n, d) = (500, 3);
    let x = sample(n, d, 4);
    let params = KpcaParams {
        components: 2,
        max_fit: 100,
        seed: 7,
        ..KpcaParams::default()
    };
    let a = Kpca::fit(&x, d, &params).unwrap();
    let b = Kpca::fit(&x, d, &params).unwrap();
    assert_eq!(a, b, "same seed must give the same model");
    assert_eq!(a.fit_points(), 100);
    let p = a.project(&x).unwrap();
    assert_eq!(p.len(), n * 2);
    assert!(p.iter().all(|v| v.is_finite()));
    // A different seed picks a different subset, hence a different basis.
    let c = Kpca::fit(&x, d, &KpcaParams { seed: 8, ..params }).unwrap();
    assert_ne!(a.basis, c.basis);
}

#[test]
fn serde_roundtrip_preserves_projection() {
    let x = sample(80, 3, 5);
    let kpca = Kpca::fit(&x, 3, &KpcaParams::default()).unwrap();
    let json = serde_json::to_string(&kpca).unwrap();
    let back: Kpca = serde_json::from_str(&json).unwrap();
    let (a, b) = (kpca.project(&x).unwrap(), back.project(&x).unwrap());
    assert!(a.iter().zip(&b).all(|(p, q)| (p - q).abs() < 1e-12));
    // A truncated buffer in the file is an error, not a later panic.
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["alpha_sums"].as_array_mut().unwrap().pop();
    assert!(serde_json::from_value::<Kpca>(v).is_err());
}

#[test]
fn bad_inputs_are_errors() {
    let x = sample(10, 3, 6);
    let p = KpcaParams::default();
    assert!(matches!(
        Kpca::fit(&x[..29], 3, &p),
        Err(FeatureError::Shape { .. })
    ));
    assert!(matches!(Kpca::fit(&[], 3, &p), Err(FeatureError::Empty(_))));
    let mut nan = x.clone();
    nan[4] = f64::NAN;
    assert_eq!(Kpca::fit(&nan, 3, &p), Err(FeatureError::NonFinite(4)));
    let too_many = KpcaParams {
        components: 11,
        ..p
    };
    assert!(matches!(
        Kpca::fit(&x, 3, &too_many),
        Err(FeatureError::Parameter(_))
    ));
    let same = vec![1.0; 30];
    assert!(matches!(
        Kpca::fit(&same, 3, &p),
        Err(FeatureError::Parameter(_))
    ));
    let kpca = Kpca::fit(&x, 3, &p).unwrap();
    let mut out = [0.0; 2];
    assert!(kpca.project_into(&[1.0, 2.0], &mut out).is_err());
    assert!(kpca.project_into(&[1.0, 2.0, 3.0], &mut [0.0; 3]).is_err());
}
