//! Model accuracy against a known shape (beyond paper A, which had no ground truth).

use glam::DVec3;

use super::icp::KdTree;

/// Symmetric Chamfer distance: the mean over both sets of each point's distance to the
/// nearest point of the other set, in the sets' unit. NaN if either set is empty.
pub fn chamfer_distance(a: &[DVec3], b: &[DVec3]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::NAN;
    }
    let mean_to = |from: &[DVec3], tree: &KdTree| {
        from.iter()
            .filter_map(|p| tree.nearest(*p))
            .map(|(_, d2)| d2.sqrt())
            .sum::<f64>()
            / from.len() as f64
    };
    let (ta, tb) = (KdTree::new(a), KdTree::new(b));
    0.5 * (mean_to(a, &tb) + mean_to(b, &ta))
}

/// Points spread over a triangle mesh about `spacing` apart: each triangle gets a
/// barycentric lattice over the two edges that meet opposite its longest edge, with each
/// edge divided into steps of at most `spacing` (vertices included), so the set samples the
/// surface, not just the vertices — a box of 12 triangles becomes a dense shell — and a long
/// sliver (a cylinder's side strip) gets points in proportion to its area rather than to
/// the square of its length.
pub fn sample_surface(vertices: &[DVec3], triangles: &[[u32; 3]], spacing: f64) -> Vec<DVec3> {
    let step = spacing.max(1e-6);
    let mut out = Vec::new();
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices.get(i as usize).copied());
        let (Some(a), Some(b), Some(c)) = (a, b, c) else {
            continue;
        };
        // Apex opposite the longest edge: the lattice spans the two shorter edges from it.
        let (ab, bc, ca) = (a.distance(b), b.distance(c), c.distance(a));
        let (o, p, q) = if bc >= ab && bc >= ca {
            (a, b, c)
        } else if ca >= ab {
            (b, c, a)
        } else {
            (c, a, b)
        };
        let divisions = |len: f64| ((len / step).ceil() as usize).clamp(1, 1000);
        let (n, m) = (divisions(o.distance(p)), divisions(o.distance(q)));
        for i in 0..=n {
            let u = i as f64 / n as f64;
            // Points with u + v ≤ 1: along the second edge as far as the triangle reaches.
            let rows = ((1.0 - u) * m as f64 + 1e-9).floor() as usize;
            for j in 0..=rows {
                let v = j as f64 / m as f64;
                out.push(o + u * (p - o) + v * (q - o));
            }
        }
        // The far edge p–q itself (the rows above stop short of it for most u).
        let k = divisions(p.distance(q));
        out.extend((1..k).map(|i| p + (i as f64 / k as f64) * (q - p)));
    }
    out
}

/// Height above the table (z = 0) below which surface samples are left out of accuracy
/// measures, m: the face an object stands on is seen by neither the camera nor the hand,
/// and a model's surface under the table top is not the object's.
pub const TABLE_CLEARANCE_M: f64 = 0.002;

/// [`sample_surface`] of the part of a mesh at least [`TABLE_CLEARANCE_M`] above the table
/// (vertices in a frame whose z = 0 is the table top), for the true shape and for a model
/// alike.
pub fn sample_surface_above_table(
    vertices: &[DVec3],
    triangles: &[[u32; 3]],
    spacing: f64,
) -> Vec<DVec3> {
    let mut points = sample_surface(vertices, triangles, spacing);
    points.retain(|p| p.z >= TABLE_CLEARANCE_M);
    points
}

/// A fixed point set to measure Chamfer distances to, with its kd-tree built once.
#[derive(Debug, Clone)]
pub struct ChamferTarget {
    points: Vec<DVec3>,
    tree: KdTree,
}

impl ChamferTarget {
    /// The target set.
    pub fn new(points: Vec<DVec3>) -> Self {
        let tree = KdTree::new(&points);
        Self { points, tree }
    }

