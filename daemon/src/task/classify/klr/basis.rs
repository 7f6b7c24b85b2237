//! Choice of the m basis points for the subset-of-regressors KLR approximation.

use crate::task::classify::kernel::sq_dist;
use rand::rngs::SmallRng;
use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

/// How the basis points c_j of a large-n KLR are chosen (ignored when n ≤ max_basis,
/// where every training point is a basis point and the model is exact).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum BasisSelection {
    /// k-means++ D² seeding (Arthur & Vassilvitskii 2007) followed by
    /// `lloyd_iterations` Lloyd refinements; spreads the centres over the data,
    /// which gives a better Nyström approximation than a random subset.
    KMeansPlusPlus {
        /// Lloyd iterations after seeding (0 keeps the seeded data points).
        lloyd_iterations: usize,
    },
    /// A seeded uniformly random subset of the training points.
    RandomSubset,
}

impl Default for BasisSelection {
    fn default() -> Self {
        Self::KMeansPlusPlus {
            lloyd_iterations: 3,
        }
    }
}

/// Returns `m` centres (row-major `m × d`) chosen from the `n × d` table `z`; needs m ≤ n.
pub(crate) fn choose_basis(
    z: &[f64],
    d: usize,
    m: usize,
    selection: BasisSelection,
    seed: u64,
) -> Vec<f64> {
    let n = z.len() / d;
    debug_assert!(m >= 1 && m <= n);
    let mut rng = SmallRng::seed_from_u64(seed);
    let row = |i: usize| &z[i * d..(i + 1) * d];
    match selection {
        BasisSelection::RandomSubset => {
            let mut idx = sample(&mut rng, n, m).into_vec();
            idx.sort_unstable();
            idx.iter().flat_map(|&i| row(i).iter().copied()).collect()
        }
        BasisSelection::KMeansPlusPlus { lloyd_iterations } => {
            let mut centres = Vec::with_capacity(m * d);
            centres.extend_from_slice(row(rng.random_range(0..n)));
            let mut d2: Vec<f64> = (0..n).map(|i| sq_dist(row(i), &centres[..d])).collect();
            for _ in 1..m {
                let total: f64 = d2.iter().sum();
                let pick = if total > 0.0 {
                    let mut u = rng.random::<f64>() * total;
                    d2.iter()
                        .position(|&w| {
                            u -= w;
                            u < 0.0
                        })
                        .unwrap_or(n - 1)
                } else {
                    // All points coincide with a centre already; any point will do.
                    rng.random_range(0..n)
                };
                let start = centres.len();
                centres.extend_from_slice(row(pick));
                for (i, v) in d2.iter_mut().enumerate() {
                    *v = v.min(sq_dist(row(i), &centres[start..start + d]));
                }
            }
            for _ in 0..lloyd_iterations {
                lloyd_step(z, d, &mut centres);
            }
            centres
        }
    }
}

/// One Lloyd iteration: move every centre to the mean of its nearest points
/// (a centre with no points keeps its position).
fn lloyd_step(z: &[f64], d: usize, centres: &mut [f64]) {
    let m = centres.len() / d;
    let mut sums = vec![0.0; m * d];
    let mut counts = vec![0usize; m];
    for x in z.chunks_exact(d) {
        let (best, _) = centres
            .chunks_exact(d)
            .map(|c| sq_dist(x, c))
            .enumerate()
            .fold(
                (0, f64::INFINITY),
                |acc, (j, v)| if v < acc.1 { (j, v) } else { acc },
            );
        counts[best] += 1;
        for (s, v) in sums[best * d..(best + 1) * d].iter_mut().zip(x) {
            *s += v;
        }
    }
    for j in 0..m {
        if counts[j] > 0 {
            for k in 0..d {
                centres[j * d + k] = sums[j * d + k] / counts[j] as f64;
            }
        }
    }
}
