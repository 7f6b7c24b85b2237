//! Kernel two-sample test (Gretton et al., "A Kernel Two-Sample Test", JMLR 13, 2012) on sets
//! of 2-D principal-curvature samples, with Gaussian kernel `k(x,y) = exp(−|x−y|²/(2σ²))`
//! (Björkman et al. use σ = 0.25).

use crate::special::gamma::gamma_q;

/// Gaussian kernel value for 2-D points; `inv` = 1/(2σ²).
fn kernel(x: &[f64; 2], y: &[f64; 2], inv: f64) -> f64 {
    let (dx, dy) = (x[0] - y[0], x[1] - y[1]);
    (-(dx * dx + dy * dy) * inv).exp()
}

/// Sum of `k(x_i, y_j)` over all pairs.
fn cross_sum(a: &[[f64; 2]], b: &[[f64; 2]], inv: f64) -> f64 {
    a.iter()
        .map(|x| b.iter().map(|y| kernel(x, y, inv)).sum::<f64>())
        .sum()
}

/// `Σ_{i≠j} k(x_i, x_j)` within one sample (each pair once, doubled): the part of
/// [`mmd_squared`] that depends on one sample only, so a sample compared with many others
/// computes it once ([`mmd_squared_with`]). NaN if `sigma` is not positive.
pub fn within_sum(a: &[[f64; 2]], sigma: f64) -> f64 {
    if sigma.is_nan() || sigma <= 0.0 {
        return f64::NAN;
    }
    let inv = 1.0 / (2.0 * sigma * sigma);
    let upper: f64 = (0..a.len())
        .map(|i| {
            a[i + 1..]
                .iter()
                .map(|y| kernel(&a[i], y, inv))
                .sum::<f64>()
        })
        .sum();
    2.0 * upper
}

/// Unbiased MMD² (Gretton et al. 2012, Eq. 3):
/// `1/(m(m−1)) Σ_{i≠j} k(x_i,x_j) + 1/(n(n−1)) Σ_{i≠j} k(y_i,y_j) − 2/(mn) Σ_{i,j} k(x_i,y_j)`.
///
/// Can be slightly negative when both sets come from the same distribution. Returns NaN if
/// either set has fewer than two samples or `sigma` is not positive. Cost O((m+n)²).
pub fn mmd_squared(a: &[[f64; 2]], b: &[[f64; 2]], sigma: f64) -> f64 {
    mmd_squared_with(a, within_sum(a, sigma), b, within_sum(b, sigma), sigma)
}

/// [`mmd_squared`] with each sample's [`within_sum`] given (`kaa` for `a`, `kbb` for `b`):
/// only the cross term is computed, O(mn).
pub fn mmd_squared_with(a: &[[f64; 2]], kaa: f64, b: &[[f64; 2]], kbb: f64, sigma: f64) -> f64 {
    let (m, n) = (a.len() as f64, b.len() as f64);
    if a.len() < 2 || b.len() < 2 || sigma.is_nan() || sigma <= 0.0 {
        return f64::NAN;
    }
    let inv = 1.0 / (2.0 * sigma * sigma);
    let kxy = cross_sum(a, b, inv);
    kaa / (m * (m - 1.0)) + kbb / (n * (n - 1.0)) - 2.0 * kxy / (m * n)
}

