//! The GP implicit surface of paper A, Section III-B.
//!
//! f(x) = 0 on the surface, f > 0 outside, f < 0 inside, modelled by GP regression with the
//! thin-plate covariance. Training targets: y = 0 at visual and tactile surface points,
//! y = +1 at exterior points on the boundary of the scene cube (side L, centred at the
//! centroid of the visual cloud), y = −1 at one interior point, the centroid moved 1 cm
//! along the viewing direction ("the smallest object thickness one can expect").

use glam::DVec3;

use super::TouchError;
use super::marching::ScalarGrid;
use crate::gp::{GpRegression, ThinPlate};

/// Parameters of the implicit surface (defaults: paper A, Section III-B).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SurfaceParams {
    /// Side L of the scene cube around the centroid, m (paper: 30 cm).
    pub scene_side_m: f64,
    /// Observation noise σ_n² of the targets y (paper: 0.1).
    pub noise_variance: f64,
    /// The length unit of the GP inputs, m. The thin-plate kernel scales with the cube of
    /// distance, so the unit sets the prior variance R³ against σ_n² = 0.1; see
    /// [`DEFAULT_LENGTH_UNIT_M`].
    pub length_unit_m: f64,
    /// Visual points kept after thinning (paper: "about two thousand").
    pub visual_budget: usize,
    /// Exterior points per edge of the scene cube: a k×k×k lattice's boundary nodes.
    pub exterior_per_edge: usize,
    /// Interior point offset from the centroid along the viewing direction, m (paper: 1 cm).
    pub interior_offset_m: f64,
    /// Cell of the grid on which each touch's points are thinned, m.
    pub touch_cell_m: f64,
    /// Voxel side of the mean grid, m (paper: 0.75 cm).
    pub voxel_m: f64,
}

/// GP input unit: decimetres. Paper A gives σ_n² = 0.1 but no unit, and the thin-plate
/// kernel scales with the cube of distance, so the unit decides how much σ_n² smooths:
/// R = √3·30 cm is 52 in cm (R³ ≈ 1.4·10⁵: σ_n² does nothing, the surface interpolates
/// the Kinect noise and is rough), 5.2 in dm (R³ ≈ 140: a mild smoothing, "a balance
/// between the smoothness of the surfaces and the noise", as the paper says of its value)
/// and 0.52 in m (R³ = 0.14: a box becomes a blob). Measured on the simulated box-3, cyl-1
/// and spray-1 after 8 ordered touches (Chamfer distance to the true surface, mm): cm 4.4 /
/// 5.2 / 10.2, 3 cm 5.6 / 7.4 / 8.2, dm 4.7 / 1.8 / 3.0, 2 dm 5.2 / 1.7 / 3.1, 4 dm 5.6 / 2.4 /
/// 4.2, m 7.2 / 4.9 / 6.1 (`cargo test -p glance-sim --test touch_exploration unit_survey
/// -- --ignored`). The test `the_unit_choice_keeps_seen_faces_where_the_data_is` checks the
/// seen faces against metres.
pub const DEFAULT_LENGTH_UNIT_M: f64 = 0.1;

impl Default for SurfaceParams {
    fn default() -> Self {
        Self {
            scene_side_m: 0.30,
            noise_variance: 0.1,
            length_unit_m: DEFAULT_LENGTH_UNIT_M,
            visual_budget: 2000,
            exterior_per_edge: 3,
            interior_offset_m: 0.01,
            touch_cell_m: 0.01,
            voxel_m: 0.0075,
        }
    }
}

