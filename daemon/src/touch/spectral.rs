//! Spectral embedding (Ng, Jordan & Weiss, "On Spectral Clustering", NIPS 2001), k-means,
//! and scores for checking how well object categories are separated.

use faer::{Mat, Side};
use thiserror::Error;

/// Errors of [`spectral_embedding`] and [`kmeans`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SpectralError {
    /// No rows / points were given.
    #[error("empty input")]
    Empty,
    /// Row `row` has `len` entries, expected `expected`.
    #[error("row {row} has {len} entries, expected {expected}")]
    Ragged {
        /// Offending row.
        row: usize,
        /// Its length.
        len: usize,
        /// Required length.
        expected: usize,
    },
    /// An entry is NaN or infinite.
    #[error("non-finite value")]
    NonFinite,
    /// The similarity matrix has a negative entry or is not symmetric.
    #[error("similarity must be symmetric and non-negative (entry {0},{1})")]
    InvalidSimilarity(usize, usize),
    /// Item `0` has zero similarity to every other item, so D^{-1/2} is undefined.
    #[error("item {0} is isolated (zero degree)")]
    Isolated(usize),
    /// Requested `requested` embedding dimensions or clusters, but only `available` exist.
    #[error("requested {requested}, but must be between 1 and {available}")]
    BadCount {
        /// Requested dimensions / clusters.
        requested: usize,
        /// Upper bound (number of items).
        available: usize,
    },
    /// The symmetric eigen-solver did not converge.
    #[error("eigendecomposition failed")]
    Eigen,
}

/// Rows of the Ng–Jordan–Weiss embedding: with `A` the similarity with zeroed diagonal and
/// `D` its degree matrix, take the eigenvectors of the `dims` largest eigenvalues of
/// `L = D^{-1/2} A D^{-1/2}` as columns and normalise every row to unit length (all-zero
/// rows stay zero). Row `i` embeds item `i`; eigenvector signs are arbitrary.
///
/// Ng et al. use `dims` = number of clusters. Fewer dims (Björkman et al. plot 2-D for three
/// classes) can merge clusters whose eigenvalues are nearly equal, e.g. equally similar blocks.
pub fn spectral_embedding(
    similarity: &[Vec<f64>],
    dims: usize,
) -> Result<Vec<Vec<f64>>, SpectralError> {
    let n = similarity.len();
    check_rows(similarity, n)?;
    if dims == 0 || dims > n {
        return Err(SpectralError::BadCount {
            requested: dims,
            available: n,
        });
    }
    for (i, row) in similarity.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            // Symmetry up to rounding; asymmetric input would make L non-self-adjoint.
            if v < 0.0 || (v - similarity[j][i]).abs() > 1e-9 * (1.0 + v.abs()) {
                return Err(SpectralError::InvalidSimilarity(i, j));
            }
        }
    }
    let inv_sqrt_deg = similarity
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let d: f64 = row
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, v)| v)
                .sum();
            if d > 0.0 {
                Ok(1.0 / d.sqrt())
            } else {
                Err(SpectralError::Isolated(i))
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let l = Mat::from_fn(n, n, |i, j| {
        if i == j {
            0.0
        } else {
            inv_sqrt_deg[i] * similarity[i][j] * inv_sqrt_deg[j]
        }
    });
    let evd = l
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| SpectralError::Eigen)?;
    let u = evd.U(); // eigenvalues ascending: the largest are the last columns
    Ok((0..n)
        .map(|i| {
            let mut row: Vec<f64> = (0..dims).map(|c| u[(i, n - 1 - c)]).collect();
            let norm = row.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm > 0.0 {
                row.iter_mut().for_each(|x| *x /= norm);
            }
            row
        })
        .collect())
}

/// Checks that `rows` is non-empty, rectangular with `width` columns, and finite.
fn check_rows(rows: &[Vec<f64>], width: usize) -> Result<(), SpectralError> {
    if rows.is_empty() || width == 0 {
        return Err(SpectralError::Empty);
    }
    for (row, r) in rows.iter().enumerate() {
        if r.len() != width {
            return Err(SpectralError::Ragged {
                row,
                len: r.len(),
                expected: width,
            });
        }
        if !r.iter().all(|v| v.is_finite()) {
            return Err(SpectralError::NonFinite);
        }
    }
    Ok(())
}

