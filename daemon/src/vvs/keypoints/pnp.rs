//! Robust perspective-n-point: the pose of a calibrated pinhole camera from 3-D points and
//! their observed pixels, some of which may be wrong matches. RANSAC over minimal samples of
//! four correspondences (P3P on three, the fourth picks among P3P's up to four solutions),
//! then Levenberg–Marquardt on the reprojection error of the inliers.
//!
//! Everything here is small fixed-size linear algebra written out by hand, so a RANSAC
//! iteration allocates nothing.

// The negated comparisons (`!(x > 0.0)`) are deliberate: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

use glam::{DAffine3, DMat3, DQuat, DVec3};
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::render::PinholeCamera;

/// Settings of [`solve_pnp_ransac`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PnpParams {
    /// The most RANSAC samples drawn (degenerate samples count too, so the loop always ends).
    pub max_iterations: usize,
    /// A correspondence is an inlier when its reprojection error is below this, px.
    pub inlier_px: f64,
    /// Probability of having drawn at least one all-inlier sample at which RANSAC stops early
    /// (the needed sample count follows from the best inlier ratio so far).
    pub confidence: f64,
    /// The fewest inliers a pose must explain to be returned (at least 4 whatever this says).
    pub min_inliers: usize,
    /// Seed of the sampler: the same input and seed give the same answer.
    pub seed: u64,
}

impl Default for PnpParams {
    fn default() -> Self {
        Self {
            max_iterations: 500,
            inlier_px: 4.0,
            confidence: 0.999,
            min_inliers: 8,
            seed: 0,
        }
    }
}

/// A pose found by [`solve_pnp_ransac`].
#[derive(Debug, Clone, PartialEq)]
pub struct PnpResult {
    /// The transform from world to the camera's optical frame (x right, y down, z forward).
    pub camera_from_world: DAffine3,
    /// Indices into the input of the correspondences the final refinement used, ascending.
    pub inliers: Vec<usize>,
    /// Root-mean-square reprojection error over `inliers` at `camera_from_world`, px.
    pub rms_px: f64,
}

/// The pose of `camera` from world-frame 3-D `points` and their observed `pixels` (same
/// length; pixel (u, v) has its centre at (u + 0.5, v + 0.5), as
/// [`PinholeCamera::project`] has it), robust to wrong correspondences.
///
/// `None` when there are fewer than 4 correspondences, the lengths differ, the camera's focal
/// lengths or `params.inlier_px` are not positive, no hypothesis reaches `params.min_inliers`
/// inliers, or the input is degenerate (e.g. all points on one line). Non-finite
/// correspondences are never inliers.
pub fn solve_pnp_ransac(
    points: &[DVec3],
    pixels: &[[f64; 2]],
    camera: &PinholeCamera,
    params: &PnpParams,
) -> Option<PnpResult> {
    let n = points.len();
    if n < 4 || pixels.len() != n {
        return None;
    }
    let k = Intrinsics::new(camera)?;
    // Four correspondences are the least that over-determine the six pose parameters.
    let min_inliers = params.min_inliers.max(4);
    let threshold_sq = params.inlier_px * params.inlier_px;
    if !(threshold_sq > 0.0) {
        return None;
    }
    let bearings: Vec<DVec3> = pixels.iter().map(|&px| k.bearing(px)).collect();
    let mut rng = SmallRng::seed_from_u64(params.seed);

    // Best hypothesis: (pose, inlier count, truncated squared error). Ties in the count go to
    // the smaller error, which picks the tighter of equally supported poses.
    let mut best: Option<(DAffine3, usize, f64)> = None;
    let mut needed = params.max_iterations;
    let mut iteration = 0;
    while iteration < needed {
        iteration += 1;
        let sample = draw_sample(&mut rng, n);
        let Some(pose) = hypothesis(points, &bearings, pixels, &k, sample) else {
            continue;
        };
        let (count, cost) = score(&pose, points, pixels, &k, threshold_sq);
        let better = match best {
            None => true,
            Some((_, c, e)) => count > c || (count == c && cost < e),
        };
        if better {
            best = Some((pose, count, cost));
            needed = needed.min(samples_needed(count, n, params.confidence));
        }
    }

    let (pose0, count, _) = best?;
    if count < min_inliers {
        return None;
    }
    let inliers0 = collect_inliers(&pose0, points, pixels, &k, threshold_sq);
    let pose1 = refine(pose0, &inliers0, points, pixels, &k);
    let inliers1 = collect_inliers(&pose1, points, pixels, &k, threshold_sq);
    // The refined pose normally explains at least as many points; if it explains fewer (a
    // hypothesis straddling two structures), keep the set that defined it.
    let inliers = if inliers1.len() >= inliers0.len() {
        inliers1
    } else {
        inliers0
    };
    if inliers.len() < min_inliers {
        return None;
    }
    let pose = refine(pose1, &inliers, points, pixels, &k);
    let cost = sum_sq_error(&pose, &inliers, points, pixels, &k);
    if !cost.is_finite() {
        return None;
    }
    Some(PnpResult {
        camera_from_world: pose,
        rms_px: (cost / inliers.len() as f64).sqrt(),
        inliers,
    })
}

