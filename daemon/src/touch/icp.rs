//! Rigid point-to-point ICP (Besl & McKay 1992) with trimming (Chetverikov et al. 2002)
//! and Horn's (1987) closed-form quaternion fit; used to register the stereo clouds before
//! and after a touch so new measurements can be mapped back to the original frame.

use faer::{Mat, Side};
use glam::{DQuat, DVec3};
use thiserror::Error;

/// Parameters of [`icp`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IcpParams {
    /// Maximum number of correspondence/fit iterations.
    pub max_iterations: usize,
    /// Pairs farther apart than this (input units, metres by default) are ignored.
    pub max_correspondence_distance: f64,
    /// Stop when an update moves no source point by more than this (input units).
    pub tolerance: f64,
    /// Fraction in `[0, 1)` of worst pairs dropped each iteration (Trimmed ICP), which makes
    /// the fit robust to partial overlap; should exceed the expected non-overlapping share.
    pub trim_fraction: f64,
}

impl Default for IcpParams {
    /// Defaults for table-top objects measured in metres.
    fn default() -> Self {
        Self {
            max_iterations: 50,
            max_correspondence_distance: 0.05,
            tolerance: 1e-5,
            trim_fraction: 0.1,
        }
    }
}

/// Result of [`icp`]: the rigid transform `p ↦ rotation·p + translation` mapping source to target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IcpResult {
    /// Rotation (unit quaternion).
    pub rotation: DQuat,
    /// Translation, applied after the rotation.
    pub translation: DVec3,
    /// Iterations performed.
    pub iterations: usize,
    /// RMS residual of the kept pairs in the last fit.
    pub rms: f64,
    /// Kept pairs in the last iteration divided by the number of source points.
    pub inlier_fraction: f64,
    /// Whether the update fell below the tolerance before `max_iterations`.
    pub converged: bool,
}

impl IcpResult {
    /// Maps a point from the source frame into the target frame.
    pub fn transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation * p + self.translation
    }

    /// Maps a point from the target frame back into the source frame.
    pub fn inverse_transform_point(&self, p: DVec3) -> DVec3 {
        self.rotation.inverse() * (p - self.translation)
    }
}

