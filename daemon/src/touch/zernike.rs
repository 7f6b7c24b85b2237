//! 3-D Zernike moment descriptors of voxelised shapes.
//!
//! Novotni & Klein, "3D Zernike Descriptors for Content Based Shape Retrieval" (2003),
//! after Canterakis (1999); used as shape features (order 10, Euclidean distance) in
//! Björkman et al., "Enhancing Visual Perception of Shape through Tactile Glances", III-D.
//!
//! Conventions (all as in Novotni & Klein, "N&K"):
//! * `Z_nl^m(x) = R_nl(r) Y_l^m(θ, φ)`, `0 ≤ l ≤ n`, `n − l` even, `|m| ≤ l`, with `Y_l^m`
//!   orthonormal on the sphere (Condon–Shortley phase; the phase does not affect norms).
//! * `R_nl(r) = Σ_v q_kl^v r^(2v+l)`, `k = (n − l)/2` (N&K eq. 5–6). This equals
//!   `sqrt((2n+3)/3) r^l P_k^(0, l+1/2)(2r² − 1)` (Jacobi), which is what we evaluate, by
//!   the Jacobi three-term recurrence (a test checks it against the N&K `q` coefficients).
//! * `Ω_nl^m = 3/(4π) ∫_{|x|≤1} f(x) conj(Z_nl^m(x)) dx` (N&K eq. 7). We integrate by direct
//!   summation over occupied voxel centres times the voxel volume (midpoint rule) rather
//!   than via geometric moments and χ coefficients, which cancel badly at order 10.
//! * Descriptor `F_nl = ‖Ω_nl‖ = sqrt(Σ_{m=−l..l} |Ω_nl^m|²)` (N&K eq. 10), invariant under
//!   rotation. Only `m ≥ 0` is computed: `Ω_nl^{−m} = (−1)^m conj(Ω_nl^m)` for real `f`.
//!
//! Per voxel no trigonometry or square root is needed: `r^l Y_l^m = (x + iy)^m T_l^m(z, r²)`
//! with a real polynomial `T_l^m` (solid-harmonic recurrence), and `R_nl / r^l` is a
//! polynomial in `r²`.
//!
//! Normalisation: translation by the centroid of the occupied voxels; isotropic scaling
//! (aspect ratio is preserved) by the radius `ρ = max(2·rms, r_max + (√3/2)·spacing)`,
//! where `rms` is the root-mean-square distance of occupied voxel centres from the
//! centroid and `r_max` the largest one. `2·rms` is robust to single stray voxels and
//! to the voxelisation offset; the second term guarantees every occupied voxel cube lies
//! inside the unit ball (nothing is clipped). For compact shapes (ball, cube, cylinder,
//! rod) the `2·rms` term wins. [`Zernike3d::descriptor_with_radius`] uses a fixed radius.

use glam::DVec3;
use std::f64::consts::PI;

/// Errors from descriptor computation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ZernikeError {
    /// No voxel of the grid is occupied.
    #[error("voxel grid has no occupied voxels")]
    EmptyGrid,
    /// `occupied.len()` differs from the product of `dims`.
    #[error("occupancy has {len} entries but dims {dims:?} need a different number")]
    SizeMismatch {
        /// Length of `occupied`.
        len: usize,
        /// Grid dimensions.
        dims: [usize; 3],
    },
    /// Voxel spacing is not positive and finite.
    #[error("voxel spacing must be positive and finite, got {0}")]
    InvalidSpacing(f64),
    /// Normalisation radius is not positive and finite.
    #[error("normalisation radius must be positive and finite, got {0}")]
    InvalidRadius(f64),
    /// With a fixed radius, no occupied voxel centre lies inside the unit ball.
    #[error("no occupied voxel centre lies inside the normalisation ball")]
    NothingInBall,
}

/// Occupancy grid of cubic voxels: `occupied[i + nx*(j + ny*k)]`, voxel centre
/// `origin + spacing*(i, j, k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelGrid {
    /// Centre of voxel (0, 0, 0).
    pub origin: DVec3,
    /// Side length of a voxel (same unit as `origin`).
    pub spacing: f64,
    /// Number of voxels along x, y, z.
    pub dims: [usize; 3],
    /// Occupancy, x fastest.
    pub occupied: Vec<bool>,
}

impl VoxelGrid {
    /// An empty (all unoccupied) grid.
    pub fn new(origin: DVec3, spacing: f64, dims: [usize; 3]) -> Self {
        let len = dims[0] * dims[1] * dims[2];
        Self {
            origin,
            spacing,
            dims,
            occupied: vec![false; len],
        }
    }