/// The intrinsics in f64, with the half-pixel offset of the pixel-centre convention folded
/// into the principal point.
#[derive(Debug, Clone, Copy)]
struct Intrinsics {
    fx: f64,
    fy: f64,
    ox: f64,
    oy: f64,
}

impl Intrinsics {
    fn new(camera: &PinholeCamera) -> Option<Self> {
        let k = Self {
            fx: camera.fx as f64,
            fy: camera.fy as f64,
            ox: camera.cx as f64 + 0.5,
            oy: camera.cy as f64 + 0.5,
        };
        let ok = k.fx.is_finite() && k.fx > 0.0 && k.fy.is_finite() && k.fy > 0.0;
        (ok && k.ox.is_finite() && k.oy.is_finite()).then_some(k)
    }

    /// Pixel of a camera-frame point (z > 0 assumed by the caller).
    fn project(&self, q: DVec3) -> [f64; 2] {
        [self.fx * q.x / q.z + self.ox, self.fy * q.y / q.z + self.oy]
    }

    /// Unit ray through a pixel.
    fn bearing(&self, px: [f64; 2]) -> DVec3 {
        DVec3::new(
            (px[0] - self.ox) / self.fx,
            (px[1] - self.oy) / self.fy,
            1.0,
        )
        .normalize()
    }

    /// Squared reprojection error of a world point, or `None` when it is not in front.
    fn error_sq(&self, pose: &DAffine3, p: DVec3, px: [f64; 2]) -> Option<f64> {
        let q = pose.transform_point3(p);
        // Written so that NaN fails the test.
        if !(q.z > 0.0) {
            return None;
        }
        let [u, v] = self.project(q);
        let e = (u - px[0]).powi(2) + (v - px[1]).powi(2);
        e.is_finite().then_some(e)
    }
}

/// Four distinct indices below `n` (n ≥ 4).
fn draw_sample(rng: &mut SmallRng, n: usize) -> [usize; 4] {
    let mut s = [0; 4];
    for i in 0..4 {
        s[i] = loop {
            let c = rng.random_range(0..n);
            if !s[..i].contains(&c) {
                break c;
            }
        };
    }
    s
}

/// The pose from a sample: P3P on the first three correspondences, the solution that
/// reprojects the fourth best, provided it has all four in front.
fn hypothesis(
    points: &[DVec3],
    bearings: &[DVec3],
    pixels: &[[f64; 2]],
    k: &Intrinsics,
    s: [usize; 4],
) -> Option<DAffine3> {
    let world = [points[s[0]], points[s[1]], points[s[2]]];
    let rays = [bearings[s[0]], bearings[s[1]], bearings[s[2]]];
    let solutions = p3p(&world, &rays);
    let mut best: Option<(DAffine3, f64)> = None;
    for pose in solutions.as_slice() {
        let in_front = world.iter().all(|&p| pose.transform_point3(p).z > 0.0);
        if !in_front {
            continue;
        }
        let Some(e) = k.error_sq(pose, points[s[3]], pixels[s[3]]) else {
            continue;
        };
        if best.is_none_or(|(_, b)| e < b) {
            best = Some((*pose, e));
        }
    }
    best.map(|(pose, _)| pose)
}

/// Inlier count and the sum of squared errors truncated at the threshold (MSAC's cost, used
/// only to break ties in the count).
fn score(
    pose: &DAffine3,
    points: &[DVec3],
    pixels: &[[f64; 2]],
    k: &Intrinsics,
    threshold_sq: f64,
) -> (usize, f64) {
    let mut count = 0;
    let mut cost = 0.0;
    for (&p, &px) in points.iter().zip(pixels) {
        match k.error_sq(pose, p, px) {
            Some(e) if e < threshold_sq => {
                count += 1;
                cost += e;
            }
            _ => cost += threshold_sq,
        }
    }
    (count, cost)
}

fn collect_inliers(
    pose: &DAffine3,
    points: &[DVec3],
    pixels: &[[f64; 2]],
    k: &Intrinsics,
    threshold_sq: f64,
) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            k.error_sq(pose, points[i], pixels[i])
                .is_some_and(|e| e < threshold_sq)
        })
        .collect()
}

/// RANSAC's sample count for `confidence` at inlier ratio inliers / n, for samples of four
/// (the disambiguating fourth point must be an inlier too).
fn samples_needed(inliers: usize, n: usize, confidence: f64) -> usize {
    let w = inliers as f64 / n as f64;
    let all_inliers = w.powi(4);
    if all_inliers >= 1.0 {
        return 1;
    }
    if !(confidence < 1.0) {
        return usize::MAX;
    }
    if !(confidence > 0.0) {
        return 1;
    }
    // ln_1p keeps precision when a four-inlier sample is rare.
    let k = ((1.0 - confidence).ln() / (-all_inliers).ln_1p()).ceil();
    if k.is_finite() && k >= 1.0 {
        // Saturating: a huge count just means "run to max_iterations".
        k.min(usize::MAX as f64) as usize
    } else {
        usize::MAX
    }
}

