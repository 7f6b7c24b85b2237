//! Nyström / subset-of-regressors feature map for the Gaussian kernel.
//!
//! With basis points c_1..c_m and K_mm = Q Λ Qᵀ, the map
//! φ(x) = Λ_r^{-1/2} Q_rᵀ k_m(x) (keeping eigenvalues above a relative floor)
//! turns the KLR of paper D, Eq. 1–2 with f(x) = Σ_j w_j K(x, c_j) and penalty
//! η wᵀK_mm w into a ridge-penalised linear logistic regression f = φ(x)ᵀα + b
//! with penalty η|α|², where w = Q_r Λ_r^{-1/2} α. The whitened problem has a
//! Hessian ≥ 2ηI, so Newton steps stay well conditioned even when K_mm is
//! nearly singular (large bandwidths, duplicated points).

use crate::task::classify::error::LearnerError;
use crate::task::classify::kernel::gaussian;
use crate::task::classify::simd_state::clear_upper_state;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Par, Side};

/// Eigenvalues of K_mm below this fraction of the largest are dropped: their
/// directions cannot be represented reliably in double precision and carry a
/// negligible part of the kernel's span.
const EIG_REL_FLOOR: f64 = 1e-10;

/// Basis points plus the whitening map Q_r Λ_r^{-1/2}.
pub(crate) struct Nystrom {
    /// Row-major `m × d` basis points in standardised units.
    pub centres: Vec<f64>,
    /// Input dimension.
    pub d: usize,
    /// 1 / (2h²).
    pub inv_two_h2: f64,
    /// `m × r` whitening map.
    map: Mat<f64>,
}

impl Nystrom {
    /// Builds the map for bandwidth `h` (> 0, finite).
    pub fn new(centres: Vec<f64>, d: usize, h: f64) -> Result<Self, LearnerError> {
        let m = centres.len() / d;
        let inv_two_h2 = 1.0 / (2.0 * h * h);
        let c = |i: usize| &centres[i * d..(i + 1) * d];
        let kmm = Mat::from_fn(m, m, |i, j| gaussian(c(i), c(j), inv_two_h2));
        let eig = kmm
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| LearnerError::Numerical(format!("eigendecomposition of K_mm: {e:?}")))?;
        clear_upper_state();
        let s = eig.S().column_vector();
        let u = eig.U();
        let lmax = (0..m).map(|i| s[i]).fold(0.0, f64::max);
        let keep: Vec<usize> = (0..m).filter(|&i| s[i] > EIG_REL_FLOOR * lmax).collect();
        if keep.is_empty() {
            return Err(LearnerError::Numerical(
                "kernel matrix has no positive eigenvalue".into(),
            ));
        }
        let map = Mat::from_fn(m, keep.len(), |i, k| u[(i, keep[k])] / s[keep[k]].sqrt());
        Ok(Self {
            centres,
            d,
            inv_two_h2,
            map,
        })
    }

    /// Number of basis points m.
    pub fn m(&self) -> usize {
        self.centres.len() / self.d
    }

    /// Retained rank r ≤ m.
    pub fn rank(&self) -> usize {
        self.map.ncols()
    }

    /// Features Φ (`n × r`) of the row-major `n × d` standardised table `z`.
    pub fn features(&self, z: &[f64]) -> Mat<f64> {
        let d = self.d;
        let n = z.len() / d;
        let m = self.m();
        // Column j of K_nm holds K(z_i, c_j) for all i; filled column by column
        // (faer is column-major) with plain loops, which the optimiser vectorises.
        let mut k = Mat::<f64>::zeros(n, m);
        for (j, c) in self.centres.chunks_exact(d).enumerate() {
            let col = k
                .col_mut(j)
                .try_as_col_major_mut()
                .expect("a fresh Mat has unit row stride");
            for (v, zi) in col.as_slice_mut().iter_mut().zip(z.chunks_exact(d)) {
                *v = gaussian(zi, c, self.inv_two_h2);
            }
        }
        let mut phi = Mat::zeros(n, self.rank());
        matmul(&mut phi, Accum::Replace, &k, &self.map, 1.0, Par::Seq);
        clear_upper_state();
        phi
    }

    /// Kernel weights w = Q_r Λ_r^{-1/2} α of the basis points.
    pub fn weights(&self, alpha: &[f64]) -> Vec<f64> {
        (0..self.m())
            .map(|i| (0..self.rank()).map(|k| self.map[(i, k)] * alpha[k]).sum())
            .collect()
    }
}