/// Soft similarity in `[0, 1]`: the approximate p-value of the kernel two-sample test.
///
/// Statistic: the biased `MMD²_b = |μ̂_a − μ̂_b|²` in the RKHS. Under H0 (same distribution)
/// it is asymptotically `c·Σ_l λ_l χ²_1` with `c = 1/m + 1/n` and `λ_l` the eigenvalues of
/// the centred kernel covariance operator (Gretton et al., "A Fast, Consistent Kernel
/// Two-Sample Test", NIPS 2009), hence
/// `E = c·Σλ` and `Var = 2c²·Σλ²`. Both are estimated from the centred pooled Gram matrix
/// `H K H` (`Σλ = tr(HKH)/N`, `Σλ² = ‖HKH‖²_F/N²`), and the null is moment-matched by a
/// Gamma distribution, as in the Gamma test of Gretton et al. (2012) but valid for
/// `m ≠ n` and without their paired-diagonal mean estimate. The result is
/// `P(null ≥ observed)`: identical sets give exactly 1, clearly different distributions go
/// to 0, and two samples of one distribution give a value roughly uniform on `[0, 1]`
/// (mean ½) — a graded, scale-free "soft decision" with no extra temperature parameter.
///
/// Returns NaN if a set is empty or `sigma` is not positive. Cost O((m+n)²) time and memory.
pub fn similarity(a: &[[f64; 2]], b: &[[f64; 2]], sigma: f64) -> f64 {
    if a.is_empty() || b.is_empty() || sigma.is_nan() || sigma <= 0.0 {
        return f64::NAN;
    }
    let inv = 1.0 / (2.0 * sigma * sigma);
    let (m, n) = (a.len(), b.len());
    let z: Vec<&[f64; 2]> = a.iter().chain(b).collect();
    let big_n = z.len();
    let mut k = vec![0.0; big_n * big_n];
    for i in 0..big_n {
        for j in i..big_n {
            let v = kernel(z[i], z[j], inv);
            k[i * big_n + j] = v;
            k[j * big_n + i] = v;
        }
    }
    let block = |r: std::ops::Range<usize>, c: std::ops::Range<usize>| -> f64 {
        r.map(|i| {
            k[i * big_n + c.start..i * big_n + c.end]
                .iter()
                .sum::<f64>()
        })
        .sum()
    };
    let (mf, nf) = (m as f64, n as f64);
    let stat = block(0..m, 0..m) / (mf * mf) + block(m..big_n, m..big_n) / (nf * nf)
        - 2.0 * block(0..m, m..big_n) / (mf * nf);

    // Centring: (HKH)_ij = K_ij − r_i − r_j + g with row means r and grand mean g.
    let nn = big_n as f64;
    let r: Vec<f64> = k
        .chunks_exact(big_n)
        .map(|row| row.iter().sum::<f64>() / nn)
        .collect();
    let g = r.iter().sum::<f64>() / nn;
    let mut frob = 0.0;
    for (i, row) in k.chunks_exact(big_n).enumerate() {
        frob += row
            .iter()
            .zip(&r)
            .map(|(kij, rj)| (kij - r[i] - rj + g).powi(2))
            .sum::<f64>();
    }
    let c = 1.0 / mf + 1.0 / nf;
    let mean = c * (1.0 - g);
    let var = 2.0 * c * c * frob / (nn * nn);
    if mean <= 1e-300 || var <= 1e-300 {
        // All pooled points coincide (zero kernel spread): the sets are indistinguishable.
        return 1.0;
    }
    let (shape, scale) = (mean * mean / var, var / mean);
    gamma_q(shape, stat.max(0.0) / scale)
}