    /// [`chamfer_distance`] of `a` to the target.
    pub fn distance(&self, a: &[DVec3]) -> f64 {
        if a.is_empty() || self.points.is_empty() {
            return f64::NAN;
        }
        let ta = KdTree::new(a);
        let to_target = a
            .iter()
            .filter_map(|p| self.tree.nearest(*p))
            .map(|(_, d2)| d2.sqrt())
            .sum::<f64>()
            / a.len() as f64;
        let from_target = self
            .points
            .iter()
            .filter_map(|p| ta.nearest(*p))
            .map(|(_, d2)| d2.sqrt())
            .sum::<f64>()
            / self.points.len() as f64;
        0.5 * (to_target + from_target)
    }
}

/// Intersection over union of two occupancy grids of the same size (1 when both are empty).
#[track_caller]
pub fn voxel_iou(a: &[bool], b: &[bool]) -> f64 {
    assert_eq!(a.len(), b.len(), "occupancy grids of different sizes");
    let (mut inter, mut union) = (0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        inter += usize::from(x && y);
        union += usize::from(x || y);
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chamfer_of_a_shifted_copy_is_the_shift() {
        let a: Vec<DVec3> = (0..100)
            .map(|i| DVec3::new(i as f64 * 0.01, 0.0, 0.0))
            .collect();
        let b: Vec<DVec3> = a.iter().map(|p| *p + DVec3::new(0.0, 0.002, 0.0)).collect();
        assert!((chamfer_distance(&a, &b) - 0.002).abs() < 1e-12);
        assert_eq!(chamfer_distance(&a, &a), 0.0);
        assert!(chamfer_distance(&a, &[]).is_nan());
        let t = ChamferTarget::new(b.clone());
        assert!((t.distance(&a) - chamfer_distance(&a, &b)).abs() < 1e-15);
    }

    #[test]
    fn surface_samples_cover_a_triangle() {
        let v = [DVec3::ZERO, DVec3::X * 0.1, DVec3::Y * 0.1];
        let pts = sample_surface(&v, &[[0, 1, 2]], 0.01);
        assert!(pts.len() > 60);
        // Every point of the triangle is within a lattice step of a sample.
        let probe = DVec3::new(0.033, 0.041, 0.0);
        let d = pts
            .iter()
            .map(|p| p.distance(probe))
            .fold(f64::INFINITY, f64::min);
        assert!(d < 0.0142 / 2.0 + 1e-9, "{d}");
        assert!(
            pts.iter()
                .all(|p| p.x + p.y <= 0.1 + 1e-12 && p.x >= 0.0 && p.y >= 0.0)
        );
    }

    #[test]
    fn a_sliver_gets_points_in_proportion_to_its_area() {
        // A 13.5 cm × 1 cm strip (half of a cylinder's side quad) at 3 mm: about
        // 45 × 4 / 2 lattice points, not the (45²)/2 of a lattice over the long edge.
        let v = [DVec3::ZERO, DVec3::Z * 0.135, DVec3::X * 0.01];
        let pts = sample_surface(&v, &[[0, 1, 2]], 0.003);
        assert!(pts.len() < 200, "{}", pts.len());
        // Still covers it: every probe within a lattice cell of a sample.
        for k in 0..50 {
            let (u, w) = (k as f64 / 50.0, (k * 7 % 50) as f64 / 50.0);
            let probe = DVec3::new(0.01 * w * (1.0 - u), 0.0, 0.135 * u);
            let d = pts
                .iter()
                .map(|p| p.distance(probe))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 0.003, "{probe}: {d}");
        }
        // The three corners are samples.
        for c in v {
            assert!(pts.iter().any(|p| p.distance(c) < 1e-12));
        }
    }

    #[test]
    fn iou_counts_overlap() {
        assert_eq!(
            voxel_iou(&[true, true, false, false], &[true, false, true, false]),
            1.0 / 3.0
        );
        assert_eq!(voxel_iou(&[false; 3], &[false; 3]), 1.0);
    }
}
