//! Kernel PCA (Schölkopf, Smola & Müller 1998, "Nonlinear component analysis as a kernel
//! eigenvalue problem"), used per high-dimensional variable in paper D, Sec. V-1 (e.g. iG
//! 30 → 5, fcon 7 → 2, pG 9 → 3) before the Gaussian-mixture discretisation of Eq. 4.
//!
//! The eigenbasis is learned on at most [`KpcaParams::max_fit`] training points (a seeded
//! random subset when there are more): the Gram matrix is `m × m`, so its eigendecomposition
//! costs O(m³) and m = 800 keeps a fit well under a second. All points — including training
//! points outside that subset — are then projected out-of-sample onto that basis.

use faer::{Mat, Side};
use rand::SeedableRng;
use rand::rngs::SmallRng;
use serde::{Deserialize, Serialize};

use crate::task::select::error::{FeatureError, check_point, check_rows};
use crate::task::select::kmeanspp::sq_dist;

/// Kernel choice.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Kernel {
    /// `k(x, y) = exp(-‖x − y‖² / (2σ²))`. `None` picks σ by the median heuristic:
    /// σ² = median of the pairwise squared distances among the fit points.
    Gaussian {
        /// Bandwidth σ, or `None` for the median heuristic.
        bandwidth: Option<f64>,
    },
    /// `k(x, y) = x · y`: Kernel PCA then equals ordinary PCA (used to validate the method).
    Linear,
}

/// Kernel PCA settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KpcaParams {
    /// Kernel.
    pub kernel: Kernel,
    /// Number of components to keep.
    pub components: usize,
    /// Most points the eigenbasis is learned on (seeded random subset beyond that).
    pub max_fit: usize,
    /// Seed of the subset choice.
    pub seed: u64,
}

impl Default for KpcaParams {
    fn default() -> Self {
        Self {
            kernel: Kernel::Gaussian { bandwidth: None },
            components: 2,
            max_fit: 800,
            seed: 0,
        }
    }
}

/// Kernel function actually used (bandwidth resolved).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
enum FittedKernel {
    Gaussian { inv_two_sigma2: f64, sigma: f64 },
    Linear,
}

impl FittedKernel {
    fn eval(self, a: &[f64], b: &[f64]) -> f64 {
        match self {
            Self::Gaussian { inv_two_sigma2, .. } => (-sq_dist(a, b) * inv_two_sigma2).exp(),
            Self::Linear => dot(a, b),
        }
    }
}

/// Eigenvalues at or below this fraction of the largest are treated as zero: their
/// components carry no variance and project every point to 0.
const NULL_EIGENVALUE: f64 = 1e-12;

/// A fitted Kernel PCA projection. Deserialisation checks the buffer shapes, so a corrupt
/// model file is an error rather than a panic at projection time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "KpcaFile")]
pub struct Kpca {
    kernel: FittedKernel,
    dim: usize,
    /// The `m` fit points, row-major `m × dim`.
    basis: Vec<f64>,
    /// Scaled eigenvectors `α_k = v_k / √λ_k`, row-major `m × components`.
    alphas: Vec<f64>,
    /// Mean of all entries of the uncentred fit Gram matrix.
    gram_mean: f64,
    /// `Σ_i α_ik` per component (projection-time centring term).
    alpha_sums: Vec<f64>,
    /// `Σ_i α_ik · c_i` (`c` the uncentred Gram column means) per component (projection-time centring term).
    alpha_col_terms: Vec<f64>,
    /// Top eigenvalues of the centred Gram matrix, descending.
    eigenvalues: Vec<f64>,
    /// Each kept eigenvalue over the trace of the centred Gram matrix.
    explained: Vec<f64>,
}