/// Result of [`kmeans`].
#[derive(Debug, Clone, PartialEq)]
pub struct KMeans {
    /// One centroid per cluster.
    pub centroids: Vec<Vec<f64>>,
    /// Cluster index of every point.
    pub labels: Vec<usize>,
    /// Sum of squared distances of points to their centroids.
    pub inertia: f64,
}

/// Seeded random numbers for k-means++ (rand's SmallRng: reproducible from the seed).
struct SplitMix(rand::rngs::SmallRng);

impl SplitMix {
    fn new(seed: u64) -> Self {
        Self(rand::SeedableRng::seed_from_u64(seed))
    }

    fn next_f64(&mut self) -> f64 {
        rand::Rng::random(&mut self.0)
    }
}

fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Index and squared distance of the centroid nearest to `p`.
fn nearest(p: &[f64], centroids: &[Vec<f64>]) -> (usize, f64) {
    centroids
        .iter()
        .map(|c| dist2(p, c))
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |best, (i, d)| if d < best.1 { (i, d) } else { best },
        )
}

/// k-means: k-means++ seeding (Arthur & Vassilvitskii 2007) then Lloyd iterations until the
/// labels stop changing; the run with the lowest inertia out of `restarts` (≥ 1) is returned.
/// Deterministic for a given `seed`.
pub fn kmeans(
    points: &[Vec<f64>],
    k: usize,
    restarts: usize,
    seed: u64,
) -> Result<KMeans, SpectralError> {
    let dim = points.first().map_or(0, Vec::len);
    check_rows(points, dim)?;
    if k == 0 || k > points.len() {
        return Err(SpectralError::BadCount {
            requested: k,
            available: points.len(),
        });
    }
    let mut rng = SplitMix::new(seed);
    let mut best: Option<KMeans> = None;
    for _ in 0..restarts.max(1) {
        let run = lloyd(points, seed_plus_plus(points, k, &mut rng));
        if best.as_ref().is_none_or(|b| run.inertia < b.inertia) {
            best = Some(run);
        }
    }
    best.ok_or(SpectralError::Empty)
}

/// k-means++: each new centre is drawn with probability ∝ squared distance to the nearest
/// chosen centre.
fn seed_plus_plus(points: &[Vec<f64>], k: usize, rng: &mut SplitMix) -> Vec<Vec<f64>> {
    let n = points.len();
    let first = ((rng.next_f64() * n as f64) as usize).min(n - 1);
    let mut centroids = vec![points[first].clone()];
    let mut d2: Vec<f64> = points.iter().map(|p| dist2(p, &points[first])).collect();
    while centroids.len() < k {
        let total: f64 = d2.iter().sum();
        let pick = if total > 0.0 {
            let mut r = rng.next_f64() * total;
            d2.iter()
                .position(|&d| {
                    r -= d;
                    r < 0.0
                })
                // Rounding can leave r ≥ 0 after the last term: take the farthest point.
                .unwrap_or_else(|| argmax(&d2))
        } else {
            centroids.len() // all points coincide with centres: any distinct index works
        };
        centroids.push(points[pick].clone());
        for (d, p) in d2.iter_mut().zip(points) {
            *d = d.min(dist2(p, &points[pick]));
        }
    }
    centroids
}

fn argmax(v: &[f64]) -> usize {
    v.iter()
        .enumerate()
        .fold(0, |b, (i, &x)| if x > v[b] { i } else { b })
}