    /// Voxelise by testing each voxel centre, e.g. `|p| gp_mean(p) <= 0.0` as in
    /// Björkman et al. (interior voxels whose centre has non-positive GP mean).
    pub fn from_fn(
        origin: DVec3,
        spacing: f64,
        dims: [usize; 3],
        mut inside: impl FnMut(DVec3) -> bool,
    ) -> Self {
        let mut grid = Self::new(origin, spacing, dims);
        for k in 0..dims[2] {
            for j in 0..dims[1] {
                for i in 0..dims[0] {
                    let idx = grid.index(i, j, k);
                    grid.occupied[idx] = inside(grid.centre(i, j, k));
                }
            }
        }
        grid
    }

    /// Linear index of voxel `(i, j, k)`.
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.dims[0] * (j + self.dims[1] * k)
    }

    /// Centre of voxel `(i, j, k)`.
    pub fn centre(&self, i: usize, j: usize, k: usize) -> DVec3 {
        self.origin + self.spacing * DVec3::new(i as f64, j as f64, k as f64)
    }

    /// Number of occupied voxels.
    pub fn occupied_count(&self) -> usize {
        self.occupied.iter().filter(|&&o| o).count()
    }

    fn validate(&self) -> Result<(), ZernikeError> {
        if !(self.spacing.is_finite() && self.spacing > 0.0) {
            return Err(ZernikeError::InvalidSpacing(self.spacing));
        }
        let expected = self.dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
        if expected != Some(self.occupied.len()) {
            return Err(ZernikeError::SizeMismatch {
                len: self.occupied.len(),
                dims: self.dims,
            });
        }
        Ok(())
    }

    /// Calls `f(i, j, k)` for every occupied voxel.
    fn for_each_occupied(&self, mut f: impl FnMut(f64, f64, f64)) {
        let [nx, ny, _] = self.dims;
        for (idx, _) in self.occupied.iter().enumerate().filter(|(_, o)| **o) {
            let (i, j, k) = (idx % nx, (idx / nx) % ny, idx / (nx * ny));
            f(i as f64, j as f64, k as f64);
        }
    }

    /// Centroid, rms and max distance of occupied voxel centres, in index units.
    /// Index space (not `origin`) keeps whole-voxel shifts and 90° rotations exact.
    fn stats(&self) -> Result<Stats, ZernikeError> {
        self.validate()?;
        let (mut sum, mut count) = (DVec3::ZERO, 0usize);
        self.for_each_occupied(|i, j, k| {
            sum += DVec3::new(i, j, k);
            count += 1;
        });
        if count == 0 {
            return Err(ZernikeError::EmptyGrid);
        }
        let centroid = sum / count as f64;
        let (mut sq, mut max_sq) = (0.0, 0.0f64);
        self.for_each_occupied(|i, j, k| {
            let d2 = (DVec3::new(i, j, k) - centroid).length_squared();
            sq += d2;
            max_sq = max_sq.max(d2);
        });
        Ok(Stats {
            count,
            centroid,
            rms: (sq / count as f64).sqrt(),
            r_max: max_sq.sqrt(),
        })
    }
}

struct Stats {
    count: usize,
    centroid: DVec3,
    rms: f64,
    r_max: f64,
}

/// Rotation-invariant 3-D Zernike descriptor.
#[derive(Debug, Clone, PartialEq)]
pub struct ZernikeDescriptor {
    /// Maximum order `N`.
    pub order: usize,
    /// `‖Ω_nl‖` for `n = 0..=N`, then `l = n mod 2, n mod 2 + 2, ..., n` (n-major).
    /// A lower-order descriptor is therefore a prefix of a higher-order one.
    pub norms: Vec<f64>,
    /// Centroid of the occupied voxels (grid units, i.e. same as `origin`).
    pub centroid: DVec3,
    /// Radius mapped to the unit ball (grid units); the only size information left.
    pub radius: f64,
}

impl ZernikeDescriptor {
    /// Euclidean distance between norm vectors (Björkman et al. III-D). With different
    /// orders, compares up to the lower order (the common prefix of `norms`).
    pub fn distance(&self, other: &Self) -> f64 {
        let sq: f64 = self
            .norms
            .iter()
            .zip(&other.norms)
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        sq.sqrt()
    }

    /// `‖Ω_nl‖`, or `None` if `(n, l)` is not a valid pair of this order.
    pub fn norm(&self, n: usize, l: usize) -> Option<f64> {
        if n > self.order || l > n || !(n - l).is_multiple_of(2) {
            return None;
        }
        self.norms.get(pair_index(n, l)).copied()
    }
}

/// Position of `(n, l)` in the n-major list of valid pairs.
fn pair_index(n: usize, l: usize) -> usize {
    (0..n).map(|m| m / 2 + 1).sum::<usize>() + l / 2
}