impl Kpca {
    /// Fit on `x` (row-major `n × d`).
    pub fn fit(x: &[f64], d: usize, params: &KpcaParams) -> Result<Self, FeatureError> {
        let n = check_rows(x, d, "KPCA input")?;
        let k = params.components;
        if params.max_fit == 0 {
            return Err(FeatureError::Parameter(
                "KPCA max_fit must be positive".into(),
            ));
        }
        let basis = fit_subset(x, n, d, params.max_fit, params.seed);
        let m = basis.len() / d;
        if k == 0 || k > m {
            return Err(FeatureError::Parameter(format!(
                "KPCA needs 1..={m} components (fit points), got {k}"
            )));
        }
        let row = |i: usize| &basis[i * d..(i + 1) * d];
        let kernel = resolve_kernel(params.kernel, &basis, m, d)?;
        let mut gram = Mat::<f64>::from_fn(m, m, |i, j| kernel.eval(row(i), row(j)));

        // Centring in feature space (Schölkopf et al. 1998, Eq. 49): K̃ = K − 1K − K1 + 1K1.
        let col_means: Vec<f64> = (0..m)
            .map(|j| (0..m).map(|i| gram[(i, j)]).sum::<f64>() / m as f64)
            .collect();
        let total_mean = col_means.iter().sum::<f64>() / m as f64;
        for j in 0..m {
            for i in 0..m {
                gram[(i, j)] += total_mean - col_means[i] - col_means[j];
            }
        }
        let trace: f64 = (0..m).map(|i| gram[(i, i)]).sum();
        // faer's wide-vector kernels can leave the upper vector-register state dirty on the
        // calling thread, after which every SSE libm call there (`exp`, `ln`) ran ~10× slower
        // (measured: 1.6 M `exp` 38 ms → 455 ms). A short-lived thread keeps the caller clean.
        let eig = std::thread::scope(|s| {
            s.spawn(|| gram.as_ref().self_adjoint_eigen(Side::Lower))
                .join()
        })
        .map_err(|_| FeatureError::Numerical("KPCA eigendecomposition panicked".into()))?
        .map_err(|e| FeatureError::Numerical(format!("KPCA eigendecomposition: {e:?}")))?;
        let (vecs, vals) = (eig.U(), eig.S().column_vector());
        // faer sorts eigenvalues ascending: the top k are the last k.
        let top = vals[m - 1].max(0.0);
        let mut eigenvalues = Vec::with_capacity(k);
        let mut alphas = vec![0.0; m * k];
        for c in 0..k {
            let src = m - 1 - c;
            let lambda = vals[src].max(0.0);
            eigenvalues.push(lambda);
            if lambda <= NULL_EIGENVALUE * top || lambda == 0.0 {
                continue;
            }
            let scale = 1.0 / lambda.sqrt();
            for i in 0..m {
                alphas[i * k + c] = vecs[(i, src)] * scale;
            }
        }
        let explained = eigenvalues
            .iter()
            .map(|l| if trace > 0.0 { l / trace } else { 0.0 })
            .collect();
        let alpha_sums = (0..k)
            .map(|c| (0..m).map(|i| alphas[i * k + c]).sum())
            .collect();
        let alpha_col_terms = (0..k)
            .map(|c| (0..m).map(|i| alphas[i * k + c] * col_means[i]).sum())
            .collect();
        Ok(Self {
            kernel,
            dim: d,
            basis,
            alphas,
            gram_mean: total_mean,
            alpha_sums,
            alpha_col_terms,
            eigenvalues,
            explained,
        })
    }

    /// Project one point into `out` (length [`Self::components`]) without allocating.
    ///
    /// With `k_i = k(x, b_i)` over the fit points `b_i`, the test-centred kernel is
    /// `k̃_i = k_i − mean(k) − c_i + c̄` (`c` the Gram column means, `c̄` their mean), and
    /// component `j` is `Σ_i α_ij k̃_i`; the centring terms are folded into precomputed sums
    /// so one pass over the basis suffices. (The `mean(k)` and `c̄` terms multiply `Σ_i α_ij`,
    /// which is 0 in exact arithmetic because `v_j ⊥ 1`; they are kept for rounding.)
    pub fn project_into(&self, x: &[f64], out: &mut [f64]) -> Result<(), FeatureError> {
        check_point(x, self.dim)?;
        let k = self.components();
        if out.len() != k {
            return Err(FeatureError::Shape {
                what: "KPCA output",
                expected: k,
                got: out.len(),
            });
        }
        out.fill(0.0);
        let rows = self
            .basis
            .chunks_exact(self.dim)
            .zip(self.alphas.chunks_exact(k));
        // The kernel is matched once, outside the loop, so each arm's loop body inlines.
        let kernel_sum = match self.kernel {
            FittedKernel::Gaussian { inv_two_sigma2, .. } => {
                accumulate(rows, out, |b| (-sq_dist(x, b) * inv_two_sigma2).exp())
            }
            FittedKernel::Linear => accumulate(rows, out, |b| dot(x, b)),
        };
        let shift = kernel_sum / self.fit_points() as f64 - self.gram_mean;
        for (c, o) in out.iter_mut().enumerate() {
            *o -= shift * self.alpha_sums[c] + self.alpha_col_terms[c];
        }
        Ok(())
    }

    /// Project rows of `x` (row-major `n × d`); returns row-major `n × components`.
    pub fn project(&self, x: &[f64]) -> Result<Vec<f64>, FeatureError> {
        let n = check_rows(x, self.dim, "KPCA projection input")?;
        let k = self.components();
        let mut out = vec![0.0; n * k];
        for (xi, oi) in x.chunks_exact(self.dim).zip(out.chunks_exact_mut(k)) {
            self.project_into(xi, oi)?;
        }
        Ok(out)
    }

    /// Number of output components.
    pub fn components(&self) -> usize {
        self.eigenvalues.len()
    }

    /// Input dimension.
    pub fn input_dim(&self) -> usize {
        self.dim
    }

    /// Number of points the eigenbasis was learned on.
    pub fn fit_points(&self) -> usize {
        self.basis.len() / self.dim
    }

    /// The kept eigenvalues of the centred Gram matrix, descending.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.eigenvalues
    }

    /// Fraction of the total feature-space variance (trace of the centred Gram matrix)
    /// carried by each kept component.
    pub fn explained_variance_ratio(&self) -> &[f64] {
        &self.explained
    }

    /// Gaussian bandwidth σ actually used (`None` for the linear kernel).
    pub fn bandwidth(&self) -> Option<f64> {
        match self.kernel {
            FittedKernel::Gaussian { sigma, .. } => Some(sigma),
            FittedKernel::Linear => None,
        }
    }
}