/// Up to four P3P poses (camera_from_world).
#[derive(Debug, Clone, Copy)]
struct P3pSolutions {
    poses: [DAffine3; 4],
    len: usize,
}

impl P3pSolutions {
    fn as_slice(&self) -> &[DAffine3] {
        &self.poses[..self.len]
    }
}

/// Minimal solver: the camera poses that see the three world points along the three unit
/// rays (camera frame), each with all three points at positive distance.
///
/// Grunert's 1841 formulation as presented by Haralick, Lee, Ottenberg & Nölle, "Review and
/// analysis of solutions of the three point perspective pose estimation problem" (IJCV 1994),
/// Section 2.1: with distances s1, s2, s3 along the rays, s2 = u s1 and s3 = v s1, the three
/// laws of cosines give two equations in u and v; their difference is linear in u, and
/// substituting u back gives a quartic in v. The quartic's coefficients are multiplied out
/// here from the two equations rather than transcribed, its real roots are bracketed and
/// polished, and the distances are polished by Newton on the laws of cosines themselves.
/// The pose then follows from the three camera-frame points by aligning triangle frames.
fn p3p(world: &[DVec3; 3], rays: &[DVec3; 3]) -> P3pSolutions {
    let mut out = P3pSolutions {
        poses: [DAffine3::IDENTITY; 4],
        len: 0,
    };
    let [p1, p2, p3] = *world;
    let a2 = (p2 - p3).length_squared();
    let b2 = (p1 - p3).length_squared();
    let c2 = (p1 - p2).length_squared();
    let longest = a2.max(b2).max(c2);
    // Collinear (or coincident) points leave the rotation about their line free.
    let area_sq = (p2 - p1).cross(p3 - p1).length_squared();
    if !(area_sq > 1e-12 * longest * longest) {
        return out;
    }
    let [j1, j2, j3] = *rays;
    let cos_a = j2.dot(j3);
    let cos_b = j1.dot(j3);
    let cos_g = j1.dot(j2);
    // Parallel rays carry no information about the distance along them.
    let parallel = 1.0 - 1e-12;
    if !(cos_a.abs() < parallel && cos_b.abs() < parallel && cos_g.abs() < parallel) {
        return out;
    }

    // Law of cosines for the sides a (p2p3), b (p1p3), c (p1p2), divided by s1² and
    // eliminated against b:
    //   (A) u² − 2u cosγ + 1 − (c²/b²)(1 + v² − 2v cosβ) = 0
    //   (B) u² − 2uv cosα + v² − (a²/b²)(1 + v² − 2v cosβ) = 0
    // (A) − (B): 2u (v cosα − cosγ) = (1 − k) v² + 2k cosβ v − (1 + k), k = (a² − c²)/b²,
    // so u = N(v) / D(v) with D = 2 (v cosα − cosγ), and D² · (A) is the quartic
    // N² − 2 cosγ N D + M D² = 0 with M = 1 − (c²/b²)(1 + v² − 2v cosβ).
    let k = (a2 - c2) / b2;
    let r = c2 / b2;
    let num = [-(1.0 + k), 2.0 * k * cos_b, 1.0 - k];
    let den = [-2.0 * cos_g, 2.0 * cos_a];
    let m = [1.0 - r, 2.0 * r * cos_b, -r];
    let nn = poly_mul(&num, &num);
    let nd = poly_mul(&num, &den);
    let dd = poly_mul(&den, &den);
    let mdd = poly_mul(&m, &dd[..3]);
    let mut quartic = [0.0; 5];
    for i in 0..5 {
        quartic[i] = nn[i] - 2.0 * cos_g * nd[i] + mdd[i];
    }

    let mut roots = [0.0; 4];
    let count = real_roots(&quartic, &mut roots);
    let cosines = [cos_a, cos_b, cos_g];
    let sides = [a2, b2, c2];
    for &v in &roots[..count] {
        if !(v > 0.0) {
            continue;
        }
        let d = poly_eval(&den, v);
        if !(d.abs() > 1e-14) {
            continue;
        }
        let u = poly_eval(&num, v) / d;
        let s1_sq = b2 / (1.0 + v * v - 2.0 * v * cos_b);
        if !(u > 0.0 && s1_sq > 0.0) {
            continue;
        }
        let s1 = s1_sq.sqrt();
        let s = polish_distances([s1, u * s1, v * s1], cosines, sides);
        if !(s[0] > 0.0 && s[1] > 0.0 && s[2] > 0.0) {
            continue;
        }
        let camera = [j1 * s[0], j2 * s[1], j3 * s[2]];
        if let Some(pose) = align_triangles(world, &camera) {
            out.poses[out.len] = pose;
            out.len += 1;
        }
    }
    out
}