/// Precomputed recurrence tables for 3-D Zernike moments up to a fixed order.
#[derive(Debug, Clone)]
pub struct Zernike3d {
    order: usize,
    /// Per (l, k), l-major: Jacobi recurrence `[a, b, c]` and `sqrt((2n+3)/3)`.
    radial: Vec<[f64; 4]>,
    /// Offset of `l` in `radial`.
    radial_offset: Vec<usize>,
    /// `T_m^m`, the constant sectoral factors.
    sectoral: Vec<f64>,
    /// Per (m, l > m), m-major: `[a_lm, b_lm]` of the solid-harmonic recurrence.
    legendre: Vec<[f64; 2]>,
    /// Per accumulator slot (order m, l, k): (pair index, m).
    slots: Vec<(usize, usize)>,
}

impl Zernike3d {
    /// Tables for maximum order `order` (Björkman et al. use 10). Higher orders work
    /// but need finer voxels to be accurate.
    pub fn new(order: usize) -> Self {
        let nn = order;
        let (mut radial, mut radial_offset) = (Vec::new(), Vec::new());
        for l in 0..=nn {
            radial_offset.push(radial.len());
            let beta = l as f64 + 0.5;
            for k in 0..=(nn - l) / 2 {
                let norm = ((2 * (l + 2 * k) + 3) as f64 / 3.0).sqrt();
                if k == 0 {
                    radial.push([0.0, 0.0, 0.0, norm]);
                    continue;
                }
                // Jacobi P_k^(0,β), standard recurrence (e.g. Abramowitz & Stegun 22.7.1):
                // 2k(k+β)(2k+β−2) P_k = (2k+β−1)[(2k+β)(2k+β−2) t − β²] P_{k−1}
                //                       − 2(k−1)(k+β−1)(2k+β) P_{k−2}
                let kf = k as f64;
                let d = 2.0 * kf * (kf + beta) * (2.0 * kf + beta - 2.0);
                let e = 2.0 * kf + beta - 1.0;
                radial.push([
                    e * (2.0 * kf + beta) * (2.0 * kf + beta - 2.0) / d,
                    -e * beta * beta / d,
                    2.0 * (kf - 1.0) * (kf + beta - 1.0) * (2.0 * kf + beta) / d,
                    norm,
                ]);
            }
        }
        // r^m Y_m^m = T_m^m (x+iy)^m with T_0^0 = 1/√(4π), T_m^m = −√((2m+1)/(2m)) T_{m−1}^{m−1}.
        let mut sectoral = vec![1.0 / (4.0 * PI).sqrt()];
        for m in 1..=nn {
            let prev = sectoral[m - 1];
            sectoral.push(-((2 * m + 1) as f64 / (2 * m) as f64).sqrt() * prev);
        }
        // Normalised Legendre recurrence in solid form:
        // S_l^m = a_lm z S_{l−1}^m − b_lm r² S_{l−2}^m.
        let mut legendre = Vec::new();
        for m in 0..=nn {
            for l in m + 1..=nn {
                let (lf, mf) = (l as f64, m as f64);
                let den = lf * lf - mf * mf;
                let a = ((4.0 * lf * lf - 1.0) / den).sqrt();
                let b = if l == m + 1 {
                    0.0
                } else {
                    ((2.0 * lf + 1.0) / (2.0 * lf - 3.0) * ((lf - 1.0).powi(2) - mf * mf) / den)
                        .sqrt()
                };
                legendre.push([a, b]);
            }
        }
        let mut slots = Vec::new();
        for m in 0..=nn {
            for l in m..=nn {
                for k in 0..=(nn - l) / 2 {
                    slots.push((pair_index(l + 2 * k, l), m));
                }
            }
        }
        Self {
            order,
            radial,
            radial_offset,
            sectoral,
            legendre,
            slots,
        }
    }

    /// Maximum order `N`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// Number of `(n, l)` pairs, i.e. descriptor length (36 for `N = 10`).
    pub fn descriptor_len(&self) -> usize {
        pair_index(self.order + 1, 0)
    }

    /// Descriptor with the default normalisation (centroid, `max(2·rms, r_max + √3/2·h)`;
    /// see the module docs).
    pub fn descriptor(&self, grid: &VoxelGrid) -> Result<ZernikeDescriptor, ZernikeError> {
        let stats = grid.stats()?;
        let radius_idx = (2.0 * stats.rms).max(stats.r_max + 0.5 * 3f64.sqrt());
        self.compute(grid, &stats, radius_idx * grid.spacing)
    }

