//! Per-vertex principal curvatures of a triangle mesh, after S. Rusinkiewicz,
//! "Estimating Curvatures and Their Derivatives on Triangle Meshes", 3DPVT 2004.
//!
//! The shape descriptor of Björkman et al. (sec. III-D) is a sample of about
//! 500 such (k1, k2) measurements; see [`sample_curvatures`].

use glam::DVec3;

use super::marching::SurfaceMesh;

/// Principal curvatures at one vertex (1/m), `k1 >= k2`. Positive means convex
/// with respect to the outward normal: a sphere of radius r gives `+1/r` twice.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PrincipalCurvatures {
    /// Maximum principal curvature (1/m).
    pub k1: f64,
    /// Minimum principal curvature (1/m).
    pub k2: f64,
}

/// Estimates principal curvatures at every vertex of `mesh` (metres in, 1/m
/// out), with one smoothing pass; see [`principal_curvatures_smoothed`].
pub fn principal_curvatures(mesh: &SurfaceMesh) -> Vec<PrincipalCurvatures> {
    principal_curvatures_smoothed(mesh, 1)
}

/// Principal curvatures per vertex, after Rusinkiewicz 2004, followed by
/// `passes` rounds of 1-ring tensor averaging (0 = the plain estimator).
///
/// Steps: (1) vertices joined by an edge shorter than 1 % of the mean edge
/// length are merged for the estimate — marching cubes makes such clusters
/// where the surface passes through a grid node, and their facets carry no
/// usable normal; (2) angle-weighted vertex normals; (3) a second fundamental
/// form per face, fitted to the normal differences along its edges; (4) each
/// face tensor re-expressed in its corners' tangent frames and averaged with
/// Voronoi-area weights; (5) optional smoothing; (6) eigenvalues.
///
/// The per-vertex estimate of the paper is exact for exact normals, but the
/// normals of a marching-cubes mesh are only good to 1–2° at 10 cells per
/// radius, so the raw estimate scatters by ~±25 %; one pass brings 90 % of
/// sphere vertices within 8 % (at the cost of blurring over ~2 cells).
///
/// The mesh must be consistently oriented (as from
/// [`super::marching::marching_cubes`]). Vertices with no usable face
/// (isolated, or only degenerate faces) get `k1 = k2 = 0`; triangles with an
/// out-of-range index are ignored.
pub fn principal_curvatures_smoothed(
    mesh: &SurfaceMesh,
    passes: usize,
) -> Vec<PrincipalCurvatures> {
    let nv = mesh.vertices.len();
    let faces: Vec<[usize; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|v| v as usize))
        .filter(|t| t.iter().all(|&v| v < nv))
        .collect();
    let (rep, pos, faces) = weld_short_edges(&mesh.vertices, &faces, 0.01);
    let normal = angle_weighted_normals(&pos, &faces);
    let frame: Vec<Frame> = normal
        .iter()
        .map(|&n| {
            // Any right-handed tangent basis will do: only eigenvalues are kept.
            let u = n.any_orthonormal_vector();
            Frame {
                u,
                v: n.cross(u),
                n,
            }
        })
        .collect();
    let (mut tensor, area) = vertex_tensors(&pos, &faces, &frame);
    if passes > 0 {
        let (off, nbr) = adjacency(pos.len(), &faces);
        let mut prev = tensor.clone();
        for _ in 0..passes {
            std::mem::swap(&mut prev, &mut tensor);
            for v in (0..pos.len()).filter(|&v| area[v] > 0.0) {
                // Voronoi-area-weighted mean over the closed 1-ring.
                let mut acc = prev[v].map(|x| x * area[v]);
                let mut w = area[v];
                for &u in &nbr[off[v]..off[v + 1]] {
                    if area[u] > 0.0 {
                        let t = reexpress(prev[u], &frame[u], &frame[v]);
                        acc.iter_mut().zip(t).for_each(|(a, x)| *a += area[u] * x);
                        w += area[u];
                    }
                }
                tensor[v] = acc.map(|x| x / w);
            }
        }
    }
    rep.iter()
        .map(|&r| {
            if area[r] <= 0.0 {
                return PrincipalCurvatures::default();
            }
            // Eigenvalues of the symmetric 2x2 tensor [[ku, kuv], [kuv, kv]].
            let [ku, kuv, kv] = tensor[r];
            let mean = 0.5 * (ku + kv);
            let dev = (0.25 * (ku - kv) * (ku - kv) + kuv * kuv).sqrt();
            PrincipalCurvatures {
                k1: mean + dev,
                k2: mean - dev,
            }
        })
        .collect()
}

