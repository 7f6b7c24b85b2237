//! Marching cubes (Lorensen & Cline 1987) on a regular scalar grid.
//!
//! Used to turn the GP implicit surface (mean <= 0 inside, > 0 outside) into a
//! triangle mesh, as in Björkman et al., "Enhancing Visual Perception of Shape
//! through Tactile Glances", sec. III-D. The 256-case triangulation comes from
//! [`super::marching_tables`]; its face-ambiguity rule depends only on a
//! face's corner signs, so the output is watertight on arbitrary fields.

use glam::DVec3;

use super::marching_tables::{EDGE_CORNERS, case_table};

/// Regular scalar grid: the value at node `(i, j, k)` is
/// `values[i + nx * (j + ny * k)]`, at position `origin + spacing * (i, j, k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarGrid {
    /// Position of node `(0, 0, 0)` (metres).
    pub origin: DVec3,
    /// Distance between neighbouring nodes (metres).
    pub spacing: f64,
    /// Number of nodes along x, y, z.
    pub dims: [usize; 3],
    /// Node values, x fastest; length must be `nx * ny * nz`.
    pub values: Vec<f64>,
}

/// Indexed triangle mesh; triangles are counter-clockwise seen from outside.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    /// Vertex positions (metres).
    pub vertices: Vec<DVec3>,
    /// Vertex indices of each triangle, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

/// Vertices are kept at least this fraction of an edge away from the grid
/// nodes, so a node lying exactly on the iso-level never yields coincident
/// vertices or zero-area triangles from its incident edges. (It still yields a
/// tiny cluster of vertices around the node; the curvature estimator merges
/// such clusters.)
const EDGE_T_MIN: f64 = 1e-3;
const NONE: u32 = u32::MAX;