    /// Descriptor with the shape centred on its centroid and a fixed `radius` (grid
    /// units) mapped to the unit ball; voxels whose centre falls outside are ignored
    /// (N&K define `f` on the unit ball only). Keeps absolute size in the descriptor.
    pub fn descriptor_with_radius(
        &self,
        grid: &VoxelGrid,
        radius: f64,
    ) -> Result<ZernikeDescriptor, ZernikeError> {
        if !(radius.is_finite() && radius > 0.0) {
            return Err(ZernikeError::InvalidRadius(radius));
        }
        let stats = grid.stats()?;
        self.compute(grid, &stats, radius)
    }

    fn compute(
        &self,
        grid: &VoxelGrid,
        stats: &Stats,
        radius: f64,
    ) -> Result<ZernikeDescriptor, ZernikeError> {
        let inv = grid.spacing / radius; // index units -> unit-ball units
        let mut acc = vec![[0.0; 2]; self.slots.len()];
        let mut rad = vec![0.0; self.radial.len()];
        let mut inside = 0usize;
        let c = stats.centroid;
        grid.for_each_occupied(|i, j, k| {
            let p = DVec3::new(i - c.x, j - c.y, k - c.z) * inv;
            if p.length_squared() <= 1.0 {
                self.accumulate(p, &mut acc, &mut rad);
                inside += 1;
            }
        });
        if inside == 0 {
            return Err(ZernikeError::NothingInBall);
        }
        // N&K eq. 7: 3/(4π) times the voxel volume in unit-ball coordinates.
        let scale = 3.0 / (4.0 * PI) * inv.powi(3);
        let mut norms = self.norms_from_acc(&acc, scale);
        if inside == stats.count && self.order >= 1 {
            // Z_11^m ∝ x, y, z: centring makes Ω_11 vanish exactly (N&K), so what is left
            // is rounding noise; zero it so it cannot pollute relative comparisons.
            norms[pair_index(1, 1)] = 0.0;
        }
        Ok(ZernikeDescriptor {
            order: self.order,
            norms,
            centroid: grid.origin + grid.spacing * c,
            radius,
        })
    }

    /// ‖Ω_nl‖² = |Ω_nl^0|² + 2 Σ_{m>0} |Ω_nl^m|², since |Ω_nl^{−m}| = |Ω_nl^m|.
    fn norms_from_acc(&self, acc: &[[f64; 2]], scale: f64) -> Vec<f64> {
        let mut sq = vec![0.0; self.descriptor_len()];
        for (&(pair, m), v) in self.slots.iter().zip(acc) {
            let w = if m == 0 { 1.0 } else { 2.0 };
            sq[pair] += w * (v[0] * v[0] + v[1] * v[1]);
        }
        sq.into_iter().map(|s| s.sqrt() * scale).collect()
    }

    /// `R_nl(r) / r^l` for all (l, k) at `r2 = r²`, laid out like `self.radial`.
    fn radial_values(&self, r2: f64, rad: &mut [f64]) {
        let t = 2.0 * r2 - 1.0;
        for l in 0..=self.order {
            let base = self.radial_offset[l];
            let (mut p_prev, mut p) = (0.0, 1.0);
            for k in 0..=(self.order - l) / 2 {
                let [a, b, c, norm] = self.radial[base + k];
                if k > 0 {
                    (p_prev, p) = (p, (a * t + b) * p - c * p_prev);
                }
                rad[base + k] = norm * p;
            }
        }
    }

    /// Adds `conj(Z_nl^m(p))` for all slots to `acc` (`[re, im]` per slot); needs `|p| ≤ 1`.
    fn accumulate(&self, p: DVec3, acc: &mut [[f64; 2]], rad: &mut [f64]) {
        let nn = self.order;
        let r2 = p.length_squared();
        self.radial_values(r2, rad);
        let (mut ur, mut ui) = (1.0, 0.0); // (x + iy)^m
        let (mut slot, mut lg) = (0, 0);
        for m in 0..=nn {
            if m > 0 {
                (ur, ui) = (ur * p.x - ui * p.y, ur * p.y + ui * p.x);
            }
            let (mut t_prev, mut t) = (0.0, self.sectoral[m]);
            for l in m..=nn {
                if l > m {
                    let [a, b] = self.legendre[lg];
                    lg += 1;
                    (t_prev, t) = (t, a * p.z * t - b * r2 * t_prev);
                }
                let base = self.radial_offset[l];
                let rv = &rad[base..=base + (nn - l) / 2];
                let dst = &mut acc[slot..slot + rv.len()];
                for (o, &r) in dst.iter_mut().zip(rv) {
                    let g = r * t;
                    o[0] += g * ur;
                    o[1] -= g * ui; // conjugate
                }
                slot += rv.len();
            }
        }
    }
}

#[cfg(test)]
mod tests;