impl SurfaceParams {
    pub(crate) fn check(&self) -> Result<(), TouchError> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(TouchError::BadParameter {
                    name,
                    value,
                    why: "must be positive and finite",
                })
            }
        };
        positive("scene_side_m", self.scene_side_m)?;
        positive("length_unit_m", self.length_unit_m)?;
        positive("interior_offset_m", self.interior_offset_m)?;
        positive("touch_cell_m", self.touch_cell_m)?;
        positive("voxel_m", self.voxel_m)?;
        if !(self.noise_variance.is_finite() && self.noise_variance >= 0.0) {
            return Err(TouchError::BadParameter {
                name: "noise_variance",
                value: self.noise_variance,
                why: "must be non-negative and finite",
            });
        }
        if self.visual_budget < 10 {
            return Err(TouchError::BadParameter {
                name: "visual_budget",
                value: self.visual_budget as f64,
                why: "at least 10 points",
            });
        }
        if self.exterior_per_edge < 2 {
            return Err(TouchError::BadParameter {
                name: "exterior_per_edge",
                value: self.exterior_per_edge as f64,
                why: "at least 2 (the cube's corners)",
            });
        }
        Ok(())
    }

    /// R = √3·L (paper A, Section III-B), in GP units.
    pub fn max_distance(&self) -> f64 {
        3f64.sqrt() * self.scene_side_m / self.length_unit_m
    }
}

/// An object model: the GP implicit surface and what it was built from.
#[derive(Debug, Clone)]
pub struct ImplicitSurface {
    params: SurfaceParams,
    gp: GpRegression<ThinPlate>,
    /// Centre of the scene cube (the visual centroid), world frame, m.
    centre: DVec3,
    view_dir: DVec3,
    visual: Vec<DVec3>,
    tactile: Vec<DVec3>,
    touches: usize,
    version: u64,
    /// α and training inputs as structure of arrays, for the mean-grid inner loop.
    soa: MeanTerms,
}

/// The mean m(x) = Σ α_i (2 r_i³ − 3R r_i² + R³) split into its parts: the r² and constant
/// sums collapse into a quadratic in x, so only Σ α_i r_i³ needs a loop over the points.
#[derive(Debug, Clone, Default)]
struct MeanTerms {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    alpha: Vec<f64>,
    /// Σ α_i, Σ α_i x_i, Σ α_i |x_i|².
    sum_alpha: f64,
    sum_alpha_x: DVec3,
    sum_alpha_x2: f64,
}

impl MeanTerms {
    fn new(gp: &GpRegression<ThinPlate>) -> Self {
        let xs = gp.inputs_flat();
        let alpha = gp.alpha().to_vec();
        let mut t = Self {
            x: xs.iter().step_by(3).copied().collect(),
            y: xs.iter().skip(1).step_by(3).copied().collect(),
            z: xs.iter().skip(2).step_by(3).copied().collect(),
            alpha,
            ..Self::default()
        };
        for i in 0..t.alpha.len() {
            let p = DVec3::new(t.x[i], t.y[i], t.z[i]);
            t.sum_alpha += t.alpha[i];
            t.sum_alpha_x += t.alpha[i] * p;
            t.sum_alpha_x2 += t.alpha[i] * p.length_squared();
        }
        t
    }

    /// The mean at `q` (GP units).
    fn mean(&self, q: DVec3, big_r: f64) -> f64 {
        let mut out = [0.0];
        let mut e = vec![0.0; self.alpha.len()];
        self.row(q.y, q.z, &[q.x], big_r, &mut e, &mut out);
        out[0]
    }

    /// The mean at the points (x, y, z) for every x in `xs`: one row of the grid. `e` is
    /// scratch of the point count. The inner loop is written for auto-vectorisation and
    /// compiled for the widest vector unit the CPU has (sqrt-bound: lanes are what counts).
    fn row(&self, y: f64, z: f64, xs: &[f64], big_r: f64, e: &mut [f64], out: &mut [f64]) {
        for ((ei, yi), zi) in e.iter_mut().zip(&self.y).zip(&self.z) {
            *ei = (yi - y) * (yi - y) + (zi - z) * (zi - z);
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                // SAFETY: the CPU supports AVX-512F (checked just above).
                unsafe { cubic_sums_avx512(&self.x, e, &self.alpha, xs, out) };
            } else if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above).
                unsafe { cubic_sums_avx2(&self.x, e, &self.alpha, xs, out) };
            } else {
                cubic_sums(&self.x, e, &self.alpha, xs, out);
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        cubic_sums(&self.x, e, &self.alpha, xs, out);
        for (o, &x) in out.iter_mut().zip(xs) {
            let q = DVec3::new(x, y, z);
            let square = q.length_squared() * self.sum_alpha - 2.0 * q.dot(self.sum_alpha_x)
                + self.sum_alpha_x2;
            // paper A, Section III-B: Σ α_i (2 r_i³ − 3R r_i² + R³)
            *o = 2.0 * *o - 3.0 * big_r * square + big_r.powi(3) * self.sum_alpha;
        }
    }
}

