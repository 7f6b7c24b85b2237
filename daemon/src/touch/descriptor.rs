//! Shape descriptors of an implicit surface (paper A, Section III-D): the marching-cubes
//! mesh of the mean ≤ 0 region, a sample of principal curvatures compared by a kernel
//! two-sample test, and 3-D Zernike moments of the interior voxels.

use glam::DVec3;

use super::TouchError;
use super::curvature::{principal_curvatures, sample_curvatures};
use super::marching::{ScalarGrid, SurfaceMesh, marching_cubes};
use super::mmd;
use super::zernike::{VoxelGrid, Zernike3d, ZernikeDescriptor};

/// Curvatures are compared in 1/cm: paper A's kernel width σ = 0.25 only makes sense for
/// them there (curvatures of 3–10 cm objects are 0.1–0.3 /cm, but 10–30 /m).
pub const CURVATURE_PER_M_TO_PER_CM: f64 = 0.01;

/// Parameters of the descriptors.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DescriptorParams {
    /// Curvature measurements kept (paper A: "about 500").
    pub curvature_samples: usize,
    /// Seed of the curvature subsample, so a descriptor is reproducible.
    pub sample_seed: u64,
    /// Gaussian kernel standard deviation of the two-sample test, 1/cm (paper A: 0.25).
    pub mmd_sigma: f64,
    /// Highest Zernike order (paper A: 10).
    pub zernike_order: usize,
    /// Curvatures are sampled only from vertices at least this high, m (`None`: all). The
    /// object stands on the table, so below it the surface is only the GP's closure of the
    /// unseen base, much the same for every object; its curvatures would dilute the
    /// differences between shapes. Default: 1 cm above a table at z = 0. (Paper A does not
    /// say; set `None` for the whole surface.)
    pub min_vertex_z: Option<f64>,
}

/// Gaussian kernel standard deviation of the curvature two-sample test, 1/cm (paper A,
/// Section III-D: 0.25): the default of [`DescriptorParams::mmd_sigma`].
pub const PAPER_MMD_SIGMA: f64 = 0.25;

impl Default for DescriptorParams {
    fn default() -> Self {
        Self {
            curvature_samples: 500,
            sample_seed: 1,
            mmd_sigma: PAPER_MMD_SIGMA,
            zernike_order: 10,
            min_vertex_z: Some(0.01),
        }
    }
}

/// The descriptors of one model.
#[derive(Debug, Clone)]
pub struct ShapeDescriptor {
    /// The surface (marching cubes of the mean at 0), world frame, m.
    pub mesh: SurfaceMesh,
    /// Sampled principal curvatures [k1, k2], 1/cm.
    pub curvatures: Vec<[f64; 2]>,
    /// Median k1 and k2 over all vertices, 1/cm.
    pub median_curvature: [f64; 2],
    /// 3-D Zernike norms of the interior voxels.
    pub zernike: ZernikeDescriptor,
    /// Volume inside the mesh, m³.
    pub volume: f64,
    /// Mesh area, m².
    pub area: f64,
    /// Axis-aligned mesh bounds, m.
    pub bounds: (DVec3, DVec3),
}

/// Computes the descriptors from the implicit surface's mean on a voxel grid.
pub struct Describer {
    params: DescriptorParams,
    zernike: Zernike3d,
}

impl Describer {
    /// A describer with its Zernike tables precomputed.
    pub fn new(params: DescriptorParams) -> Self {
        let zernike = Zernike3d::new(params.zernike_order);
        Self { params, zernike }
    }

    /// The parameters.
    pub fn params(&self) -> &DescriptorParams {
        &self.params
    }

    /// Mesh, curvatures and Zernike moments of the mean ≤ 0 region of `grid`.
    pub fn describe(&self, grid: &ScalarGrid) -> Result<ShapeDescriptor, TouchError> {
        let mesh = marching_cubes(grid, 0.0);
        if mesh.is_empty() {
            return Err(TouchError::EmptySurface);
        }
        let all = principal_curvatures(&mesh);
        let per_vertex: Vec<_> = match self.params.min_vertex_z {
            Some(z0) => all
                .iter()
                .zip(&mesh.vertices)
                .filter(|(_, v)| v.z >= z0)
                .map(|(c, _)| *c)
                .collect(),
            None => all,
        };
        if per_vertex.is_empty() {
            return Err(TouchError::EmptySurface);
        }
        let curvatures: Vec<[f64; 2]> = sample_curvatures(
            &per_vertex,
            self.params.curvature_samples,
            self.params.sample_seed,
        )
        .into_iter()
        .map(|[a, b]| [a * CURVATURE_PER_M_TO_PER_CM, b * CURVATURE_PER_M_TO_PER_CM])
        .collect();
        let median = |f: fn(&super::curvature::PrincipalCurvatures) -> f64| {
            let mut v: Vec<f64> = per_vertex.iter().map(f).collect();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2] * CURVATURE_PER_M_TO_PER_CM
        };
        let median_curvature = [median(|c| c.k1), median(|c| c.k2)];
        // Paper A, Section III-D: "keeping the interior voxels for which the GP means are
        // ≤ 0 at their center points" — the grid nodes are the voxel centres.
        let voxels = VoxelGrid {
            origin: grid.origin,
            spacing: grid.spacing,
            dims: grid.dims,
            occupied: grid.values.iter().map(|&v| v <= 0.0).collect(),
        };
        let zernike = self
            .zernike
            .descriptor(&voxels)
            .map_err(|_| TouchError::EmptySurface)?;
        let first = mesh.vertices[0];
        let bounds = mesh
            .vertices
            .iter()
            .fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        Ok(ShapeDescriptor {
            volume: mesh.volume(),
            area: mesh.area(),
            bounds,
            mesh,
            curvatures,
            median_curvature,
            zernike,
        })
    }

    /// Distance of two curvature descriptors: √MMD² of the kernel two-sample test (paper
    /// A, Section III-D, after Gretton et al.; Gaussian kernel of [`DescriptorParams::mmd_sigma`]).
    ///
    /// The test's own soft decision ([`mmd::similarity`], a p-value) saturates at 0 for any
    /// two different objects at 500 samples each, which leaves nothing for a spectral
    /// embedding to order; the statistic itself is graded, so similarity matrices are built
    /// from it by [`similarity_matrix`].
    pub fn curvature_distance(&self, a: &ShapeDescriptor, b: &ShapeDescriptor) -> f64 {
        mmd::mmd_squared(&a.curvatures, &b.curvatures, self.params.mmd_sigma)
            .max(0.0)
            .sqrt()
    }
}

/// Similarity matrix from a distance matrix: `S_ij = exp(−d_ij² / (2τ²))` with τ the median
/// off-diagonal distance (a self-tuning scale, so curvature and Zernike distances, whose
/// magnitudes differ, give comparable matrices). Ones on the diagonal.
pub fn similarity_matrix(distances: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = distances.len();
    let mut off: Vec<f64> = (0..n)
        .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
        .map(|(i, j)| distances[i][j])
        .filter(|d| d.is_finite())
        .collect();
    off.sort_by(f64::total_cmp);
    let tau = off.get(off.len() / 2).copied().unwrap_or(1.0).max(1e-12);
    (0..n)
        .map(|i| {
            (0..n)
                .map(|j| {
                    if i == j {
                        1.0
                    } else {
                        (-distances[i][j].powi(2) / (2.0 * tau * tau)).exp()
                    }
                })
                .collect()
        })
        .collect()
}