/// Extracts the `iso` level set of `grid` as a welded triangle mesh.
///
/// A node is inside when `value < iso` (NaN counts as outside). There is one
/// vertex per crossed grid edge, shared by all cubes around that edge, placed
/// by linear interpolation. When the boundary nodes are all outside, the mesh
/// is closed and consistently oriented (normals toward increasing value), so
/// [`SurfaceMesh::volume`] is positive. A grid with no crossed edge — entirely
/// outside *or entirely inside* — gives an empty mesh; pad with outside values
/// to close a surface cut by the boundary. Grids with fewer than 2 nodes along
/// some axis, or whose `values` length does not match `dims`, give an empty
/// mesh too.
pub fn marching_cubes(grid: &ScalarGrid, iso: f64) -> SurfaceMesh {
    let [nx, ny, nz] = grid.dims;
    let Some(n_nodes) = nx.checked_mul(ny).and_then(|p| p.checked_mul(nz)) else {
        return SurfaceMesh::default();
    };
    if nx < 2 || ny < 2 || nz < 2 || grid.values.len() != n_nodes {
        return SurfaceMesh::default();
    }
    let table = case_table();
    let vals = &grid.values;
    let plane = nx * ny;
    let (cx, cy) = (nx - 1, ny - 1);

    // Pass 1: inside flags per node and case code per cube; count vertices and
    // triangles so the output is allocated exactly once.
    let inside: Vec<u8> = vals.iter().map(|&v| u8::from(v < iso)).collect();
    let corner_off: [usize; 8] =
        std::array::from_fn(|c| (c & 1) + nx * (((c >> 1) & 1) + ny * (c >> 2)));
    let mut cases = vec![0u8; cx * cy * (nz - 1)];
    let mut n_tris = 0usize;
    for k in 0..nz - 1 {
        for j in 0..cy {
            let row = nx * (j + ny * k);
            let out = &mut cases[cx * (j + cy * k)..][..cx];
            for (i, case) in out.iter_mut().enumerate() {
                let base = row + i;
                *case = corner_off
                    .iter()
                    .enumerate()
                    .fold(0u8, |acc, (c, off)| acc | inside[base + off] << c);
                n_tris += table.triangles(*case).len();
            }
        }
    }
    let mut n_verts = 0usize;
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let idx = i + nx * (j + ny * k);
                let s = inside[idx];
                n_verts += usize::from(i + 1 < nx && inside[idx + 1] != s)
                    + usize::from(j + 1 < ny && inside[idx + nx] != s)
                    + usize::from(k + 1 < nz && inside[idx + plane] != s);
            }
        }
    }
    if n_verts > NONE as usize {
        // Indices would not fit in u32; no realistic grid gets here.
        return SurfaceMesh::default();
    }
    let mut mesh = SurfaceMesh {
        vertices: Vec::with_capacity(n_verts),
        triangles: Vec::with_capacity(n_tris),
    };
    if n_verts == 0 {
        return mesh;
    }

    // Pass 2: sweep z-slabs. x/y-edge vertex ids for the slab's bottom (lo) and
    // top (hi) planes, and z-edge ids inside the slab, replace a hash map.
    let mut xe_lo = vec![NONE; plane];
    let mut ye_lo = vec![NONE; plane];
    let mut xe_hi = vec![NONE; plane];
    let mut ye_hi = vec![NONE; plane];
    let mut ze = vec![NONE; plane];
    let emit = |a: usize,
                b: usize,
                (i, j, k): (usize, usize, usize),
                axis: usize,
                verts: &mut Vec<DVec3>| {
        if inside[a] == inside[b] {
            return NONE;
        }
        let (va, vb) = (vals[a], vals[b]);
        let mut t = (iso - va) / (vb - va);
        if !t.is_finite() {
            t = 0.5; // only reachable with infinite values
        }
        let t = t.clamp(EDGE_T_MIN, 1.0 - EDGE_T_MIN);
        let mut p = DVec3::new(i as f64, j as f64, k as f64);
        p[axis] += t;
        verts.push(grid.origin + grid.spacing * p);
        (verts.len() - 1) as u32
    };
    let fill_plane = |k: usize, xe: &mut [u32], ye: &mut [u32], verts: &mut Vec<DVec3>| {
        for j in 0..ny {
            for i in 0..nx {
                let idx = i + nx * (j + ny * k);
                if i + 1 < nx {
                    xe[i + nx * j] = emit(idx, idx + 1, (i, j, k), 0, verts);
                }
                if j + 1 < ny {
                    ye[i + nx * j] = emit(idx, idx + nx, (i, j, k), 1, verts);
                }
            }
        }
    };
    fill_plane(0, &mut xe_lo, &mut ye_lo, &mut mesh.vertices);
    for k in 0..nz - 1 {
        fill_plane(k + 1, &mut xe_hi, &mut ye_hi, &mut mesh.vertices);
        for j in 0..ny {
            for i in 0..nx {
                let idx = i + nx * (j + ny * k);
                ze[i + nx * j] = emit(idx, idx + plane, (i, j, k), 2, &mut mesh.vertices);
            }
        }
        for j in 0..cy {
            let row = &cases[cx * (j + cy * k)..][..cx];
            for (i, &case) in row.iter().enumerate() {
                let tris = table.triangles(case);
                if tris.is_empty() {
                    continue;
                }
                let p = i + nx * j;
                // Cube edge -> global vertex id (see marching_tables layout).
                let ids: [u32; 12] = [
                    xe_lo[p],
                    xe_lo[p + nx],
                    xe_hi[p],
                    xe_hi[p + nx],
                    ye_lo[p],
                    ye_lo[p + 1],
                    ye_hi[p],
                    ye_hi[p + 1],
                    ze[p],
                    ze[p + 1],
                    ze[p + nx],
                    ze[p + nx + 1],
                ];
                for t in tris {
                    mesh.triangles.push([
                        ids[t[0] as usize],
                        ids[t[1] as usize],
                        ids[t[2] as usize],
                    ]);
                }
            }
        }
        std::mem::swap(&mut xe_lo, &mut xe_hi);
        std::mem::swap(&mut ye_lo, &mut ye_hi);
    }
    debug_assert!(mesh.triangles.iter().flatten().all(|&v| v != NONE));
    debug_assert_eq!(mesh.vertices.len(), n_verts);
    mesh
}

// Keep the literal edge layout in `marching_cubes` honest.
const _: () = {
    assert!(EDGE_CORNERS[1][0] == 2 && EDGE_CORNERS[2][0] == 4);
    assert!(EDGE_CORNERS[5][0] == 1 && EDGE_CORNERS[6][0] == 4);
    assert!(EDGE_CORNERS[10][0] == 2 && EDGE_CORNERS[11][0] == 3);
};