/// Pairwise [`similarity`] of all sets: symmetric, ones on the diagonal.
pub fn similarity_matrix(sets: &[Vec<[f64; 2]>], sigma: f64) -> Vec<Vec<f64>> {
    let n = sets.len();
    let mut s = vec![vec![1.0; n]; n];
    for i in 0..n {
        for j in i + 1..n {
            let v = similarity(&sets[i], &sets[j], sigma);
            s[i][j] = v;
            s[j][i] = v;
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::touch::test_rng::TestRng as Rng;

    trait Samples {
        fn set(&mut self, n: usize, shift: f64) -> Vec<[f64; 2]>;
    }

    impl Samples for Rng {
        /// n samples of N((shift, 0), 0.3² I), a stand-in for curvature pairs.
        fn set(&mut self, n: usize, shift: f64) -> Vec<[f64; 2]> {
            (0..n)
                .map(|_| [shift + 0.3 * self.normal(), 0.3 * self.normal()])
                .collect()
        }
    }

    const SIGMA: f64 = 0.25;

    #[test]
    fn mmd_near_zero_for_same_distribution() {
        let mut rng = Rng::new(1);
        let (a, b) = (rng.set(300, 0.0), rng.set(250, 0.0));
        assert!(mmd_squared(&a, &b, SIGMA).abs() < 5e-3);
    }

    #[test]
    fn mmd_equals_the_three_double_sums_of_its_definition() {
        let mut rng = Rng::new(3);
        let (a, b) = (rng.set(40, 0.0), rng.set(30, 0.4));
        let k = |x: &[f64; 2], y: &[f64; 2]| {
            (-((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)) / (2.0 * SIGMA * SIGMA)).exp()
        };
        let off_diagonal = |s: &[[f64; 2]]| -> f64 {
            let mut sum = 0.0;
            for (i, x) in s.iter().enumerate() {
                for (j, y) in s.iter().enumerate() {
                    if i != j {
                        sum += k(x, y);
                    }
                }
            }
            sum
        };
        let cross: f64 = a
            .iter()
            .map(|x| b.iter().map(|y| k(x, y)).sum::<f64>())
            .sum();
        let (m, n) = (40.0, 30.0);
        let direct = off_diagonal(&a) / (m * (m - 1.0)) + off_diagonal(&b) / (n * (n - 1.0))
            - 2.0 * cross / (m * n);
        assert!((within_sum(&a, SIGMA) - off_diagonal(&a)).abs() < 1e-10);
        assert!((mmd_squared(&a, &b, SIGMA) - direct).abs() < 1e-12);
        let (kaa, kbb) = (within_sum(&a, SIGMA), within_sum(&b, SIGMA));
        assert_eq!(
            mmd_squared_with(&a, kaa, &b, kbb, SIGMA),
            mmd_squared(&a, &b, SIGMA)
        );
    }

    #[test]
    fn mmd_grows_with_shift_and_is_symmetric() {
        let mut rng = Rng::new(2);
        let a = rng.set(200, 0.0);
        let mut last = mmd_squared(&a, &rng.set(200, 0.0), SIGMA);
        for shift in [0.1, 0.3, 0.6, 1.2] {
            let b = rng.set(200, shift);
            let v = mmd_squared(&a, &b, SIGMA);
            assert!(v > last && v > 0.005, "shift {shift}: {v} <= {last}");
            assert!((v - mmd_squared(&b, &a, SIGMA)).abs() < 1e-12);
            last = v;
        }
        assert!(mmd_squared(&a[..1], &a, SIGMA).is_nan());
    }

    #[test]
    fn similarity_is_one_for_identical_and_decreases_with_shift() {
        let mut rng = Rng::new(3);
        let a = rng.set(200, 0.0);
        assert_eq!(similarity(&a, &a, SIGMA), 1.0);
        let mut last = 1.0;
        for shift in [0.05, 0.1, 0.2, 0.4] {
            let v = similarity(&a, &rng.set(200, shift), SIGMA);
            assert!((0.0..=last).contains(&v), "shift {shift}: {v} > {last}");
            last = v;
        }
        assert!(last < 1e-6);
        assert!(similarity(&[], &a, SIGMA).is_nan());
    }

    #[test]
    fn similarity_is_calibrated_under_null() {
        // p-values of a calibrated test are ~U(0,1) when both sets share a distribution.
        let mut rng = Rng::new(4);
        let p: Vec<f64> = (0..40)
            .map(|_| similarity(&rng.set(120, 0.0), &rng.set(150, 0.0), SIGMA))
            .collect();
        let mean = p.iter().sum::<f64>() / p.len() as f64;
        let small = p.iter().filter(|&&v| v < 0.05).count();
        assert!((0.35..0.65).contains(&mean), "mean p {mean}");
        assert!(small <= 6, "{small} of 40 below 0.05");
    }

    #[test]
    fn matrix_is_symmetric_with_unit_diagonal() {
        let mut rng = Rng::new(5);
        let sets = vec![rng.set(80, 0.0), rng.set(90, 0.05), rng.set(70, 1.0)];
        let s = similarity_matrix(&sets, SIGMA);
        for (i, row) in s.iter().enumerate() {
            assert_eq!(row[i], 1.0);
            for (j, &v) in row.iter().enumerate() {
                assert_eq!(v, s[j][i]);
                assert!((0.0..=1.0).contains(&v));
            }
        }
        assert!(s[0][2] < 1e-6 && s[0][1] > 0.01);
    }

    #[test]
    fn incomplete_gamma_matches_known_values() {
        // Q(1, x) = e^{−x}; Q(½, x) = erfc(√x); Q(3, 2) = 5e^{−2}.
        assert!((gamma_q(1.0, 0.7) - (-0.7f64).exp()).abs() < 1e-12);
        assert!((gamma_q(1.0, 5.0) - (-5.0f64).exp()).abs() < 1e-12);
        assert!((gamma_q(0.5, 1.0) - 0.157_299_207_050_285_1).abs() < 1e-12);
        assert!((gamma_q(3.0, 2.0) - 5.0 * (-2.0f64).exp()).abs() < 1e-12);
    }
}