/// Orthonormal tangent frame (u, v) with normal n = u x v. Meaningless when
/// n is zero, but such vertices get no area and are never read.
#[derive(Debug, Clone, Copy)]
struct Frame {
    u: DVec3,
    v: DVec3,
    n: DVec3,
}

/// Merges vertices joined by an edge shorter than `rel` times the mean edge
/// length (union-find over mesh edges, no spatial hashing). Returns the map
/// from old to merged vertex, merged positions and the surviving faces.
fn weld_short_edges(
    pos: &[DVec3],
    faces: &[[usize; 3]],
    rel: f64,
) -> (Vec<usize>, Vec<DVec3>, Vec<[usize; 3]>) {
    fn root(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let edges = || {
        faces
            .iter()
            .flat_map(|f| [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])])
    };
    let n_edges = 3 * faces.len();
    let mean = edges().map(|(a, b)| pos[a].distance(pos[b])).sum::<f64>() / n_edges.max(1) as f64;
    let mut parent: Vec<usize> = (0..pos.len()).collect();
    for (a, b) in edges() {
        if pos[a].distance(pos[b]) < rel * mean {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut merged = vec![usize::MAX; pos.len()];
    let mut rep = Vec::with_capacity(pos.len());
    let mut new_pos = Vec::with_capacity(pos.len());
    for v in 0..pos.len() {
        let r = root(&mut parent, v);
        if merged[r] == usize::MAX {
            merged[r] = new_pos.len();
            new_pos.push(pos[r]);
        }
        rep.push(merged[r]);
    }
    let new_faces = faces
        .iter()
        .map(|f| f.map(|v| rep[v]))
        .filter(|f| f[0] != f[1] && f[1] != f[2] && f[2] != f[0])
        .collect();
    (rep, new_pos, new_faces)
}

/// Unit vertex normals weighted by the face angle at the vertex (Thürmer &
/// Wüthrich 1998): unlike area weights they are insensitive to the very
/// uneven triangle sizes marching cubes produces (twice as accurate here).
fn angle_weighted_normals(p: &[DVec3], faces: &[[usize; 3]]) -> Vec<DVec3> {
    let mut n = vec![DVec3::ZERO; p.len()];
    for f in faces {
        let fnrm = (p[f[1]] - p[f[0]])
            .cross(p[f[2]] - p[f[0]])
            .normalize_or_zero();
        for c in 0..3 {
            let (a, b, d) = (f[c], f[(c + 1) % 3], f[(c + 2) % 3]);
            n[a] += fnrm * (p[b] - p[a]).angle_between(p[d] - p[a]);
        }
    }
    n.iter_mut().for_each(|v| *v = v.normalize_or_zero());
    n
}

/// Vertex neighbours in compressed rows: `nbr[off[v]..off[v + 1]]`.
fn adjacency(nv: usize, faces: &[[usize; 3]]) -> (Vec<usize>, Vec<usize>) {
    let mut start = vec![0usize; nv + 1];
    for f in faces {
        f.iter().for_each(|&v| start[v + 1] += 2);
    }
    for i in 0..nv {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut raw = vec![0usize; start[nv]];
    for f in faces {
        for c in 0..3 {
            let v = f[c];
            raw[fill[v]] = f[(c + 1) % 3];
            raw[fill[v] + 1] = f[(c + 2) % 3];
            fill[v] += 2;
        }
    }
    // Each neighbour appears twice around a manifold vertex; keep it once.
    let mut off = vec![0usize; nv + 1];
    let mut nbr = Vec::with_capacity(raw.len() / 2);
    for v in 0..nv {
        let row = &mut raw[start[v]..start[v + 1]];
        row.sort_unstable();
        for (i, &x) in row.iter().enumerate() {
            if i == 0 || row[i - 1] != x {
                nbr.push(x);
            }
        }
        off[v + 1] = nbr.len();
    }
    (off, nbr)
}

/// Re-expresses a tensor (ku, kuv, kv) given in frame `src` in frame `dst`
/// ("Coordinate system transformations", Rusinkiewicz 2004): rotate `dst`'s
/// basis about n_dst x n_src until coplanar with `src`, then take
/// II(u', u'), II(u', v'), II(v', v').
fn reexpress(t: [f64; 3], src: &Frame, dst: &Frame) -> [f64; 3] {
    let up = rotate_into(dst.u, dst.n, src.n);
    let vp = rotate_into(dst.v, dst.n, src.n);
    let (u1, v1) = (up.dot(src.u), up.dot(src.v));
    let (u2, v2) = (vp.dot(src.u), vp.dot(src.v));
    let [e, f, g] = t;
    [
        u1 * u1 * e + 2.0 * u1 * v1 * f + v1 * v1 * g,
        u1 * u2 * e + (u1 * v2 + u2 * v1) * f + v1 * v2 * g,
        u2 * u2 * e + 2.0 * u2 * v2 * f + v2 * v2 * g,
    ]
}

/// Per-vertex tensors ("Per-vertex curvature", Rusinkiewicz 2004): each face's
/// fit is re-expressed in the corner's frame and weighted by the corner's
/// Voronoi area. Returns the normalised tensors and each vertex's total area.
fn vertex_tensors(
    pos: &[DVec3],
    faces: &[[usize; 3]],
    frame: &[Frame],
) -> (Vec<[f64; 3]>, Vec<f64>) {
    let mut acc = vec![[0.0f64; 3]; pos.len()];
    let mut area = vec![0.0f64; pos.len()];
    for f in faces {
        let p = f.map(|v| pos[v]);
        let Some((face_frame, ii)) = face_second_fundamental_form(p, f.map(|v| frame[v].n)) else {
            continue;
        };
        let w = corner_areas(p);
        for c in 0..3 {
            let t = reexpress(ii, &face_frame, &frame[f[c]]);
            acc[f[c]]
                .iter_mut()
                .zip(t)
                .for_each(|(a, x)| *a += w[c] * x);
            area[f[c]] += w[c];
        }
    }
    for (a, &w) in acc.iter_mut().zip(&area) {
        if w > 0.0 {
            *a = a.map(|x| x / w);
        }
    }
    (acc, area)
}

/// Per-face fit ("Per-face curvature" in Rusinkiewicz 2004): in the face frame
/// (u, v), find the symmetric II = [[e, f], [f, g]] minimising
/// sum_i |II (e_i.u, e_i.v) - (dn_i.u, dn_i.v)|² over the three edges e_i and
/// the matching normal differences dn_i (6 equations, 3 unknowns). Returns
/// the face frame and (e, f, g), or `None` for a degenerate face.
fn face_second_fundamental_form(p: [DVec3; 3], n: [DVec3; 3]) -> Option<(Frame, [f64; 3])> {
    let nf = (p[1] - p[0]).cross(p[2] - p[0]);
    let scale = (p[1] - p[0])
        .length_squared()
        .max((p[2] - p[1]).length_squared())
        .max((p[0] - p[2]).length_squared());
    // Needle/zero-area faces carry no curvature information.
    if nf.length() <= 1e-12 * scale || n.contains(&DVec3::ZERO) {
        return None;
    }
    let nf = nf.normalize();
    let uf = (p[2] - p[1]).normalize();
    let vf = nf.cross(uf);

    // Normal equations A^T A x = A^T b of the 6x3 system.
    let mut ata = [[0.0f64; 3]; 3];
    let mut atb = [0.0f64; 3];
    for i in 0..3 {
        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
        let e = p[b] - p[a];
        let dn = n[b] - n[a];
        let (eu, ev) = (e.dot(uf), e.dot(vf));
        for (row, rhs) in [([eu, ev, 0.0], dn.dot(uf)), ([0.0, eu, ev], dn.dot(vf))] {
            for r in 0..3 {
                for c in 0..3 {
                    ata[r][c] += row[r] * row[c];
                }
                atb[r] += row[r] * rhs;
            }
        }
    }
    solve3(ata, atb).map(|x| {
        (
            Frame {
                u: uf,
                v: vf,
                n: nf,
            },
            x,
        )
    })
}

/// Solves a symmetric positive (semi-)definite 3x3 system by Cramer's rule;
/// `None` when it is near-singular relative to its scale.
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let det = det3(m);
    let tr = m[0][0] + m[1][1] + m[2][2];
    // Written so that NaN input also lands here.
    if det.abs().partial_cmp(&(1e-12 * tr * tr * tr)) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let mut x = [0.0; 3];
    for (c, xc) in x.iter_mut().enumerate() {
        let mut mc = m;
        for r in 0..3 {
            mc[r][c] = b[r];
        }
        *xc = det3(mc) / det;
    }
    Some(x)
}

/// Share of a triangle's area attributed to each corner: the Voronoi region
/// for non-obtuse triangles, else half the area to the obtuse corner and a
/// quarter to the others (the "mixed area" of Meyer et al. 2003, which
/// Rusinkiewicz 2004 uses to weight face contributions at a vertex).
fn corner_areas(p: [DVec3; 3]) -> [f64; 3] {
    // e[i] is the edge opposite corner i.
    let e = [p[2] - p[1], p[0] - p[2], p[1] - p[0]];
    let area = 0.5 * e[0].cross(e[1]).length();
    if area <= 0.0 {
        return [0.0; 3];
    }
    let l2 = e.map(|x| x.length_squared());
    // Barycentric weights of the circumcentre, up to a common factor.
    let bw = [
        l2[0] * (l2[1] + l2[2] - l2[0]),
        l2[1] * (l2[2] + l2[0] - l2[1]),
        l2[2] * (l2[0] + l2[1] - l2[2]),
    ];
    if let Some(obtuse) = bw.iter().position(|&b| b <= 0.0) {
        let mut w = [0.25 * area; 3];
        w[obtuse] = 0.5 * area;
        return w;
    }
    // Circumcentre inside: corner i owns half of each of its two adjacent
    // sub-triangles (circumcentre, corner, neighbouring corner).
    let s = 0.5 * area / (bw[0] + bw[1] + bw[2]);
    [
        s * (bw[1] + bw[2]),
        s * (bw[2] + bw[0]),
        s * (bw[0] + bw[1]),
    ]
}

/// Rotates `x` by the rotation taking unit `from` onto unit `to` about their
/// common perpendicular (Rodrigues' formula). Opposite normals flip `x`.
fn rotate_into(x: DVec3, from: DVec3, to: DVec3) -> DVec3 {
    let axis = from.cross(to);
    let (s, c) = (axis.length(), from.dot(to));
    if s <= 1e-15 {
        return if c >= 0.0 { x } else { -x };
    }
    let k = axis / s;
    x * c + k.cross(x) * s + k * k.dot(x) * (1.0 - c)
}

/// Picks about `n` (exactly `min(n, len)`) measurements `[k1, k2]` from `curv`
/// without replacement, deterministically from `seed`, to form the shape descriptor of
/// Björkman et al. If `curv.len() <= n`, all measurements are returned in order.
pub fn sample_curvatures(curv: &[PrincipalCurvatures], n: usize, seed: u64) -> Vec<[f64; 2]> {
    if curv.len() <= n {
        return curv.iter().map(|c| [c.k1, c.k2]).collect();
    }
    let mut rng = <rand::rngs::SmallRng as rand::SeedableRng>::seed_from_u64(seed);
    rand::seq::index::sample(&mut rng, curv.len(), n)
        .into_iter()
        .map(|i| [curv[i].k1, curv[i].k2])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::marching::{ScalarGrid, marching_cubes};
    use super::*;

    fn grid_from(n: [usize; 3], h: f64, f: impl Fn(DVec3) -> f64) -> ScalarGrid {
        let origin = -0.5 * h * DVec3::new(n[0] as f64 - 1.0, n[1] as f64 - 1.0, n[2] as f64 - 1.0);
        let mut values = Vec::with_capacity(n[0] * n[1] * n[2]);
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    values.push(f(origin + h * DVec3::new(i as f64, j as f64, k as f64)));
                }
            }
        }
        ScalarGrid {
            origin,
            spacing: h,
            dims: n,
            values,
        }
    }

    fn median(mut x: Vec<f64>) -> f64 {
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    }

    /// Median of k1 and k2 within 15 % of 1/r, and >= 90 % of vertices within 15 %.
    fn assert_sphere_like(c: &[PrincipalCurvatures], r: f64) {
        let k = 1.0 / r;
        let (m1, m2) = (
            median(c.iter().map(|c| c.k1).collect()),
            median(c.iter().map(|c| c.k2).collect()),
        );
        assert!(
            (m1 / k - 1.0).abs() < 0.15 && (m2 / k - 1.0).abs() < 0.15,
            "medians {m1} {m2} vs {k}"
        );
        let good = c
            .iter()
            .filter(|c| (c.k1 / k - 1.0).abs() < 0.15 && (c.k2 / k - 1.0).abs() < 0.15)
            .count();
        assert!(
            good as f64 >= 0.9 * c.len() as f64,
            "{good} of {} within 15 %",
            c.len()
        );
    }

    fn icosphere(r: f64, levels: usize) -> SurfaceMesh {
        let t = (1.0 + 5f64.sqrt()) / 2.0;
        let mut v: Vec<DVec3> = [
            (-1.0, t, 0.0),
            (1.0, t, 0.0),
            (-1.0, -t, 0.0),
            (1.0, -t, 0.0),
            (0.0, -1.0, t),
            (0.0, 1.0, t),
            (0.0, -1.0, -t),
            (0.0, 1.0, -t),
            (t, 0.0, -1.0),
            (t, 0.0, 1.0),
            (-t, 0.0, -1.0),
            (-t, 0.0, 1.0),
        ]
        .iter()
        .map(|&(x, y, z)| DVec3::new(x, y, z).normalize())
        .collect();
        let mut f: Vec<[u32; 3]> = vec![
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ];
        for _ in 0..levels {
            let mut mid = std::collections::HashMap::new();
            let mut m = |a: u32, b: u32, v: &mut Vec<DVec3>| {
                *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                    v.push((v[a as usize] + v[b as usize]).normalize());
                    (v.len() - 1) as u32
                })
            };
            f = f
                .iter()
                .flat_map(|&[a, b, c]| {
                    let (ab, bc, ca) = (m(a, b, &mut v), m(b, c, &mut v), m(c, a, &mut v));
                    [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
                })
                .collect();
        }
        SurfaceMesh {
            vertices: v.iter().map(|p| *p * r).collect(),
            triangles: f,
        }
    }

    #[test]
    fn sphere_from_marching_cubes() {
        let r = 0.05;
        // Centred (many nodes exactly on the surface) and off-centre.
        for off in [DVec3::ZERO, DVec3::new(0.0011, 0.0017, 0.0007)] {
            let g = grid_from([31; 3], 0.005, |p| (p - off).length() - r);
            assert_sphere_like(&principal_curvatures(&marching_cubes(&g, 0.0)), r);
        }
    }

    #[test]
    fn icosphere_is_exactly_curved() {
        let r = 0.05;
        let m = icosphere(r, 4);
        assert!(m.volume() > 0.0);
        assert_sphere_like(&principal_curvatures(&m), r);
        // The unsmoothed estimator is accurate on a fine, regular sphere.
        for c in principal_curvatures_smoothed(&m, 0) {
            assert!(
                (c.k1 * r - 1.0).abs() < 0.05 && (c.k2 * r - 1.0).abs() < 0.05,
                "{c:?}"
            );
        }
        // Flipping orientation flips the sign.
        let flipped = SurfaceMesh {
            vertices: m.vertices.clone(),
            triangles: m.triangles.iter().map(|&[a, b, c]| [a, c, b]).collect(),
        };
        let c = principal_curvatures(&flipped);
        assert!(median(c.iter().map(|c| c.k1).collect()) < -0.85 / r);
    }

    #[test]
    fn tilted_cylinder_side() {
        // Capped cylinder with its axis oblique to the grid, so the side is
        // not trivially straight along grid lines.
        let (r, half_len, h) = (0.04, 0.08, 0.005);
        let axis = DVec3::new(1.0, 0.4, 0.25).normalize();
        let field = |p: DVec3| {
            {
                let a = p.dot(axis);
                (p - a * axis).length().max(0.0) - r
            }
            .max(p.dot(axis).abs() - half_len)
        };
        let m = marching_cubes(&grid_from([49, 37, 37], h, field), 0.0);
        let c = principal_curvatures(&m);
        let side: Vec<PrincipalCurvatures> = m
            .vertices
            .iter()
            .zip(&c)
            .filter(|(p, _)| p.dot(axis).abs() < half_len - 0.02)
            .map(|(_, c)| *c)
            .collect();
        assert!(side.len() > 500);
        let k1 = median(side.iter().map(|c| c.k1).collect());
        let k2 = median(side.iter().map(|c| c.k2.abs()).collect());
        assert!((k1 * r - 1.0).abs() < 0.15, "k1 {k1} vs {}", 1.0 / r);
        assert!(k2 * r < 0.15, "|k2| {k2}");
    }

    #[test]
    fn isolated_and_degenerate_vertices_are_zero() {
        let m = SurfaceMesh {
            vertices: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z, 2.0 * DVec3::X],
            triangles: vec![[0, 1, 4], [0, 1, 2], [0, 0, 7]],
        };
        let c = principal_curvatures(&m);
        assert_eq!(c.len(), 5);
        assert_eq!(c[3], PrincipalCurvatures::default());
        assert!(
            c.iter()
                .all(|c| c.k1.is_finite() && c.k2.is_finite() && c.k1 >= c.k2)
        );
        assert!(principal_curvatures(&SurfaceMesh::default()).is_empty());
    }

    #[test]
    fn sampling_is_deterministic_and_distinct() {
        let c: Vec<PrincipalCurvatures> = (0..2000)
            .map(|i| PrincipalCurvatures {
                k1: i as f64,
                k2: -(i as f64),
            })
            .collect();
        let a = sample_curvatures(&c, 500, 42);
        assert_eq!(a, sample_curvatures(&c, 500, 42));
        assert_ne!(a, sample_curvatures(&c, 500, 43));
        assert_eq!(a.len(), 500);
        let mut k: Vec<u64> = a.iter().map(|s| s[0] as u64).collect();
        k.sort_unstable();
        k.dedup();
        assert_eq!(k.len(), 500);
        // Spread over the whole range, not a prefix.
        assert!(k[0] < 100 && k[499] > 1900);
        assert_eq!(sample_curvatures(&c[..10], 500, 1).len(), 10);
        assert!(sample_curvatures(&c, 0, 1).is_empty());
    }
}