/// Errors of [`icp`].
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IcpError {
    /// Source or target has fewer than three points.
    #[error("too few points: source {source_len}, target {target_len} (need >= 3 each)")]
    TooFewPoints {
        /// Number of source points.
        source_len: usize,
        /// Number of target points.
        target_len: usize,
    },
    /// A point or the initial transform contains NaN/inf, or the initial rotation is zero.
    #[error("non-finite input")]
    NonFinite,
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    InvalidParams(&'static str),
    /// Fewer than three pairs survived distance gating and trimming.
    #[error("only {0} correspondences within range (need >= 3)")]
    TooFewCorrespondences(usize),
    /// The 4×4 eigen-solver did not converge.
    #[error("eigendecomposition failed")]
    Eigen,
}

/// Finds the rigid transform `T` with `T·source ≈ target`, starting from `initial`
/// (rotation, translation). Each iteration pairs every transformed source point with its
/// nearest target point, keeps the best `1 − trim_fraction` within range, and refits `T` on
/// the original source points in closed form (so no drift from composing increments).
pub fn icp(
    source: &[DVec3],
    target: &[DVec3],
    initial: (DQuat, DVec3),
    params: &IcpParams,
) -> Result<IcpResult, IcpError> {
    icp_to_tree(source, &KdTree::new(target), initial, params)
}

/// [`icp`] against a target whose kd-tree is built once, for a fixed target (the first
/// view) that many sources are registered to.
pub fn icp_to_tree(
    source: &[DVec3],
    tree: &KdTree,
    initial: (DQuat, DVec3),
    params: &IcpParams,
) -> Result<IcpResult, IcpError> {
    let target = tree.points();
    if source.len() < 3 || target.len() < 3 {
        return Err(IcpError::TooFewPoints {
            source_len: source.len(),
            target_len: target.len(),
        });
    }
    let (q0, t0) = initial;
    if !source.iter().chain(target).all(|p| p.is_finite()) || !q0.is_finite() || !t0.is_finite() {
        return Err(IcpError::NonFinite);
    }
    if q0.length_squared() < 1e-24 {
        return Err(IcpError::NonFinite);
    }
    if !(0.0..1.0).contains(&params.trim_fraction) {
        return Err(IcpError::InvalidParams("trim_fraction must be in [0, 1)"));
    }
    if params.max_correspondence_distance.is_nan() || params.max_correspondence_distance <= 0.0 {
        return Err(IcpError::InvalidParams(
            "max_correspondence_distance must be > 0",
        ));
    }
    if params.tolerance.is_nan() || params.tolerance < 0.0 {
        return Err(IcpError::InvalidParams("tolerance must be >= 0"));
    }

    // Source extent bounds how far a rotation change can move any point (convergence test).
    let centroid = source.iter().copied().sum::<DVec3>() / source.len() as f64;
    let radius = source
        .iter()
        .map(|p| p.distance(centroid))
        .fold(0.0, f64::max);
    let keep = ((1.0 - params.trim_fraction) * source.len() as f64).ceil() as usize;
    let max_d2 = params.max_correspondence_distance.powi(2);

    let (mut q, mut t) = (q0.normalize(), t0);
    let mut pairs: Vec<(f64, usize, DVec3)> = Vec::with_capacity(source.len());
    let mut result = IcpResult {
        rotation: q,
        translation: t,
        iterations: 0,
        rms: f64::NAN,
        inlier_fraction: 0.0,
        converged: false,
    };
    for it in 1..=params.max_iterations {
        pairs.clear();
        // The target has ≥ 3 points (checked above), so every query finds a neighbour.
        pairs.extend(source.iter().enumerate().filter_map(|(i, &p)| {
            let (nn, d2) = tree.nearest(q * p + t)?;
            Some((d2, i, nn))
        }));
        // Trimmed ICP: keep the `keep` smallest residuals, then gate by distance.
        if keep < pairs.len() {
            pairs.select_nth_unstable_by(keep, |a, b| a.0.total_cmp(&b.0));
            pairs.truncate(keep);
        }
        pairs.retain(|pr| pr.0 <= max_d2);
        if pairs.len() < 3 {
            return Err(IcpError::TooFewCorrespondences(pairs.len()));
        }
        let (qn, tn, rms) = horn_fit(source, &pairs)?;
        // Largest displacement of any source point caused by this update:
        // |ΔR·c + Δt| + θ·r, with θ the rotation change (|ΔR·d| ≤ θ|d|).
        let dtheta = (qn * q.inverse())
            .normalize()
            .angle_between(DQuat::IDENTITY);
        let moved = (qn * centroid + tn - (q * centroid + t)).length() + dtheta * radius;
        (q, t) = (qn, tn);
        result = IcpResult {
            rotation: q,
            translation: t,
            iterations: it,
            rms,
            inlier_fraction: pairs.len() as f64 / source.len() as f64,
            converged: moved <= params.tolerance,
        };
        if result.converged {
            break;
        }
    }
    Ok(result)
}

/// Horn (1987), "Closed-form solution of absolute orientation using unit quaternions":
/// the optimal rotation is the eigenvector of the largest eigenvalue of the symmetric 4×4
/// matrix N built from the cross-covariance S of the centred pairs; t = q̄ − R·p̄.
fn horn_fit(
    source: &[DVec3],
    pairs: &[(f64, usize, DVec3)],
) -> Result<(DQuat, DVec3, f64), IcpError> {
    let n = pairs.len() as f64;
    let ps = pairs.iter().map(|&(_, i, _)| source[i]).sum::<DVec3>() / n;
    let qs = pairs.iter().map(|&(_, _, q)| q).sum::<DVec3>() / n;
    let mut s = [[0.0; 3]; 3]; // s[a][b] = Σ p'_a q'_b
    for &(_, i, q) in pairs {
        let (a, b) = ((source[i] - ps).to_array(), (q - qs).to_array());
        for (r, row) in s.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v += a[r] * b[c];
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = s;
    let nm = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let evd = Mat::from_fn(4, 4, |i, j| nm[i][j])
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| IcpError::Eigen)?;
    let u = evd.U(); // eigenvalues ascending: last column is the maximiser
    let rot = DQuat::from_xyzw(u[(1, 3)], u[(2, 3)], u[(3, 3)], u[(0, 3)]).normalize();
    if !rot.is_finite() {
        return Err(IcpError::Eigen);
    }
    let trans = qs - rot * ps;
    let sse: f64 = pairs
        .iter()
        .map(|&(_, i, q)| (rot * source[i] + trans).distance_squared(q))
        .sum();
    Ok((rot, trans, (sse / n).sqrt()))
}

/// Static, implicit 3-D kd-tree (median split, axis cycling with depth): the points are
/// reordered so that every subrange's middle element is its splitting node. Written here
/// because no kd-tree crate is vendored and exact NN on ≤ 50k points needs ~50 lines.
#[derive(Debug, Clone)]
pub struct KdTree {
    pts: Vec<DVec3>,
}

impl KdTree {
    /// Builds the tree over a copy of `points`.
    pub fn new(points: &[DVec3]) -> Self {
        let mut pts = points.to_vec();
        Self::build(&mut pts, 0);
        Self { pts }
    }

    fn build(pts: &mut [DVec3], depth: usize) {
        if pts.len() <= 1 {
            return;
        }
        let (mid, axis) = (pts.len() / 2, depth % 3);
        pts.select_nth_unstable_by(mid, |a, b| a[axis].total_cmp(&b[axis]));
        let (left, right) = pts.split_at_mut(mid);
        Self::build(left, depth + 1);
        Self::build(&mut right[1..], depth + 1);
    }

    /// The stored points (in tree order).
    pub fn points(&self) -> &[DVec3] {
        &self.pts
    }

    /// Nearest stored point to `q` and its squared distance; `None` for an empty tree.
    pub fn nearest(&self, q: DVec3) -> Option<(DVec3, f64)> {
        let mut best = (*self.pts.first()?, f64::INFINITY);
        Self::search(&self.pts, q, 0, &mut best);
        Some(best)
    }

    fn search(pts: &[DVec3], q: DVec3, depth: usize, best: &mut (DVec3, f64)) {
        if pts.is_empty() {
            return;
        }
        let (mid, axis) = (pts.len() / 2, depth % 3);
        let p = pts[mid];
        let d2 = p.distance_squared(q);
        if d2 < best.1 {
            *best = (p, d2);
        }
        let diff = q[axis] - p[axis];
        let (near, far) = if diff < 0.0 {
            (&pts[..mid], &pts[mid + 1..])
        } else {
            (&pts[mid + 1..], &pts[..mid])
        };
        Self::search(near, q, depth + 1, best);
        // Visit the far side only if the splitting plane is closer than the current best.
        if diff * diff < best.1 {
            Self::search(far, q, depth + 1, best);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::touch::test_rng::TestRng as Rng;

    trait Noise {
        fn noise(&mut self, s: f64) -> DVec3;
    }

    impl Noise for Rng {
        /// Isotropic Gaussian noise of standard deviation `s`.
        fn noise(&mut self, s: f64) -> DVec3 {
            DVec3::new(self.normal(), self.normal(), self.normal()) * s
        }
    }

    /// Camera-facing part of a scene: two faces of a 10 cm box and the front half of a
    /// cylinder (r = 3 cm, h = 12 cm) beside it (noise-free surface samples).
    fn scene(rng: &mut Rng, n: usize) -> Vec<DVec3> {
        (0..n)
            .map(|i| {
                let (u, v) = (rng.next_f64(), rng.next_f64());
                match i % 3 {
                    0 => DVec3::new(u * 0.1, v * 0.1, 0.0),
                    1 => DVec3::new(0.0, u * 0.1, v * 0.1),
                    _ => {
                        let a = std::f64::consts::PI * u;
                        DVec3::new(0.18 + 0.03 * a.cos(), 0.03 * a.sin(), v * 0.12)
                    }
                }
            })
            .collect()
    }

    /// Two scans of the same surface samples with independent 1 mm noise; the second one is
    /// expressed in the pre-motion frame, i.e. `target ≈ T·source`.
    fn scans(rng: &mut Rng, surface: &[DVec3], q: DQuat, t: DVec3) -> (Vec<DVec3>, Vec<DVec3>) {
        let target = surface.iter().map(|&p| p + rng.noise(0.001)).collect();
        let source = surface
            .iter()
            .map(|&p| q.inverse() * (p + rng.noise(0.001) - t))
            .collect();
        (source, target)
    }

    fn known_motion() -> (DQuat, DVec3) {
        let axis = DVec3::new(0.3, -0.5, 0.8).normalize();
        (
            DQuat::from_axis_angle(axis, 4f64.to_radians()),
            DVec3::new(0.006, -0.005, 0.006),
        )
    }

    fn check(res: &IcpResult, q: DQuat, t: DVec3) {
        let ang = res.rotation.angle_between(q).to_degrees();
        let dt = (res.translation - t).length();
        assert!(ang < 0.3, "rotation error {ang}°");
        assert!(dt < 1e-3, "translation error {dt} m");
    }

    #[test]
    fn recovers_known_motion() {
        let mut rng = Rng::new(1);
        let surface = scene(&mut rng, 2000);
        let (q, t) = known_motion();
        let (source, target) = scans(&mut rng, &surface, q, t);
        let init = (DQuat::IDENTITY, DVec3::ZERO);
        let res = icp(&source, &target, init, &IcpParams::default()).unwrap();
        assert!(res.converged);
        check(&res, q, t);
        let p = DVec3::new(0.05, 0.02, 0.07);
        assert!(
            res.inverse_transform_point(res.transform_point(p))
                .distance(p)
                < 1e-12
        );
    }

    #[test]
    fn identical_clouds_give_identity() {
        let cloud = scene(&mut Rng::new(2), 1000);
        let res = icp(
            &cloud,
            &cloud,
            (DQuat::IDENTITY, DVec3::ZERO),
            &IcpParams::default(),
        )
        .unwrap();
        assert!(res.converged && res.rms < 1e-12);
        assert!(res.rotation.angle_between(DQuat::IDENTITY) < 1e-9);
        assert!(res.translation.length() < 1e-12);
    }

    #[test]
    fn partial_overlap_recovered_by_trimming() {
        let mut rng = Rng::new(3);
        let surface = scene(&mut rng, 2000);
        let (q, t) = known_motion();
        let (mut source, target) = scans(&mut rng, &surface, q, t);
        // Source sees 80 % of the target surface plus 20 % points on a plate 1–3 cm behind
        // the box that the target never saw (all within the correspondence gate).
        source.truncate(1600);
        source.extend((0..400).map(|_| {
            let p = DVec3::new(
                rng.uniform(0.0, 0.1),
                rng.uniform(0.0, 0.1),
                rng.uniform(-0.03, -0.01),
            );
            q.inverse() * (p - t)
        }));
        let params = IcpParams {
            trim_fraction: 0.25,
            ..IcpParams::default()
        };
        let res = icp(&source, &target, (DQuat::IDENTITY, DVec3::ZERO), &params).unwrap();
        check(&res, q, t);
        assert!((res.inlier_fraction - 0.75).abs() < 1e-9);
        // Without trimming the unseen plate drags the estimate away.
        let plain = IcpParams {
            trim_fraction: 0.0,
            ..params
        };
        let bad = icp(&source, &target, (DQuat::IDENTITY, DVec3::ZERO), &plain).unwrap();
        assert!((bad.translation - t).length() > 2e-3);
    }

    #[test]
    fn rejects_bad_input() {
        let two = [DVec3::ZERO, DVec3::X];
        let three = [DVec3::ZERO, DVec3::X, DVec3::Y];
        let init = (DQuat::IDENTITY, DVec3::ZERO);
        let p = IcpParams::default();
        assert!(matches!(
            icp(&two, &three, init, &p),
            Err(IcpError::TooFewPoints { .. })
        ));
        assert!(matches!(
            icp(&three, &two, init, &p),
            Err(IcpError::TooFewPoints { .. })
        ));
        let bad = [DVec3::ZERO, DVec3::X, DVec3::NAN];
        assert_eq!(icp(&bad, &three, init, &p), Err(IcpError::NonFinite));
        let far = [DVec3::splat(10.0), DVec3::splat(11.0), DVec3::splat(12.0)];
        assert_eq!(
            icp(&far, &three, init, &p),
            Err(IcpError::TooFewCorrespondences(0))
        );
    }

    #[test]
    fn kdtree_matches_brute_force() {
        let mut rng = Rng::new(4);
        let pts: Vec<DVec3> = (0..500).map(|_| rng.noise(1.0)).collect();
        let tree = KdTree::new(&pts);
        for _ in 0..200 {
            let q = rng.noise(1.2);
            let bf = pts
                .iter()
                .map(|p| p.distance_squared(q))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(tree.nearest(q).unwrap().1, bf);
        }
    }
}
