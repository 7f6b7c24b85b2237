//! The observed point cloud in a uniform grid, for the nearest observed point to each
//! rendered surface point (paper C, Section III-C.2: the 3-D distance to the depth data).

use glam::Vec3;

use crate::render::PinholeCamera;

/// Grid cells at most (the cell grows for large regions): 128³.
const MAX_CELLS: usize = 1 << 21;

/// Observed points bucketed by cell (a counting sort), allocated once.
#[derive(Debug, Clone)]
pub struct PointGrid {
    points: Vec<Vec3>,
    sorted: Vec<Vec3>,
    cell_of: Vec<u32>,
    start: Vec<u32>,
    origin: Vec3,
    cell: f32,
    dims: [usize; 3],
}

impl Default for PointGrid {
    fn default() -> Self {
        Self::new()
    }
}

/// The pixels (first and last column, first and last row) whose rays can meet the box
/// `region` (camera frame) at a positive depth: the projections of its corners, a pixel
/// wider on each side; the whole image when the box reaches the camera's plane.
fn image_bounds(camera: &PinholeCamera, region: (Vec3, Vec3)) -> [u32; 4] {
    let (lo, hi) = region;
    let full = [0, camera.width - 1, 0, camera.height - 1];
    if lo.z <= 1e-3 || hi.z < lo.z {
        return full;
    }
    // u = fx·x/z + cx is monotonic in x and in z on the box, so the corners bound it.
    let (mut a, mut b) = (
        glam::Vec2::splat(f32::INFINITY),
        glam::Vec2::splat(f32::NEG_INFINITY),
    );
    for x in [lo.x, hi.x] {
        for y in [lo.y, hi.y] {
            for z in [lo.z, hi.z] {
                let p =
                    glam::Vec2::new(camera.fx * x / z + camera.cx, camera.fy * y / z + camera.cy);
                a = a.min(p);
                b = b.max(p);
            }
        }
    }
    let clamp = |v: f32, n: u32| (v.max(0.0) as u32).min(n - 1);
    [
        clamp(a.x.floor() - 1.0, camera.width),
        clamp(b.x.ceil() + 1.0, camera.width),
        clamp(a.y.floor() - 1.0, camera.height),
        clamp(b.y.ceil() + 1.0, camera.height),
    ]
}