/// Lloyd iterations; an emptied cluster is re-seeded with the point farthest from its centre.
fn lloyd(points: &[Vec<f64>], mut centroids: Vec<Vec<f64>>) -> KMeans {
    let (k, dim) = (centroids.len(), centroids[0].len());
    let mut labels = vec![usize::MAX; points.len()];
    for _ in 0..300 {
        let mut changed = false;
        let mut d2 = Vec::with_capacity(points.len());
        for (p, l) in points.iter().zip(labels.iter_mut()) {
            let (c, d) = nearest(p, &centroids);
            changed |= *l != c;
            *l = c;
            d2.push(d);
        }
        if !changed {
            break;
        }
        let mut sums = vec![vec![0.0; dim]; k];
        let mut counts = vec![0usize; k];
        for (p, &l) in points.iter().zip(&labels) {
            counts[l] += 1;
            sums[l].iter_mut().zip(p).for_each(|(s, x)| *s += x);
        }
        for c in 0..k {
            if counts[c] == 0 {
                let far = argmax(&d2);
                centroids[c] = points[far].clone();
                d2[far] = 0.0;
            } else {
                centroids[c] = sums[c].iter().map(|s| s / counts[c] as f64).collect();
            }
        }
    }
    let inertia = points
        .iter()
        .zip(&labels)
        .map(|(p, &l)| dist2(p, &centroids[l]))
        .sum();
    KMeans {
        centroids,
        labels,
        inertia,
    }
}

/// Adjusted Rand index (Hubert & Arabie 1985) between two labellings of the same items:
/// 1 for identical partitions up to relabelling, ≈ 0 in expectation for independent random
/// ones. As in scikit-learn, two trivial partitions (one cluster each, or all singletons)
/// score 1. Returns NaN if the lengths differ or the input is empty.
pub fn adjusted_rand_index(a: &[usize], b: &[usize]) -> f64 {
    if a.len() != b.len() || a.is_empty() {
        return f64::NAN;
    }
    let comb2 = |x: usize| (x * x.saturating_sub(1)) as f64 / 2.0;
    let mut table = std::collections::HashMap::new();
    let (mut rows, mut cols) = (
        std::collections::HashMap::new(),
        std::collections::HashMap::new(),
    );
    for (&x, &y) in a.iter().zip(b) {
        *table.entry((x, y)).or_insert(0usize) += 1;
        *rows.entry(x).or_insert(0usize) += 1;
        *cols.entry(y).or_insert(0usize) += 1;
    }
    let index: f64 = table.values().map(|&c| comb2(c)).sum();
    let sa: f64 = rows.values().map(|&c| comb2(c)).sum();
    let sb: f64 = cols.values().map(|&c| comb2(c)).sum();
    let expected = sa * sb / comb2(a.len()).max(1.0);
    let max = 0.5 * (sa + sb);
    if max == expected {
        return 1.0;
    }
    (index - expected) / (max - expected)
}