/// Newton on the three laws of cosines in the distances (a few steps, kept only while they
/// shrink the residual): removes the error the quartic's conditioning left in the root.
fn polish_distances(mut s: [f64; 3], [ca, cb, cg]: [f64; 3], [a2, b2, c2]: [f64; 3]) -> [f64; 3] {
    let residual = |s: &[f64; 3]| {
        DVec3::new(
            s[1] * s[1] + s[2] * s[2] - 2.0 * s[1] * s[2] * ca - a2,
            s[0] * s[0] + s[2] * s[2] - 2.0 * s[0] * s[2] * cb - b2,
            s[0] * s[0] + s[1] * s[1] - 2.0 * s[0] * s[1] * cg - c2,
        )
    };
    let mut f = residual(&s);
    for _ in 0..3 {
        let norm = f.length_squared();
        if norm == 0.0 {
            break;
        }
        // Rows are the gradients of the three residuals; glam's matrices are column-major.
        let jacobian = DMat3::from_cols(
            DVec3::new(0.0, 2.0 * (s[0] - s[2] * cb), 2.0 * (s[0] - s[1] * cg)),
            DVec3::new(2.0 * (s[1] - s[2] * ca), 0.0, 2.0 * (s[1] - s[0] * cg)),
            DVec3::new(2.0 * (s[2] - s[1] * ca), 2.0 * (s[2] - s[0] * cb), 0.0),
        );
        let det = jacobian.determinant();
        if !(det.abs() > 1e-300) {
            break;
        }
        let step = jacobian.inverse() * f;
        let next = [s[0] - step.x, s[1] - step.y, s[2] - step.z];
        let f_next = residual(&next);
        if !(f_next.length_squared() < norm) {
            break;
        }
        s = next;
        f = f_next;
    }
    s
}

/// The rigid transform taking the world triangle onto the congruent camera-frame triangle,
/// from the orthonormal frames the two triangles span.
fn align_triangles(world: &[DVec3; 3], camera: &[DVec3; 3]) -> Option<DAffine3> {
    let frame = |t: &[DVec3; 3]| -> Option<DMat3> {
        let e1 = (t[1] - t[0]).try_normalize()?;
        let e3 = (t[1] - t[0]).cross(t[2] - t[0]).try_normalize()?;
        Some(DMat3::from_cols(e1, e3.cross(e1), e3))
    };
    let rotation = frame(camera)? * frame(world)?.transpose();
    let centroid = |t: &[DVec3; 3]| (t[0] + t[1] + t[2]) / 3.0;
    let translation = centroid(camera) - rotation * centroid(world);
    let pose = DAffine3::from_mat3_translation(rotation, translation);
    pose.is_finite().then_some(pose)
}