impl PointGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self {
            points: Vec::new(),
            sorted: Vec::new(),
            cell_of: Vec::new(),
            start: vec![0; MAX_CELLS + 1],
            origin: Vec3::ZERO,
            cell: 0.02,
            dims: [0; 3],
        }
    }

    /// Makes room for `points` observed points (at most one per pixel), so that building the
    /// grid allocates nothing.
    pub fn reserve(&mut self, points: usize) {
        for v in [&mut self.points, &mut self.sorted] {
            v.reserve(points.saturating_sub(v.len()));
        }
        self.cell_of
            .reserve(points.saturating_sub(self.cell_of.len()));
    }

    /// Points in the grid.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }

    /// Whether the grid holds no point.
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }

    /// Builds the grid from a depth image (`depth[i]` × `depth_scale` metres, 0 = missing),
    /// every `stride`-th pixel in each direction, keeping the points inside `region` (camera
    /// frame, min and max corners). `cell` is the preferred cell size, m.
    pub fn build(
        &mut self,
        camera: &PinholeCamera,
        depth: &[u16],
        depth_scale: f32,
        stride: u32,
        region: (Vec3, Vec3),
        cell: f32,
    ) {
        self.points.clear();
        let (lo, hi) = region;
        let stride = stride.max(1);
        let [u0, u1, v0, v1] = image_bounds(camera, region);
        for v in (v0..=v1).filter(|v| v % stride == 0) {
            for u in (u0..=u1).filter(|u| u % stride == 0) {
                let d = depth[(v * camera.width + u) as usize];
                if d == 0 {
                    continue;
                }
                let p = camera.back_project(u, v, d as f32 * depth_scale);
                if p.cmpge(lo).all() && p.cmple(hi).all() {
                    self.points.push(p);
                }
            }
        }
        let extent = (hi - lo).max(Vec3::splat(1e-3));
        let mut c = cell.max(1e-3);
        while ((extent.x / c) as usize + 1)
            * ((extent.y / c) as usize + 1)
            * ((extent.z / c) as usize + 1)
            > MAX_CELLS
        {
            c *= 1.25;
        }
        self.cell = c;
        self.origin = lo;
        self.dims = [
            (extent.x / c) as usize + 1,
            (extent.y / c) as usize + 1,
            (extent.z / c) as usize + 1,
        ];
        let cells = self.dims[0] * self.dims[1] * self.dims[2];
        self.start[..=cells].fill(0);
        self.cell_of.clear();
        for p in &self.points {
            let k = self.cell_index(*p);
            self.cell_of.push(k as u32);
            self.start[k + 1] += 1;
        }
        for k in 0..cells {
            self.start[k + 1] += self.start[k];
        }
        self.sorted.clear();
        self.sorted.resize(self.points.len(), Vec3::ZERO);
        // Place each point at its cell's next free slot (start[k] is advanced, then restored).
        for (p, &k) in self.points.iter().zip(&self.cell_of) {
            let slot = &mut self.start[k as usize];
            self.sorted[*slot as usize] = *p;
            *slot += 1;
        }
        for k in (1..=cells).rev() {
            self.start[k] = self.start[k - 1];
        }
        self.start[0] = 0;
    }

    fn coords(&self, p: Vec3) -> [i64; 3] {
        let r = (p - self.origin) / self.cell;
        [r.x as i64, r.y as i64, r.z as i64]
    }

    fn cell_index(&self, p: Vec3) -> usize {
        let [x, y, z] = self.coords(p);
        let c = |v: i64, d: usize| v.clamp(0, d as i64 - 1) as usize;
        (c(z, self.dims[2]) * self.dims[1] + c(y, self.dims[1])) * self.dims[0] + c(x, self.dims[0])
    }

    /// The nearest observed point to `p` within `max_dist` metres: cells are visited in
    /// rings of growing distance, stopping once no farther ring can hold a closer point.
    pub fn nearest(&self, p: Vec3, max_dist: f32) -> Option<Vec3> {
        if self.sorted.is_empty() {
            return None;
        }
        let r = (max_dist / self.cell).ceil() as i64;
        let c = self.coords(p);
        let mut best = None;
        let mut best_d = max_dist * max_dist;
        let dims = self.dims.map(|d| d as i64);
        for ring in 0..=r {
            for z in c[2] - ring..=c[2] + ring {
                if z < 0 || z >= dims[2] {
                    continue;
                }
                for y in c[1] - ring..=c[1] + ring {
                    if y < 0 || y >= dims[1] {
                        continue;
                    }
                    // On the ring's shell only: all x when z or y is on it, else its two ends.
                    let shell = (z - c[2]).abs() == ring || (y - c[1]).abs() == ring;
                    let xs: &[i64] = if shell {
                        &[]
                    } else {
                        &[c[0] - ring, c[0] + ring]
                    };
                    let mut visit = |x: i64| {
                        if x < 0 || x >= dims[0] {
                            return;
                        }
                        let k = ((z * dims[1] + y) * dims[0] + x) as usize;
                        for q in &self.sorted[self.start[k] as usize..self.start[k + 1] as usize] {
                            let d = q.distance_squared(p);
                            if d <= best_d {
                                best_d = d;
                                best = Some(*q);
                            }
                        }
                    };
                    if shell {
                        for x in c[0] - ring..=c[0] + ring {
                            visit(x);
                        }
                    } else {
                        for &x in xs {
                            visit(x);
                        }
                    }
                }
            }
            // Every point beyond this ring is at least `ring · cell` away.
            let reach = ring as f32 * self.cell;
            if best.is_some() && best_d <= reach * reach {
                break;
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_matches_brute_force_and_respects_the_radius() {
        let camera = PinholeCamera::kinect_640x480().scaled(64, 48);
        // A tilted plane of depths.
        let depth: Vec<u16> = (0..48u32)
            .flat_map(|v| (0..64u32).map(move |u| (1000 + 5 * u + 3 * v) as u16))
            .collect();
        let mut g = PointGrid::new();
        let region = (Vec3::splat(-5.0), Vec3::splat(5.0));
        g.build(&camera, &depth, 0.001, 1, region, 0.02);
        assert_eq!(g.len(), 64 * 48);
        let all: Vec<Vec3> = (0..48u32)
            .flat_map(|v| (0..64u32).map(move |u| (u, v)))
            .map(|(u, v)| camera.back_project(u, v, depth[(v * 64 + u) as usize] as f32 * 0.001))
            .collect();
        for p in [
            Vec3::new(0.0, 0.0, 1.2),
            Vec3::new(0.1, -0.05, 1.1),
            Vec3::new(-0.2, 0.1, 1.3),
        ] {
            let brute = all
                .iter()
                .copied()
                .min_by(|a, b| a.distance(p).total_cmp(&b.distance(p)))
                .unwrap();
            match g.nearest(p, 0.5) {
                Some(q) => assert!((q.distance(p) - brute.distance(p)).abs() < 1e-6),
                None => assert!(brute.distance(p) > 0.5),
            }
        }
        assert_eq!(g.nearest(Vec3::new(0.0, 0.0, 3.0), 0.05), None);
    }

    #[test]
    fn a_region_keeps_exactly_the_points_inside_it() {
        let camera = PinholeCamera::kinect_640x480().scaled(160, 120);
        let depth: Vec<u16> = (0..120u32)
            .flat_map(|v| (0..160u32).map(move |u| (900 + 7 * u + 2 * v + (u * v) % 13) as u16))
            .collect();
        let all: Vec<Vec3> = (0..120u32)
            .flat_map(|v| (0..160u32).map(move |u| (u, v)))
            .map(|(u, v)| camera.back_project(u, v, depth[(v * 160 + u) as usize] as f32 * 0.001))
            .collect();
        for region in [
            (Vec3::new(-0.1, -0.05, 1.0), Vec3::new(0.2, 0.1, 1.6)),
            (Vec3::new(0.15, 0.1, 1.2), Vec3::new(0.6, 0.5, 2.5)),
            (Vec3::new(-5.0, -5.0, -1.0), Vec3::new(5.0, 5.0, 5.0)),
        ] {
            let mut g = PointGrid::new();
            g.build(&camera, &depth, 0.001, 1, region, 0.02);
            let inside = all
                .iter()
                .filter(|p| p.cmpge(region.0).all() && p.cmple(region.1).all())
                .count();
            assert!(inside > 0);
            assert_eq!(g.len(), inside, "{region:?}");
        }
    }
}