impl SurfaceMesh {
    /// True when the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    fn corners(&self, t: &[u32; 3]) -> [DVec3; 3] {
        t.map(|v| self.vertices[v as usize])
    }

    /// Total triangle area (m²).
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Enclosed volume (m³) by the divergence theorem; positive for a closed,
    /// outward-oriented mesh, meaningless for an open one.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = self.corners(t);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Unit vertex normals, averaged from incident faces weighted by area
    /// (zero for a vertex with no non-degenerate face).
    pub fn vertex_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.vertices.len()];
        for t in &self.triangles {
            let [a, b, c] = self.corners(t);
            // The unnormalised cross product is twice the area times the normal.
            let fnrm = (b - a).cross(c - a);
            for &v in t {
                n[v as usize] += fnrm;
            }
        }
        n.iter_mut().for_each(|v| *v = v.normalize_or_zero());
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn grid_from(n: usize, spacing: f64, f: impl Fn(DVec3) -> f64) -> ScalarGrid {
        let origin = DVec3::splat(-spacing * (n - 1) as f64 / 2.0);
        let mut values = Vec::with_capacity(n * n * n);
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    values.push(f(
                        origin + spacing * DVec3::new(i as f64, j as f64, k as f64)
                    ));
                }
            }
        }
        ScalarGrid {
            origin,
            spacing,
            dims: [n; 3],
            values,
        }
    }

    /// Every directed edge appears once and its reverse once: closed, manifold
    /// along edges and consistently oriented.
    fn assert_closed_oriented(m: &SurfaceMesh) {
        let mut e: Vec<(u32, u32)> = m
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .collect();
        e.sort_unstable();
        for w in e.windows(2) {
            assert_ne!(w[0], w[1], "directed edge used twice");
        }
        for &(a, b) in &e {
            assert!(a != b, "degenerate triangle");
            assert!(
                e.binary_search(&(b, a)).is_ok(),
                "edge ({a},{b}) has no twin"
            );
        }
        let used: Vec<bool> = {
            let mut u = vec![false; m.vertices.len()];
            m.triangles
                .iter()
                .flatten()
                .for_each(|&v| u[v as usize] = true);
            u
        };
        assert!(used.iter().all(|&u| u), "unreferenced vertex");
    }

    #[test]
    fn sphere_area_volume_and_closure() {
        let r = 0.05;
        for (h, n) in [(0.0075, 21), (0.005, 31)] {
            let m = marching_cubes(&grid_from(n, h, |p| p.length() - r), 0.0);
            assert_closed_oriented(&m);
            let (a, v) = (m.area(), m.volume());
            let (a0, v0) = (4.0 * PI * r * r, 4.0 / 3.0 * PI * r * r * r);
            assert!((a / a0 - 1.0).abs() < 0.02, "h={h}: area {a} vs {a0}");
            assert!((v / v0 - 1.0).abs() < 0.02, "h={h}: volume {v} vs {v0}");
            // Normals point outward (toward increasing value).
            let nrm = m.vertex_normals();
            for (p, n) in m.vertices.iter().zip(&nrm) {
                assert!(p.normalize().dot(*n) > 0.9);
            }
        }
    }

    /// Tiny deterministic generator for test fields.
    fn splitmix(s: &mut u64) -> f64 {
        *s = s.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn set_boundary(g: &mut ScalarGrid, v: f64) {
        let [nx, ny, nz] = g.dims;
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    if i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1 {
                        g.values[i + nx * (j + ny * k)] = v;
                    }
                }
            }
        }
    }

    #[test]
    fn watertight_on_random_blobs() {
        let mut s = 7u64;
        for trial in 0..20 {
            let blobs: Vec<(DVec3, f64)> = (0..6)
                .map(|_| {
                    let c = DVec3::new(splitmix(&mut s), splitmix(&mut s), splitmix(&mut s));
                    ((c - 0.5) * 0.12, 0.01 + 0.03 * splitmix(&mut s))
                })
                .collect();
            let field = |p: DVec3| {
                0.5 - blobs
                    .iter()
                    .map(|(c, w)| (-(p - *c).length_squared() / (w * w)).exp())
                    .sum::<f64>()
            };
            let mut g = grid_from(33, 0.006, field);
            set_boundary(&mut g, 1.0);
            let m = marching_cubes(&g, 0.05 * (trial % 5) as f64);
            assert!(!m.is_empty());
            assert_closed_oriented(&m);
            assert!(m.volume() > 0.0);
        }
    }

    #[test]
    fn watertight_on_white_noise_with_exact_iso_values() {
        // Values in {-1, 0, 1} with iso 0: every ambiguous-face configuration
        // occurs, and many nodes lie exactly on the iso-level.
        let mut s = 99u64;
        let mut g = grid_from(14, 0.01, |_| 0.0);
        for v in g.values.iter_mut() {
            *v = (splitmix(&mut s) * 3.0).floor() - 1.0;
        }
        set_boundary(&mut g, 1.0);
        let m = marching_cubes(&g, 0.0);
        assert!(m.triangles.len() > 500);
        assert_closed_oriented(&m);
        let mut pts: Vec<[u64; 3]> = m
            .vertices
            .iter()
            .map(|p| p.to_array().map(f64::to_bits))
            .collect();
        pts.sort_unstable();
        pts.dedup();
        assert_eq!(pts.len(), m.vertices.len(), "coincident vertices");
        assert!(m.triangles.iter().all(|t| {
            let [a, b, c] = m.corners(t);
            (b - a).cross(c - a).length() > 0.0
        }));
    }

    #[test]
    fn every_case_embedded_is_closed() {
        // The 8 inner nodes of a 4x4x4 grid take one configuration; all other
        // nodes are outside, so each of the 27 cubes sees a different slice.
        for case in 1..=255u32 {
            let mut g = grid_from(4, 1.0, |_| 1.0);
            for c in 0..8 {
                if case >> c & 1 == 1 {
                    let (i, j, k) = (1 + (c & 1), 1 + ((c >> 1) & 1), 1 + (c >> 2));
                    g.values[i + 4 * (j + 4 * k)] = -1.0;
                }
            }
            let m = marching_cubes(&g, 0.0);
            assert_closed_oriented(&m);
            assert!(m.volume() > 0.0, "case {case}");
        }
    }

    #[test]
    fn empty_and_full_and_bad_grids() {
        let outside = grid_from(8, 0.01, |_| 1.0);
        assert!(marching_cubes(&outside, 0.0).is_empty());
        let full = grid_from(8, 0.01, |_| -1.0);
        let m = marching_cubes(&full, 0.0);
        assert!(m.is_empty() && m.vertices.is_empty());
        let mut bad = outside.clone();
        bad.values.pop();
        assert!(marching_cubes(&bad, 0.0).is_empty());
        let flat = ScalarGrid {
            origin: DVec3::ZERO,
            spacing: 1.0,
            dims: [1, 5, 5],
            values: vec![-1.0; 25],
        };
        assert!(marching_cubes(&flat, 0.0).is_empty());
        let nan = grid_from(6, 0.01, |_| f64::NAN);
        assert!(marching_cubes(&nan, 0.0).is_empty());
        assert_eq!(SurfaceMesh::default().area(), 0.0);
    }

    #[test]
    fn plane_is_reproduced_exactly() {
        // Linear field: MC is exact, so the slab's two faces have area 2 * L^2.
        let h = 0.01;
        let n = 12;
        let mut g = grid_from(n, h, |p| p.z.abs() - 0.0123);
        set_boundary(&mut g, 1.0);
        let m = marching_cubes(&g, 0.0);
        assert_closed_oriented(&m);
        // Cells between the inner nodes (boundary nodes are forced outside).
        let half = (n - 3) as f64 * h / 2.0;
        let z_faces: f64 = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = m.corners(t);
                let cr = (b - a).cross(c - a);
                let mid = (a + b + c) / 3.0;
                let interior = mid.x.abs().max(mid.y.abs()) < half;
                if interior && cr.normalize().z.abs() > 0.999 {
                    0.5 * cr.length()
                } else {
                    0.0
                }
            })
            .sum();
        let side = 2.0 * half;
        assert!(
            (z_faces / (2.0 * side * side) - 1.0).abs() < 1e-9,
            "{z_faces}"
        );
    }
}
