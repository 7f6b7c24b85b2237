//! k-means++ seeding (Arthur & Vassilvitskii 2007, "k-means++: the advantages of careful
//! seeding"): the first centre uniformly at random, each next one with probability
//! proportional to its squared distance to the nearest centre chosen so far.

use rand::Rng;

use crate::task::select::error::FeatureError;

/// Pick `k` seed rows of `x` (row-major `n × d`); returns their row indices.
///
/// Fails with [`FeatureError::TooFewDistinct`] when the data hold fewer than `k` distinct
/// points (every remaining point then coincides with a chosen centre).
pub fn kmeanspp_seeds<R: Rng + ?Sized>(
    x: &[f64],
    d: usize,
    k: usize,
    rng: &mut R,
) -> Result<Vec<usize>, FeatureError> {
    let n = x.len() / d;
    if k == 0 || n == 0 {
        return Err(FeatureError::Parameter(format!(
            "k-means++ needs k ≥ 1 and at least one point (k = {k}, n = {n})"
        )));
    }
    let row = |i: usize| &x[i * d..(i + 1) * d];
    let mut seeds = vec![rng.random_range(0..n)];
    let mut nearest: Vec<f64> = (0..n).map(|i| sq_dist(row(i), row(seeds[0]))).collect();
    while seeds.len() < k {
        let total: f64 = nearest.iter().sum();
        if total <= 0.0 {
            return Err(FeatureError::TooFewDistinct {
                distinct: seeds.len(),
                k,
            });
        }
        let mut target = rng.random::<f64>() * total;
        // Fallback to the last point with positive weight guards against rounding in the sum.
        let mut pick = nearest.iter().rposition(|&w| w > 0.0).unwrap_or(0);
        for (i, &w) in nearest.iter().enumerate() {
            if w > 0.0 && target < w {
                pick = i;
                break;
            }
            target -= w;
        }
        seeds.push(pick);
        for (i, w) in nearest.iter_mut().enumerate() {
            *w = w.min(sq_dist(row(i), row(pick)));
        }
    }
    Ok(seeds)
}

/// Squared Euclidean distance.
pub(crate) fn sq_dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand::rngs::SmallRng;

    use super::*;

    #[test]
    fn seeds_are_distinct_points_and_too_few_is_an_error() {
        let x = [0.0, 0.0, 0.0, 5.0, 5.0, 5.0, 9.0, 9.0];
        let mut rng = SmallRng::seed_from_u64(1);
        let mut s = kmeanspp_seeds(&x, 1, 3, &mut rng).unwrap();
        s.sort_unstable();
        let vals: Vec<f64> = s.iter().map(|&i| x[i]).collect();
        let mut uniq = vals.clone();
        uniq.dedup();
        assert_eq!(uniq.len(), 3, "{vals:?}");
        assert_eq!(
            kmeanspp_seeds(&x, 1, 4, &mut rng),
            Err(FeatureError::TooFewDistinct { distinct: 3, k: 4 })
        );
    }
}
