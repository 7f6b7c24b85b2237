//! Gaussian (RBF) kernel helpers shared by KLR and the SVM.

use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

/// Squared Euclidean distance between two equally long slices.
#[inline]
pub fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Gaussian kernel in the bandwidth form of paper D (Section II-A):
/// K(x, y) = exp(−|x − y|² / (2h²)); `inv_two_h2` is 1/(2h²).
#[inline]
pub fn gaussian(a: &[f64], b: &[f64], inv_two_h2: f64) -> f64 {
    (-sq_dist(a, b) * inv_two_h2).exp()
}

/// Most distinct pairs examined by [`median_pairwise_distance`] before it
/// switches to a seeded random sample of pairs (the median is a robust scale
/// estimate, so a sample of half a million pairs is ample).
pub const MEDIAN_MAX_PAIRS: usize = 500_000;

/// Median Euclidean distance between distinct rows of a row-major `n × d`
/// table, the usual reference scale for a Gaussian bandwidth grid.
/// Returns 0 for fewer than two rows. Deterministic given `seed`.
pub fn median_pairwise_distance(z: &[f64], d: usize, seed: u64) -> f64 {
    let n = z.len().checked_div(d).unwrap_or(0);
    if n < 2 {
        return 0.0;
    }
    let row = |i: usize| &z[i * d..(i + 1) * d];
    let total = n * (n - 1) / 2;
    let mut dists: Vec<f64> = if total <= MEDIAN_MAX_PAIRS {
        let mut v = Vec::with_capacity(total);
        for i in 0..n {
            for j in 0..i {
                v.push(sq_dist(row(i), row(j)));
            }
        }
        v
    } else {
        let mut rng = SmallRng::seed_from_u64(seed);
        (0..MEDIAN_MAX_PAIRS)
            .map(|_| {
                let i = rng.random_range(0..n);
                let j = (i + rng.random_range(1..n)) % n;
                sq_dist(row(i), row(j))
            })
            .collect()
    };
    let mid = dists.len() / 2;
    let (_, m, _) = dists.select_nth_unstable_by(mid, f64::total_cmp);
    m.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_distance_of_points_on_a_line() {
        // Points 0,1,2,3: pair distances 1,1,1,2,2,3 → upper median (index 3) = 2.
        let z = [0.0, 1.0, 2.0, 3.0];
        assert_eq!(median_pairwise_distance(&z, 1, 0), 2.0);
        assert_eq!(median_pairwise_distance(&z[..1], 1, 0), 0.0);
        let k = gaussian(&[0.0, 0.0], &[3.0, 4.0], 1.0 / (2.0 * 25.0));
        assert!((k - (-0.5f64).exp()).abs() < 1e-15);
    }
}