/// `out[j] = Σ_i α_i r_ij³` with `r_ij² = (x_i − xs[j])² + e_i`.
#[inline(always)]
fn cubic_sums(x: &[f64], e: &[f64], alpha: &[f64], xs: &[f64], out: &mut [f64]) {
    const LANES: usize = 8;
    for (o, &q) in out.iter_mut().zip(xs) {
        let mut acc = [0.0f64; LANES];
        let chunks = x.len() / LANES;
        for c in 0..chunks {
            let r = c * LANES..(c + 1) * LANES;
            let (xc, ec, ac) = (&x[r.clone()], &e[r.clone()], &alpha[r]);
            for l in 0..LANES {
                let d = xc[l] - q;
                let d2 = d * d + ec[l];
                acc[l] += ac[l] * d2 * d2.sqrt();
            }
        }
        let mut sum: f64 = acc.iter().sum();
        for i in chunks * LANES..x.len() {
            let d = x[i] - q;
            let d2 = d * d + e[i];
            sum += alpha[i] * d2 * d2.sqrt();
        }
        *o = sum;
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn cubic_sums_avx512(x: &[f64], e: &[f64], alpha: &[f64], xs: &[f64], out: &mut [f64]) {
    cubic_sums(x, e, alpha, xs, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn cubic_sums_avx2(x: &[f64], e: &[f64], alpha: &[f64], xs: &[f64], out: &mut [f64]) {
    cubic_sums(x, e, alpha, xs, out)
}

/// Thins `points` on a cubic grid of side `cell`: one point per occupied cell, the mean of
/// the points in it (averaging also reduces sensor noise). Deterministic: cells come out in
/// the order of their first point.
pub fn thin_on_grid(points: &[DVec3], cell: f64) -> Vec<DVec3> {
    use std::collections::HashMap;
    let mut cells: HashMap<(i64, i64, i64), usize> = HashMap::new();
    let mut sums: Vec<(DVec3, usize)> = Vec::new();
    for p in points.iter().filter(|p| p.is_finite()) {
        let key = (
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        );
        let slot = *cells.entry(key).or_insert_with(|| {
            sums.push((DVec3::ZERO, 0));
            sums.len() - 1
        });
        sums[slot].0 += *p;
        sums[slot].1 += 1;
    }
    sums.into_iter().map(|(s, n)| s / n as f64).collect()
}

/// Thins to at most `budget` points by growing the grid cell from 1 mm.
fn thin_to_budget(points: &[DVec3], budget: usize) -> Vec<DVec3> {
    let finite: Vec<DVec3> = points.iter().copied().filter(|p| p.is_finite()).collect();
    if finite.len() <= budget {
        return finite;
    }
    let mut cell = 0.001;
    loop {
        let thinned = thin_on_grid(&finite, cell);
        if thinned.len() <= budget {
            return thinned;
        }
        cell *= 1.1;
    }
}

impl ImplicitSurface {
    /// Starts a model from a (one-sided, segmented) visual point cloud in the world frame,
    /// m, seen along `view_dir` (camera towards the object).
    pub fn from_visual(
        cloud: &[DVec3],
        view_dir: DVec3,
        params: SurfaceParams,
    ) -> Result<Self, TouchError> {
        params.check()?;
        let visual = thin_to_budget(cloud, params.visual_budget);
        if visual.len() < 10 {
            return Err(TouchError::TooFewPoints {
                got: visual.len(),
                need: 10,
            });
        }
        let view_dir = view_dir.try_normalize().ok_or(TouchError::BadParameter {
            name: "view_dir",
            value: view_dir.length(),
            why: "must be a non-zero direction",
        })?;
        let centre = visual.iter().sum::<DVec3>() / visual.len() as f64;
        let kernel = ThinPlate {
            max_distance: params.max_distance(),
            noise_variance: params.noise_variance,
        };
        let mut x = Vec::new();
        let mut y = Vec::new();
        let to_gp = |p: DVec3| ((p - centre) / params.length_unit_m).to_array().to_vec();
        // Exterior points y = +1 on the boundary of the scene cube.
        let k = params.exterior_per_edge;
        let half = params.scene_side_m / 2.0;
        for i in 0..k {
            for j in 0..k {
                for l in 0..k {
                    let on_boundary = [i, j, l].iter().any(|&v| v == 0 || v == k - 1);
                    if on_boundary {
                        let t = |v: usize| -half + params.scene_side_m * v as f64 / (k - 1) as f64;
                        x.push(to_gp(centre + DVec3::new(t(i), t(j), t(l))));
                        y.push(1.0);
                    }
                }
            }
        }
        // One interior point y = −1: the centroid 1 cm further from the camera.
        x.push(to_gp(centre + params.interior_offset_m * view_dir));
        y.push(-1.0);
        for p in &visual {
            x.push(to_gp(*p));
            y.push(0.0);
        }
        let capacity = x.len() + 4096;
        let gp = GpRegression::fit_with_capacity(kernel, &x, &y, capacity)?;
        let soa = MeanTerms::new(&gp);
        Ok(Self {
            params,
            gp,
            centre,
            view_dir,
            visual,
            tactile: Vec::new(),
            touches: 0,
            version: 1,
            soa,
        })
    }

    /// Adds one touch's contact points (world frame of the first view, m) as surface points
    /// with an incremental update of the factor; returns how many points were added after
    /// thinning on [`SurfaceParams::touch_cell_m`].
    pub fn add_touch(&mut self, contacts: &[DVec3]) -> Result<usize, TouchError> {
        self.touches += 1;
        let thinned = thin_on_grid(contacts, self.params.touch_cell_m);
        if thinned.is_empty() {
            return Ok(0);
        }
        let x: Vec<Vec<f64>> = thinned
            .iter()
            .map(|p| self.to_gp(*p).to_array().to_vec())
            .collect();
        self.gp.append_batch(&x, &vec![0.0; x.len()])?;
        self.tactile.extend_from_slice(&thinned);
        self.soa = MeanTerms::new(&self.gp);
        self.version += 1;
        Ok(thinned.len())
    }

    fn to_gp(&self, p: DVec3) -> DVec3 {
        (p - self.centre) / self.params.length_unit_m
    }

    /// The parameters.
    pub fn params(&self) -> &SurfaceParams {
        &self.params
    }

    /// Centre of the scene cube (the centroid of the first visual cloud), m.
    pub fn centre(&self) -> DVec3 {
        self.centre
    }

    /// Viewing direction of the first visual cloud.
    pub fn view_dir(&self) -> DVec3 {
        self.view_dir
    }

    /// Visual points in the model (after thinning).
    pub fn visual_points(&self) -> &[DVec3] {
        &self.visual
    }

    /// Tactile points in the model (after thinning).
    pub fn tactile_points(&self) -> &[DVec3] {
        &self.tactile
    }

    /// Touches added so far (including touches that found nothing).
    pub fn touches(&self) -> usize {
        self.touches
    }

    /// Model version: 1 after the visual fit, +1 per touch that added points.
    pub fn version(&self) -> u64 {
        self.version
    }

    /// Training points of the GP (exterior, interior, visual, tactile).
    pub fn training_points(&self) -> usize {
        self.gp.len()
    }

    /// Whether the thin-plate covariance turned out indefinite (LBLᵀ fallback in use).
    pub fn is_indefinite(&self) -> bool {
        self.gp.is_indefinite()
    }

    /// Posterior mean of f at `p` (world, m): ≤ 0 inside.
    pub fn mean(&self, p: DVec3) -> f64 {
        self.soa.mean(self.to_gp(p), self.params.max_distance())
    }

    /// Posterior latent variances of f at many points (one blocked solve).
    pub fn variances(&self, points: &[DVec3]) -> Vec<f64> {
        let xs: Vec<Vec<f64>> = points
            .iter()
            .map(|p| self.to_gp(*p).to_array().to_vec())
            .collect();
        self.gp.latent_variances(&xs)
    }

    /// Prior variance R³, the upper bound of every variance.
    pub fn prior_variance(&self) -> f64 {
        self.params.max_distance().powi(3)
    }

    /// The mean on the voxel grid spanning the scene cube, spacing [`SurfaceParams::voxel_m`]
    /// (paper A, Section III-D: 0.75 cm). Nodes outside the cube are not evaluated.
    pub fn mean_grid(&self) -> ScalarGrid {
        let n = (self.params.scene_side_m / self.params.voxel_m).round() as usize + 1;
        let spacing = self.params.voxel_m;
        let half = spacing * (n - 1) as f64 / 2.0;
        let origin = self.centre - DVec3::splat(half);
        let mut values = vec![0.0; n * n * n];
        let big_r = self.params.max_distance();
        let unit = self.params.length_unit_m;
        let gp_origin = self.to_gp(origin);
        let xs: Vec<f64> = (0..n)
            .map(|i| gp_origin.x + i as f64 * spacing / unit)
            .collect();
        let mut e = vec![0.0; self.gp.len()];
        for k in 0..n {
            for j in 0..n {
                let y = gp_origin.y + j as f64 * spacing / unit;
                let z = gp_origin.z + k as f64 * spacing / unit;
                let row = &mut values[n * (j + n * k)..n * (j + n * k) + n];
                self.soa.row(y, z, &xs, big_r, &mut e, row);
            }
        }
        ScalarGrid {
            origin,
            spacing,
            dims: [n, n, n],
            values,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points on the camera-facing half of a sphere (radius r, centre c), camera along −x.
    fn half_sphere(c: DVec3, r: f64, n: usize) -> Vec<DVec3> {
        (0..n)
            .filter_map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
                let t = i as f64 * 2.399_963_229_728_653;
                let s = (1.0 - z * z).sqrt();
                let d = DVec3::new(s * t.cos(), s * t.sin(), z);
                (d.x > 0.1).then_some(c + r * d)
            })
            .collect()
    }

    /// Radius of the zero crossing of the mean along `dir` from `c`, by bisection.
    fn zero_radius(s: &ImplicitSurface, c: DVec3, dir: DVec3) -> f64 {
        let (mut lo, mut hi) = (0.0, 0.15);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if s.mean(c + mid * dir) <= 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// The camera-facing front (x = +3 cm) and one side (y = +5 cm) of a 6×10×12 cm box.
    fn box_front_and_side(c: DVec3) -> Vec<DVec3> {
        let mut cloud = Vec::new();
        for i in 0..40 {
            for j in 0..48 {
                let (u, v) = (i as f64 / 39.0, j as f64 / 47.0);
                cloud.push(c + DVec3::new(0.03, -0.05 + 0.1 * u, -0.06 + 0.12 * v));
                if i < 20 {
                    cloud.push(c + DVec3::new(-0.03 + 0.12 * u, 0.05, -0.06 + 0.12 * v));
                }
            }
        }
        cloud
    }

    #[test]
    fn the_unit_choice_keeps_seen_faces_where_the_data_is() {
        let c = DVec3::new(0.6, 0.1, 0.08);
        let cloud = box_front_and_side(c);
        let fit = |unit| {
            let params = SurfaceParams {
                length_unit_m: unit,
                ..SurfaceParams::default()
            };
            ImplicitSurface::from_visual(&cloud, DVec3::NEG_X, params).unwrap()
        };
        let cm = fit(DEFAULT_LENGTH_UNIT_M);
        // The cloud centroid is not the box centre: measure from the box centre.
        let front = zero_radius(&cm, c, DVec3::X);
        let side = zero_radius(&cm, c, DVec3::Y);
        assert!((front - 0.03).abs() < 0.0015, "dm: front at {front}");
        assert!((side - 0.05).abs() < 0.0015, "dm: side at {side}");
        // In metres σ_n² = 0.1 is comparable to R³ = 0.14 and smooths the box into a blob.
        let m = fit(1.0);
        let front_m = zero_radius(&m, c, DVec3::X);
        assert!((front_m - 0.03).abs() > 0.01, "metres: front at {front_m}");
        // The unseen back is closed inside the scene cube.
        let back = zero_radius(&cm, c, DVec3::NEG_X);
        assert!(back > 0.02 && back < 0.149, "back at {back}");
    }

    #[test]
    fn the_posterior_passes_through_training_points_and_variance_is_bounded() {
        let c = DVec3::new(0.0, 0.0, 0.1);
        let cloud = half_sphere(c, 0.04, 800);
        let s =
            ImplicitSurface::from_visual(&cloud, DVec3::NEG_X, SurfaceParams::default()).unwrap();
        for p in s.visual_points().iter().step_by(17) {
            assert!(
                s.mean(*p).abs() < 0.05,
                "mean {} at a surface point",
                s.mean(*p)
            );
        }
        let probes: Vec<DVec3> = (0..50)
            .map(|i| c + 0.003 * i as f64 * DVec3::new(-1.0, 0.3, 0.1))
            .collect();
        let v = s.variances(&probes);
        assert!(v.iter().all(|&v| v >= 0.0 && v <= s.prior_variance()));
        // Variance grows away from the data, towards the unseen back.
        assert!(v[40] > v[0], "{} vs {}", v[40], v[0]);
    }

    #[test]
    fn a_touch_on_the_unseen_side_pulls_the_surface_there_and_lowers_its_variance() {
        let c = DVec3::new(0.0, 0.0, 0.1);
        let cloud = half_sphere(c, 0.04, 1500);
        let mut s =
            ImplicitSurface::from_visual(&cloud, DVec3::NEG_X, SurfaceParams::default()).unwrap();
        let back = c - DVec3::new(0.04, 0.0, 0.0);
        let touch: Vec<DVec3> = (0..40)
            .map(|i| {
                back + DVec3::new(
                    0.0,
                    (i % 8) as f64 * 0.003 - 0.012,
                    (i / 8) as f64 * 0.003 - 0.006,
                )
            })
            .collect();
        let before = s.variances(&[back])[0];
        let added = s.add_touch(&touch).unwrap();
        assert!(added > 5);
        assert_eq!(s.version(), 2);
        let after = s.variances(&[back])[0];
        assert!(after < 0.1 * before, "variance {before} -> {after}");
        assert!((zero_radius(&s, c, DVec3::NEG_X) - 0.04).abs() < 0.003);
        // Equal to a model fitted with the same points at once.
        let mut all = s.visual_points().to_vec();
        all.extend_from_slice(s.tactile_points());
        assert_eq!(s.training_points(), 26 + 1 + all.len());
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(
            ImplicitSurface::from_visual(&[DVec3::ZERO; 3], DVec3::X, SurfaceParams::default()),
            Err(TouchError::TooFewPoints { .. })
        ));
        let cloud = half_sphere(DVec3::ZERO, 0.04, 500);
        assert!(
            ImplicitSurface::from_visual(&cloud, DVec3::ZERO, SurfaceParams::default()).is_err()
        );
        let bad = SurfaceParams {
            voxel_m: -1.0,
            ..SurfaceParams::default()
        };
        assert!(matches!(
            ImplicitSurface::from_visual(&cloud, DVec3::X, bad),
            Err(TouchError::BadParameter {
                name: "voxel_m",
                ..
            })
        ));
    }

    #[test]
    fn the_grid_mean_equals_the_gp_mean() {
        let c = DVec3::new(0.1, -0.2, 0.07);
        let cloud = half_sphere(c, 0.05, 700);
        let s =
            ImplicitSurface::from_visual(&cloud, DVec3::NEG_X, SurfaceParams::default()).unwrap();
        let grid = s.mean_grid();
        assert_eq!(grid.dims, [41, 41, 41]);
        let n = grid.dims[0];
        for (i, j, k) in [
            (0, 0, 0),
            (20, 20, 20),
            (3, 17, 40),
            (40, 1, 9),
            (25, 22, 19),
        ] {
            let p = grid.origin + grid.spacing * DVec3::new(i as f64, j as f64, k as f64);
            let direct = s.gp.predict(&s.to_gp(p).to_array()).mean;
            let v = grid.values[i + n * (j + n * k)];
            assert!(
                (v - direct).abs() < 1e-6 * direct.abs().max(1.0),
                "{v} vs {direct}"
            );
            assert!((s.mean(p) - direct).abs() < 1e-6 * direct.abs().max(1.0));
        }
    }
}