/// Product of two polynomials in ascending coefficients, padded to degree 4.
fn poly_mul(a: &[f64], b: &[f64]) -> [f64; 5] {
    let mut out = [0.0; 5];
    for (i, &x) in a.iter().enumerate() {
        for (j, &y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

/// Horner evaluation, ascending coefficients.
fn poly_eval(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// The real roots (ascending, deduplicated) of the polynomial with ascending coefficients `c`
/// (degree ≤ 4) into `out`; returns their count. Companion-matrix-free: the real roots of the
/// derivative split the line into intervals on which the polynomial is monotonic, each sign
/// change is bracketed and found by safeguarded Newton, and a critical point where the
/// polynomial (nearly) vanishes is a multiple root. Unlike the closed forms this never loses a
/// real root to cancellation in complex intermediates.
fn real_roots(c: &[f64], out: &mut [f64; 4]) -> usize {
    let scale = c.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    if !(scale > 0.0 && scale.is_finite()) {
        return 0;
    }
    // Drop leading coefficients that are rounding noise; they only stand for roots near ±∞.
    let mut degree = c.len() - 1;
    while degree > 0 && c[degree].abs() <= 1e-14 * scale {
        degree -= 1;
    }
    let c = &c[..=degree];
    match degree {
        0 => return 0,
        1 => {
            out[0] = -c[0] / c[1];
            return 1;
        }
        _ => {}
    }
    // Cauchy's bound: every root has |x| < 1 + max |c_i / c_n|.
    let lead = c[degree];
    let bound = 1.0
        + c[..degree]
            .iter()
            .fold(0.0_f64, |m, x| m.max((x / lead).abs()));

    let mut derivative = [0.0; 4];
    for i in 1..=degree {
        derivative[i - 1] = c[i] * i as f64;
    }
    let mut critical = [0.0; 4];
    let n_critical = real_roots(&derivative[..degree], &mut critical);
    let mut knots = [0.0; 6];
    knots[0] = -bound;
    let mut n_knots = 1;
    for &x in &critical[..n_critical] {
        if x > -bound && x < bound {
            knots[n_knots] = x;
            n_knots += 1;
        }
    }
    knots[n_knots] = bound;
    n_knots += 1;

    // A critical value this small relative to the terms that make it up is zero to rounding.
    let magnitude = |x: f64| {
        c.iter()
            .rev()
            .fold(0.0, |acc, &ci| acc * x.abs() + ci.abs())
    };
    let mut count = 0;
    let mut push = |x: f64, count: &mut usize| {
        let duplicate = *count > 0 && (x - out[*count - 1]).abs() <= 1e-10 * x.abs().max(1.0);
        if !duplicate && *count < 4 {
            out[*count] = x;
            *count += 1;
        }
    };
    for i in 0..n_knots - 1 {
        let (lo, hi) = (knots[i], knots[i + 1]);
        let (f_lo, f_hi) = (poly_eval(c, lo), poly_eval(c, hi));
        if i > 0 && f_lo.abs() <= 1e-13 * magnitude(lo) {
            push(lo, &mut count);
        }
        if f_lo * f_hi < 0.0 {
            push(
                bracketed_root(c, &derivative[..degree], lo, hi, f_lo),
                &mut count,
            );
        }
    }
    count
}

/// The root of `c` in [lo, hi] where it changes sign (f_lo = c(lo)): Newton steps, falling
/// back to bisection whenever a step leaves the bracket.
fn bracketed_root(c: &[f64], dc: &[f64], mut lo: f64, mut hi: f64, f_lo: f64) -> f64 {
    let lo_negative = f_lo < 0.0;
    let mut x = 0.5 * (lo + hi);
    for _ in 0..200 {
        let f = poly_eval(c, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == lo_negative {
            lo = x;
        } else {
            hi = x;
        }
        let df = poly_eval(dc, x);
        let newton = x - f / df;
        let next = if newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (next - x).abs() <= 1e-16 * x.abs().max(1e-300) || hi - lo <= 1e-16 * x.abs() {
            return next;
        }
        x = next;
    }
    x
}

/// Sum of squared reprojection errors over `idx`; infinite when a point is not in front.
fn sum_sq_error(
    pose: &DAffine3,
    idx: &[usize],
    points: &[DVec3],
    pixels: &[[f64; 2]],
    k: &Intrinsics,
) -> f64 {
    let mut sum = 0.0;
    for &i in idx {
        match k.error_sq(pose, points[i], pixels[i]) {
            Some(e) => sum += e,
            None => return f64::INFINITY,
        }
    }
    sum
}

/// Levenberg–Marquardt on the reprojection error of `idx`. The increment is a left-multiplied
/// twist (ω, ν): camera points move as q ← exp(ω) q + ν, which agrees with the SE(3)
/// exponential to first order and keeps the Jacobian simple, ∂q = ω × q + ν. Steps that do
/// not lower the cost are refused, so the result is never worse than the start.
fn refine(
    pose: DAffine3,
    idx: &[usize],
    points: &[DVec3],
    pixels: &[[f64; 2]],
    k: &Intrinsics,
) -> DAffine3 {
    let mut rotation = DQuat::from_mat3(&pose.matrix3).normalize();
    let mut translation = pose.translation;
    let as_pose = |r: DQuat, t: DVec3| DAffine3::from_mat3_translation(DMat3::from_quat(r), t);
    let mut cost = sum_sq_error(&pose, idx, points, pixels, k);
    if !cost.is_finite() || idx.len() < 3 {
        return pose;
    }
    let mut lambda = 1e-4;
    for _ in 0..50 {
        if cost == 0.0 {
            break;
        }
        let current = as_pose(rotation, translation);
        // Normal equations JᵀJ δ = −Jᵀr; the parameter order is (ω, ν).
        let mut h = [[0.0; 6]; 6];
        let mut g = [0.0; 6];
        for &i in idx {
            let q = current.transform_point3(points[i]);
            let iz = 1.0 / q.z;
            let [u, v] = k.project(q);
            let residual = [u - pixels[i][0], v - pixels[i][1]];
            // Gradients of u and v in q; through ∂q = ω × q + ν, the ω part is q × gradient.
            let grad_u = DVec3::new(k.fx * iz, 0.0, -k.fx * q.x * iz * iz);
            let grad_v = DVec3::new(0.0, k.fy * iz, -k.fy * q.y * iz * iz);
            for (grad, r) in [(grad_u, residual[0]), (grad_v, residual[1])] {
                let w = q.cross(grad);
                let row = [w.x, w.y, w.z, grad.x, grad.y, grad.z];
                for a in 0..6 {
                    g[a] += row[a] * r;
                    for b in 0..6 {
                        h[a][b] += row[a] * row[b];
                    }
                }
            }
        }
        let mut accepted = None;
        for _ in 0..12 {
            let mut damped = h;
            for (a, row) in damped.iter_mut().enumerate() {
                // Marquardt's scaling plus a floor, so a flat direction cannot make it singular.
                row[a] += lambda * h[a][a] + 1e-12 * (1.0 + h[a][a]);
            }
            let Some(step) = solve_spd6(damped, g.map(|x| -x)) else {
                lambda *= 10.0;
                continue;
            };
            let omega = DVec3::new(step[0], step[1], step[2]);
            let nu = DVec3::new(step[3], step[4], step[5]);
            let turn = DQuat::from_scaled_axis(omega);
            let r_next = (turn * rotation).normalize();
            let t_next = turn * translation + nu;
            let c_next = sum_sq_error(&as_pose(r_next, t_next), idx, points, pixels, k);
            if c_next < cost {
                accepted = Some((r_next, t_next, c_next, omega, nu));
                lambda = (lambda * 0.1).max(1e-12);
                break;
            }
            lambda *= 10.0;
        }
        let Some((r_next, t_next, c_next, omega, nu)) = accepted else {
            break;
        };
        let decrease = cost - c_next;
        rotation = r_next;
        translation = t_next;
        cost = c_next;
        let tiny_step =
            omega.length() < 1e-15 && nu.length() < 1e-15 * translation.length().max(1.0);
        if tiny_step || decrease <= 1e-15 * cost {
            break;
        }
    }
    as_pose(rotation, translation)
}

/// Solves the 6×6 symmetric positive-definite system by Cholesky; `None` when not positive
/// definite.
fn solve_spd6(a: [[f64; 6]; 6], b: [f64; 6]) -> Option<[f64; 6]> {
    let mut l = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in 0..=i {
            let dot: f64 = l[i][..j].iter().zip(&l[j][..j]).map(|(p, q)| p * q).sum();
            let sum = a[i][j] - dot;
            if i == j {
                if !(sum > 0.0) {
                    return None;
                }
                l[i][i] = sum.sqrt();
            } else {
                l[i][j] = sum / l[j][j];
            }
        }
    }
    // Forward substitution L y = b, then back substitution Lᵀ x = y.
    let mut y = [0.0; 6];
    for i in 0..6 {
        let mut sum = b[i];
        for m in 0..i {
            sum -= l[i][m] * y[m];
        }
        y[i] = sum / l[i][i];
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        let mut sum = y[i];
        for m in i + 1..6 {
            sum -= l[m][i] * x[m];
        }
        x[i] = sum / l[i][i];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::look_at;
    use glam::Vec3;
    use rand_distr::{Distribution, Normal};

    fn camera() -> PinholeCamera {
        PinholeCamera::kinect_640x480()
    }

    fn intrinsics() -> Intrinsics {
        Intrinsics::new(&camera()).unwrap()
    }

    /// Rotation angle between two poses, accurate near zero (no acos).
    fn rotation_error(a: &DAffine3, b: &DAffine3) -> f64 {
        let qa = DQuat::from_mat3(&a.matrix3).normalize();
        let qb = DQuat::from_mat3(&b.matrix3).normalize();
        let d = qa * qb.inverse();
        2.0 * d.xyz().length().atan2(d.w.abs())
    }

    fn translation_error(a: &DAffine3, b: &DAffine3) -> f64 {
        (a.translation - b.translation).length()
    }

    fn unit(rng: &mut SmallRng) -> DVec3 {
        loop {
            let v = DVec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            if let Some(u) = v.try_normalize().filter(|_| v.length() <= 1.0) {
                return u;
            }
        }
    }

    /// A camera_from_world with a 30° rotation about a random axis.
    fn true_pose(rng: &mut SmallRng) -> DAffine3 {
        let rotation = DQuat::from_axis_angle(unit(rng), 30f64.to_radians());
        DAffine3::from_rotation_translation(rotation, DVec3::new(0.1, -0.2, 0.3))
    }

    /// A world point seen at a random pixel inside the image at depth 1–3 m.
    fn visible_point(rng: &mut SmallRng, pose: &DAffine3) -> DVec3 {
        let k = intrinsics();
        let (u, v) = (rng.random_range(10.0..630.0), rng.random_range(10.0..470.0));
        let z = rng.random_range(1.0..3.0);
        let q = DVec3::new((u - k.ox) / k.fx * z, (v - k.oy) / k.fy * z, z);
        pose.inverse().transform_point3(q)
    }

    fn pixel_of(pose: &DAffine3, p: DVec3) -> [f64; 2] {
        intrinsics().project(pose.transform_point3(p))
    }

    fn random_pixel(rng: &mut SmallRng) -> [f64; 2] {
        [rng.random_range(0.0..640.0), rng.random_range(0.0..480.0)]
    }

    #[test]
    fn projection_matches_the_camera() {
        let cam = camera();
        let q = DVec3::new(0.3, -0.2, 1.7);
        let [u, v] = intrinsics().project(q);
        let expected = cam.project(Vec3::new(0.3, -0.2, 1.7));
        assert!((u - expected.x as f64).abs() < 1e-3 && (v - expected.y as f64).abs() < 1e-3);
        // And the bearing of that pixel is the ray back to the point.
        let b = intrinsics().bearing([u, v]);
        assert!(b.cross(q.normalize()).length() < 1e-12);
    }

    #[test]
    fn real_roots_of_quartics() {
        let mut out = [0.0; 4];
        // (x − 1)(x + 2)(x − 3)(x − 0.5)
        let mut c = poly_mul(&[-1.0, 1.0], &[2.0, 1.0]);
        c = poly_mul(&c[..3], &poly_mul(&[-3.0, 1.0], &[-0.5, 1.0])[..3]);
        assert_eq!(real_roots(&c, &mut out), 4);
        for (got, want) in out.iter().zip([-2.0, 0.5, 1.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{out:?}");
        }
        // (x − 2)² (x² + 1): one double root.
        let c = poly_mul(&[4.0, -4.0, 1.0], &[1.0, 0.0, 1.0]);
        assert_eq!(real_roots(&c, &mut out), 1);
        assert!((out[0] - 2.0).abs() < 1e-6, "{}", out[0]);
        // (x² + 1)(x² + 4): none.
        assert_eq!(
            real_roots(&poly_mul(&[1.0, 0.0, 1.0], &[4.0, 0.0, 1.0]), &mut out),
            0
        );
        // A cubic with a vanishing leading term: 1e-30 x⁴ + (x − 1)(x − 2)(x − 3).
        let c = [-6.0, 11.0, -6.0, 1.0, 1e-30];
        assert_eq!(real_roots(&c, &mut out), 3);
        for (got, want) in out.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{out:?}");
        }
    }

    #[test]
    fn p3p_contains_the_true_pose() {
        let mut rng = SmallRng::seed_from_u64(7);
        let k = intrinsics();
        for trial in 0..200 {
            let pose = true_pose(&mut rng);
            let world = [0; 3].map(|_| visible_point(&mut rng, &pose));
            let rays = world.map(|p| pose.transform_point3(p).normalize());
            let solutions = p3p(&world, &rays);
            assert!(solutions.len >= 1, "trial {trial}: no solution");
            let best = solutions
                .as_slice()
                .iter()
                .map(|s| rotation_error(s, &pose).max(translation_error(s, &pose)))
                .fold(f64::INFINITY, f64::min);
            assert!(
                best < 1e-8,
                "trial {trial}: closest solution off by {best:e}"
            );
            // Every solution explains the three observations and has them in front.
            for s in solutions.as_slice() {
                for (&p, &ray) in world.iter().zip(&rays) {
                    let q = s.transform_point3(p);
                    assert!(q.z > 0.0);
                    let e = k.error_sq(s, p, k.project(ray)).unwrap().sqrt();
                    assert!(e < 1e-6, "trial {trial}: a solution is off by {e} px");
                }
            }
        }
    }

    #[test]
    fn noise_free_recovers_the_pose_exactly() {
        for seed in 0..5 {
            let mut rng = SmallRng::seed_from_u64(100 + seed);
            let pose = true_pose(&mut rng);
            let points: Vec<DVec3> = (0..30).map(|_| visible_point(&mut rng, &pose)).collect();
            let pixels: Vec<[f64; 2]> = points.iter().map(|&p| pixel_of(&pose, p)).collect();
            let params = PnpParams {
                seed,
                ..PnpParams::default()
            };
            let result = solve_pnp_ransac(&points, &pixels, &camera(), &params).unwrap();
            let (dr, dt) = (
                rotation_error(&result.camera_from_world, &pose),
                translation_error(&result.camera_from_world, &pose),
            );
            assert!(dr < 1e-6 && dt < 1e-6, "seed {seed}: {dr:e} rad, {dt:e} m");
            assert_eq!(result.inliers, (0..30).collect::<Vec<_>>());
            assert!(result.rms_px < 1e-6, "rms {}", result.rms_px);
        }
    }

    #[test]
    fn noise_and_half_outliers() {
        let noise = Normal::new(0.0, 1.0).unwrap();
        for seed in 0..5 {
            let mut rng = SmallRng::seed_from_u64(200 + seed);
            let pose = true_pose(&mut rng);
            let n = 100;
            let mut points = Vec::new();
            let mut pixels = Vec::new();
            let mut is_outlier = Vec::new();
            for i in 0..n {
                let p = visible_point(&mut rng, &pose);
                let outlier = i % 2 == 1;
                let px = if outlier {
                    random_pixel(&mut rng)
                } else {
                    let [u, v] = pixel_of(&pose, p);
                    [u + noise.sample(&mut rng), v + noise.sample(&mut rng)]
                };
                points.push(p);
                pixels.push(px);
                is_outlier.push(outlier);
            }
            let params = PnpParams {
                seed,
                ..PnpParams::default()
            };
            let result = solve_pnp_ransac(&points, &pixels, &camera(), &params).unwrap();
            let (dr, dt) = (
                rotation_error(&result.camera_from_world, &pose),
                translation_error(&result.camera_from_world, &pose),
            );
            assert!(
                dr < 0.5f64.to_radians() && dt < 0.01,
                "seed {seed}: {:.3}°, {dt:.4} m",
                dr.to_degrees()
            );
            let outliers_in = result.inliers.iter().filter(|&&i| is_outlier[i]).count();
            let inliers_in = result.inliers.len() - outliers_in;
            assert!(
                outliers_in <= 5,
                "seed {seed}: {outliers_in} of 50 outliers kept"
            );
            assert!(
                inliers_in >= 45,
                "seed {seed}: only {inliers_in} of 50 inliers"
            );
            assert!(result.rms_px < 2.0, "rms {}", result.rms_px);
        }
    }

    #[test]
    fn coplanar_points() {
        let mut rng = SmallRng::seed_from_u64(300);
        let pose = look_at(DVec3::new(0.4, -0.9, 1.6), DVec3::new(0.05, 0.1, 0.0)).unwrap();
        // 20 points on the world plane z = 0, all in view.
        let mut points = Vec::new();
        while points.len() < 20 {
            let p = DVec3::new(
                rng.random_range(-0.5..0.5),
                rng.random_range(-0.5..0.5),
                0.0,
            );
            let q = pose.transform_point3(p);
            let [u, v] = pixel_of(&pose, p);
            if q.z > 0.0 && (0.0..640.0).contains(&u) && (0.0..480.0).contains(&v) {
                points.push(p);
            }
        }
        let pixels: Vec<[f64; 2]> = points.iter().map(|&p| pixel_of(&pose, p)).collect();
        let result = solve_pnp_ransac(&points, &pixels, &camera(), &PnpParams::default()).unwrap();
        let (dr, dt) = (
            rotation_error(&result.camera_from_world, &pose),
            translation_error(&result.camera_from_world, &pose),
        );
        assert!(dr < 1e-4 && dt < 1e-4, "{dr:e} rad, {dt:e} m");
        assert_eq!(result.inliers.len(), 20);
    }

    #[test]
    fn degenerate_inputs() {
        let mut rng = SmallRng::seed_from_u64(400);
        let pose = true_pose(&mut rng);
        let params = PnpParams::default();
        let cam = camera();

        // Three correspondences, even perfect ones, are too few.
        let points: Vec<DVec3> = (0..3).map(|_| visible_point(&mut rng, &pose)).collect();
        let pixels: Vec<[f64; 2]> = points.iter().map(|&p| pixel_of(&pose, p)).collect();
        assert!(solve_pnp_ransac(&points, &pixels, &cam, &params).is_none());
        assert!(solve_pnp_ransac(&[], &[], &cam, &params).is_none());

        // Mismatched lengths.
        let points: Vec<DVec3> = (0..10).map(|_| visible_point(&mut rng, &pose)).collect();
        let pixels: Vec<[f64; 2]> = points.iter().map(|&p| pixel_of(&pose, p)).collect();
        assert!(solve_pnp_ransac(&points, &pixels[..9], &cam, &params).is_none());

        // One point repeated.
        let p = visible_point(&mut rng, &pose);
        let points = vec![p; 30];
        let pixels = vec![pixel_of(&pose, p); 30];
        assert!(solve_pnp_ransac(&points, &pixels, &cam, &params).is_none());

        // Points on one line.
        let (a, b) = (
            visible_point(&mut rng, &pose),
            visible_point(&mut rng, &pose),
        );
        let points: Vec<DVec3> = (0..30).map(|i| a.lerp(b, i as f64 / 29.0)).collect();
        let pixels: Vec<[f64; 2]> = points.iter().map(|&p| pixel_of(&pose, p)).collect();
        assert!(solve_pnp_ransac(&points, &pixels, &cam, &params).is_none());

        // All outliers.
        for seed in 0..5 {
            let points: Vec<DVec3> = (0..30).map(|_| visible_point(&mut rng, &pose)).collect();
            let pixels: Vec<[f64; 2]> = (0..30).map(|_| random_pixel(&mut rng)).collect();
            let params = PnpParams { seed, ..params };
            assert!(solve_pnp_ransac(&points, &pixels, &cam, &params).is_none());
        }
    }

    #[test]
    fn points_behind_the_camera_are_not_inliers() {
        let mut rng = SmallRng::seed_from_u64(500);
        let pose = true_pose(&mut rng);
        let mut points: Vec<DVec3> = (0..30).map(|_| visible_point(&mut rng, &pose)).collect();
        let mut pixels: Vec<[f64; 2]> = points.iter().map(|&p| pixel_of(&pose, p)).collect();
        // Points mirrored through the camera centre project to the same pixel from behind.
        let centre = pose.inverse().translation;
        for i in 0..5 {
            let behind = centre - (points[i] - centre);
            points.push(behind);
            pixels.push(pixels[i]);
        }
        let result = solve_pnp_ransac(&points, &pixels, &camera(), &PnpParams::default()).unwrap();
        assert_eq!(result.inliers, (0..30).collect::<Vec<_>>());
        assert!(rotation_error(&result.camera_from_world, &pose) < 1e-6);
    }

    #[test]
    fn same_seed_same_answer() {
        let mut rng = SmallRng::seed_from_u64(600);
        let pose = true_pose(&mut rng);
        let points: Vec<DVec3> = (0..40).map(|_| visible_point(&mut rng, &pose)).collect();
        let pixels: Vec<[f64; 2]> = (0..40)
            .map(|i| {
                if i % 3 == 0 {
                    random_pixel(&mut rng)
                } else {
                    pixel_of(&pose, points[i])
                }
            })
            .collect();
        let params = PnpParams {
            seed: 9,
            ..PnpParams::default()
        };
        let a = solve_pnp_ransac(&points, &pixels, &camera(), &params);
        let b = solve_pnp_ransac(&points, &pixels, &camera(), &params);
        assert!(a.is_some());
        assert_eq!(a, b);
    }
}