/// `out += Σ_i k(b_i) α_i` over the fit rows; returns `Σ_i k(b_i)`.
fn accumulate<'a>(
    rows: impl Iterator<Item = (&'a [f64], &'a [f64])>,
    out: &mut [f64],
    kernel: impl Fn(&[f64]) -> f64,
) -> f64 {
    let mut sum = 0.0;
    for (b, alpha) in rows {
        let kv = kernel(b);
        sum += kv;
        for (o, a) in out.iter_mut().zip(alpha) {
            *o += a * kv;
        }
    }
    sum
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The serialised form of [`Kpca`], validated on load.
#[derive(Deserialize)]
struct KpcaFile {
    kernel: FittedKernel,
    dim: usize,
    basis: Vec<f64>,
    alphas: Vec<f64>,
    gram_mean: f64,
    alpha_sums: Vec<f64>,
    alpha_col_terms: Vec<f64>,
    eigenvalues: Vec<f64>,
    explained: Vec<f64>,
}

impl TryFrom<KpcaFile> for Kpca {
    type Error = FeatureError;

    fn try_from(f: KpcaFile) -> Result<Self, FeatureError> {
        let k = f.eigenvalues.len();
        if f.dim == 0 || k == 0 || f.basis.is_empty() || !f.basis.len().is_multiple_of(f.dim) {
            return Err(FeatureError::Parameter("KPCA file: bad dimensions".into()));
        }
        let m = f.basis.len() / f.dim;
        for (what, got, expected) in [
            ("KPCA file alphas", f.alphas.len(), m * k),
            ("KPCA file alpha sums", f.alpha_sums.len(), k),
            ("KPCA file alpha terms", f.alpha_col_terms.len(), k),
            ("KPCA file explained variance", f.explained.len(), k),
        ] {
            if got != expected {
                return Err(FeatureError::Shape {
                    what,
                    expected,
                    got,
                });
            }
        }
        Ok(Self {
            kernel: f.kernel,
            dim: f.dim,
            basis: f.basis,
            alphas: f.alphas,
            gram_mean: f.gram_mean,
            alpha_sums: f.alpha_sums,
            alpha_col_terms: f.alpha_col_terms,
            eigenvalues: f.eigenvalues,
            explained: f.explained,
        })
    }
}

/// Rows to learn the eigenbasis on: all of them, or a seeded subset of `max_fit` rows kept
/// in their original order.
fn fit_subset(x: &[f64], n: usize, d: usize, max_fit: usize, seed: u64) -> Vec<f64> {
    if n <= max_fit {
        return x.to_vec();
    }
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut rows = rand::seq::index::sample(&mut rng, n, max_fit).into_vec();
    rows.sort_unstable();
    rows.iter()
        .flat_map(|&r| x[r * d..(r + 1) * d].iter().copied())
        .collect()
}

fn resolve_kernel(
    kernel: Kernel,
    basis: &[f64],
    m: usize,
    d: usize,
) -> Result<FittedKernel, FeatureError> {
    let sigma = match kernel {
        Kernel::Linear => return Ok(FittedKernel::Linear),
        Kernel::Gaussian { bandwidth: Some(s) } => {
            if !(s.is_finite() && s > 0.0) {
                return Err(FeatureError::Parameter(format!(
                    "Gaussian bandwidth must be positive and finite, got {s}"
                )));
            }
            s
        }
        Kernel::Gaussian { bandwidth: None } => median_heuristic(basis, m, d)?,
    };
    Ok(FittedKernel::Gaussian {
        inv_two_sigma2: 1.0 / (2.0 * sigma * sigma),
        sigma,
    })
}

/// σ = √(median pairwise squared distance); when over half the pairs coincide (median 0)
/// the mean squared distance is used instead.
fn median_heuristic(basis: &[f64], m: usize, d: usize) -> Result<f64, FeatureError> {
    let row = |i: usize| &basis[i * d..(i + 1) * d];
    let mut dists: Vec<f64> = (0..m)
        .flat_map(|i| (i + 1..m).map(move |j| (i, j)))
        .map(|(i, j)| sq_dist(row(i), row(j)))
        .collect();
    if dists.is_empty() {
        return Err(FeatureError::Parameter(
            "the median heuristic needs at least two fit points".into(),
        ));
    }
    let mid = dists.len() / 2;
    let (_, median, _) = dists.select_nth_unstable_by(mid, f64::total_cmp);
    let mut s2 = *median;
    if s2 <= 0.0 {
        s2 = dists.iter().sum::<f64>() / dists.len() as f64;
    }
    if !(s2 > 0.0 && s2.is_finite()) {
        return Err(FeatureError::Parameter(
            "all KPCA fit points are identical: no bandwidth can be chosen".into(),
        ));
    }
    Ok(s2.sqrt())
}

#[cfg(test)]
mod tests;