/// Mean distance over off-diagonal pairs of the same class divided by the mean over pairs of
/// different classes (Björkman et al.'s separation score; < 1 means classes are compact).
/// Returns NaN if shapes disagree or either kind of pair is missing.
pub fn within_between_quotient(distances: &[Vec<f64>], classes: &[usize]) -> f64 {
    let n = classes.len();
    if distances.len() != n || distances.iter().any(|r| r.len() != n) {
        return f64::NAN;
    }
    let (mut w, mut nw, mut b, mut nb) = (0.0, 0usize, 0.0, 0usize);
    for (i, row) in distances.iter().enumerate() {
        for (j, &d) in row.iter().enumerate().filter(|&(j, _)| j != i) {
            if classes[i] == classes[j] {
                (w, nw) = (w + d, nw + 1);
            } else {
                (b, nb) = (b + d, nb + 1);
            }
        }
    }
    if nw == 0 || nb == 0 {
        return f64::NAN;
    }
    (w / nw as f64) / (b / nb as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block_similarity(sizes: &[usize], seed: u64) -> (Vec<Vec<f64>>, Vec<usize>) {
        let truth: Vec<usize> = sizes
            .iter()
            .enumerate()
            .flat_map(|(c, &s)| vec![c; s])
            .collect();
        let n = truth.len();
        let mut rng = SplitMix::new(seed);
        let mut s = vec![vec![1.0; n]; n];
        for i in 0..n {
            for j in i + 1..n {
                let base = if truth[i] == truth[j] { 0.7 } else { 0.05 };
                let v = base + 0.2 * rng.next_f64();
                (s[i][j], s[j][i]) = (v, v);
            }
        }
        (s, truth)
    }

    #[test]
    fn embedding_and_kmeans_recover_blocks() {
        for seed in 0..10 {
            let (s, truth) = block_similarity(&[3, 4, 3], seed);
            let emb = spectral_embedding(&s, 3).unwrap();
            assert!(
                emb.iter()
                    .all(|r| (r.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9)
            );
            let km = kmeans(&emb, 3, 10, seed).unwrap();
            assert_eq!(adjusted_rand_index(&km.labels, &truth), 1.0, "seed {seed}");
        }
    }

    #[test]
    fn ari_properties() {
        let a = [0, 0, 0, 1, 1, 1, 2, 2, 2];
        assert_eq!(adjusted_rand_index(&a, &[5, 5, 5, 0, 0, 0, 9, 9, 9]), 1.0);
        let mut rng = SplitMix::new(7);
        let truth: Vec<usize> = (0..600).map(|i| i % 3).collect();
        let mean = (0..20)
            .map(|_| {
                let random: Vec<usize> =
                    (0..600).map(|_| (rng.next_f64() * 3.0) as usize).collect();
                adjusted_rand_index(&truth, &random)
            })
            .sum::<f64>()
            / 20.0;
        assert!(mean.abs() < 0.01, "mean ARI {mean}");
        assert!(adjusted_rand_index(&a, &a[..3]).is_nan());
    }

    #[test]
    fn quotient_separates_classes() {
        // 1-D points: three tight groups far apart.
        let mut rng = SplitMix::new(3);
        let (x, classes): (Vec<f64>, Vec<usize>) = (0..60)
            .map(|i| ((i % 3) as f64 * 10.0 + rng.next_f64(), i % 3))
            .unzip();
        let d: Vec<Vec<f64>> = x
            .iter()
            .map(|a| x.iter().map(|b| (a - b).abs()).collect())
            .collect();
        assert!(within_between_quotient(&d, &classes) < 0.1);
        let random: Vec<usize> = (0..60).map(|_| (rng.next_f64() * 3.0) as usize).collect();
        assert!((within_between_quotient(&d, &random) - 1.0).abs() < 0.15);
        assert!(within_between_quotient(&d, &classes[..5]).is_nan());
    }

    #[test]
    fn rejects_bad_input() {
        use SpectralError as E;
        assert_eq!(spectral_embedding(&[], 2), Err(E::Empty));
        let ragged = vec![vec![1.0, 0.5], vec![0.5]];
        assert!(matches!(
            spectral_embedding(&ragged, 1),
            Err(E::Ragged { row: 1, .. })
        ));
        let sq = vec![vec![1.0, 0.5], vec![0.5, 1.0]];
        assert!(matches!(
            spectral_embedding(&sq, 3),
            Err(E::BadCount { .. })
        ));
        let asym = vec![vec![1.0, 0.5], vec![0.4, 1.0]];
        assert_eq!(
            spectral_embedding(&asym, 1),
            Err(E::InvalidSimilarity(0, 1))
        );
        let iso = vec![vec![1.0, 0.0], vec![0.0, 1.0]];
        assert_eq!(spectral_embedding(&iso, 1), Err(E::Isolated(0)));
        let pts = vec![vec![0.0], vec![1.0]];
        assert!(matches!(kmeans(&pts, 3, 1, 0), Err(E::BadCount { .. })));
        assert!(matches!(kmeans(&pts, 0, 1, 0), Err(E::BadCount { .. })));
        assert_eq!(kmeans(&[], 1, 1, 0), Err(E::Empty));
        assert_eq!(kmeans(&[vec![f64::NAN]], 1, 1, 0), Err(E::NonFinite));
    }

    #[test]
    fn kmeans_is_deterministic_and_handles_duplicates() {
        let pts: Vec<Vec<f64>> = (0..30)
            .map(|i| vec![(i % 3) as f64 * 5.0, (i % 7) as f64 * 0.1])
            .collect();
        let a = kmeans(&pts, 3, 5, 42).unwrap();
        assert_eq!(a, kmeans(&pts, 3, 5, 42).unwrap());
        let truth: Vec<usize> = (0..30).map(|i| i % 3).collect();
        assert_eq!(adjusted_rand_index(&a.labels, &truth), 1.0);
        let same = vec![vec![1.0, 1.0]; 5];
        assert_eq!(kmeans(&same, 2, 2, 0).unwrap().inertia, 0.0);
    }
}
