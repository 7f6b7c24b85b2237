//! Marching-cubes case table, generated programmatically on first use.
//!
//! Rather than transcribing the classic 256-entry table of Lorensen & Cline
//! (1987), every case is triangulated from first principles:
//!
//! 1. On each cube face, the crossed edges are joined by line segments. A face
//!    with four crossed edges is ambiguous; we always *separate the inside
//!    corners* (each inside corner is cut off by its own segment). The rule
//!    depends only on the face's four corner signs, so the two cubes sharing a
//!    face always produce the same segments — that is what makes the mesh
//!    watertight.
//! 2. Segments are oriented so that the inside lies to a fixed side; they then
//!    chain into closed loops (every crossed edge has one incoming and one
//!    outgoing segment).
//! 3. Each loop is triangulated with a minimum-diagonal-length triangulation
//!    that never uses a diagonal between two points on the same cube face
//!    (such a diagonal could coincide with one chosen by the neighbouring
//!    cube, giving a non-manifold edge).
//!
//! Corner `c` of a cube sits at offset `(c & 1, (c >> 1) & 1, c >> 2)`.
//! Edges `0..4` run along x, `4..8` along y and `8..12` along z; within an
//! axis, `r = e % 4` encodes the two other offsets `(r & 1, r >> 1)` in
//! (x, y, z) order with the running axis skipped.

use std::sync::OnceLock;

use glam::DVec3;

/// The two corners joined by each cube edge, lower corner first.
pub const EDGE_CORNERS: [[u8; 2]; 12] = edge_corners();

const fn edge_corners() -> [[u8; 2]; 12] {
    let mut out = [[0u8; 2]; 12];
    let mut e = 0;
    while e < 12 {
        let axis = e / 4;
        let a = (e % 4) & 1;
        let b = (e % 4) >> 1;
        // Place the two "other" offsets on the non-running axes.
        let (c0, step) = match axis {
            0 => (2 * a + 4 * b, 1),
            1 => (a + 4 * b, 2),
            _ => (a + 2 * b, 4),
        };
        out[e] = [c0 as u8, (c0 + step) as u8];
        e += 1;
    }
    out
}

/// Triangles (as cube-edge indices, counter-clockwise seen from outside) for
/// all 256 inside/outside corner configurations. Bit `c` of the case index is
/// set when corner `c` is inside.
pub struct CaseTable {
    offsets: [u16; 257],
    tris: Vec<[u8; 3]>,
}

impl CaseTable {
    /// Triangles for one case.
    #[inline]
    pub fn triangles(&self, case: u8) -> &[[u8; 3]] {
        let c = case as usize;
        &self.tris[self.offsets[c] as usize..self.offsets[c + 1] as usize]
    }
}

/// The shared case table, built once on first call (about 1–2 ms).
pub fn case_table() -> &'static CaseTable {
    static TABLE: OnceLock<CaseTable> = OnceLock::new();
    TABLE.get_or_init(|| {
        let mut offsets = [0u16; 257];
        let mut tris = Vec::with_capacity(256 * 4);
        for case in 0..=255u8 {
            // The generator is a pure function of the case index; failure is a
            // programming error that `tests::all_cases_build` would catch.
            tris.extend(build_case(case).expect("marching-cubes case generation"));
            offsets[case as usize + 1] = tris.len() as u16;
        }
        CaseTable { offsets, tris }
    })
}

fn corner_pos(c: u8) -> DVec3 {
    DVec3::new(f64::from(c & 1), f64::from((c >> 1) & 1), f64::from(c >> 2))
}

fn edge_mid(e: usize) -> DVec3 {
    let [a, b] = EDGE_CORNERS[e];
    (corner_pos(a) + corner_pos(b)) * 0.5
}

/// Face `f = 2 * axis + side`: the four edges lying in it.
fn face_edges(f: usize) -> [usize; 4] {
    let (axis, side) = (f / 2, (f % 2) as u8);
    let mut out = [0; 4];
    let mut n = 0;
    for (e, &[a, b]) in EDGE_CORNERS.iter().enumerate() {
        let on = |c: u8| (c >> axis) & 1 == side;
        if e / 4 != axis && on(a) && on(b) {
            out[n] = e;
            n += 1;
        }
    }
    out
}

fn share_face(e0: usize, e1: usize) -> bool {
    (0..6).any(|f| {
        let fe = face_edges(f);
        fe.contains(&e0) && fe.contains(&e1)
    })
}

/// Triangulates one configuration; `Err` means an internal inconsistency.
pub(crate) fn build_case(case: u8) -> Result<Vec<[u8; 3]>, String> {
    let inside = |c: u8| (case >> c) & 1 == 1;
    let crossed = |e: usize| inside(EDGE_CORNERS[e][0]) != inside(EDGE_CORNERS[e][1]);
    const NONE: usize = usize::MAX;
    let mut next = [NONE; 12];

    for f in 0..6 {
        let fe = face_edges(f);
        let hit: Vec<usize> = fe.iter().copied().filter(|&e| crossed(e)).collect();
        let segs: Vec<(usize, usize)> = match hit.len() {
            0 => Vec::new(),
            2 => vec![(hit[0], hit[1])],
            4 => {
                // Ambiguous face: cut off each inside corner separately.
                let mut s = Vec::new();
                for c in 0..8u8 {
                    let touching: Vec<usize> = fe
                        .iter()
                        .copied()
                        .filter(|&e| EDGE_CORNERS[e].contains(&c))
                        .collect();
                    if touching.len() == 2 && inside(c) {
                        s.push((touching[0], touching[1]));
                    }
                }
                s
            }
            n => return Err(format!("case {case}: face {f} has {n} crossed edges")),
        };
        let normal = {
            let mut n = DVec3::ZERO;
            n[f / 2] = if f % 2 == 1 { 1.0 } else { -1.0 };
            n
        };
        for (p, q) in segs {
            // Orient p->q so that (q - p) x n_face points to the inside: the
            // neighbouring cube sees the opposite face normal and hence the
            // reversed segment, as a closed oriented surface requires.
            let d = edge_mid(q) - edge_mid(p);
            let a = EDGE_CORNERS[p][0];
            let side = d.cross(normal).dot(corner_pos(a) - edge_mid(p));
            let (p, q) = if (side > 0.0) == inside(a) {
                (p, q)
            } else {
                (q, p)
            };
            if next[p] != NONE {
                return Err(format!("case {case}: edge {p} has two successors"));
            }
            next[p] = q;
        }
    }

    let mut seen = [false; 12];
    let mut tris = Vec::new();
    for start in 0..12 {
        if !crossed(start) || seen[start] {
            continue;
        }
        let mut lp = Vec::new();
        let mut e = start;
        while !seen[e] {
            seen[e] = true;
            lp.push(e);
            e = next[e];
            if e == NONE {
                return Err(format!("case {case}: open loop"));
            }
        }
        if e != start {
            return Err(format!("case {case}: loop does not close"));
        }
        triangulate_loop(&lp, &mut tris).map_err(|m| format!("case {case}: {m}"))?;
    }
    if (0..12).any(|e| crossed(e) != seen[e]) {
        return Err(format!("case {case}: edge outside any loop"));
    }
    Ok(tris)
}

/// Minimum-weight polygon triangulation (O(n^3) dynamic programme; n <= 12),
/// keeping the loop order so triangle orientation follows the loop.
fn triangulate_loop(lp: &[usize], out: &mut Vec<[u8; 3]>) -> Result<(), String> {
    let n = lp.len();
    if n < 3 {
        return Err(format!("loop of length {n}"));
    }
    let weight = |i: usize, j: usize| -> f64 {
        if j == i + 1 || (i == 0 && j == n - 1) {
            0.0
        } else if share_face(lp[i], lp[j]) {
            f64::INFINITY
        } else {
            edge_mid(lp[i]).distance(edge_mid(lp[j]))
        }
    };
    let mut cost = vec![vec![0.0f64; n]; n];
    let mut split = vec![vec![0usize; n]; n];
    for len in 2..n {
        for i in 0..n - len {
            let j = i + len;
            let best = (i + 1..j)
                .map(|k| (cost[i][k] + cost[k][j] + weight(i, k) + weight(k, j), k))
                .fold((f64::INFINITY, 0), |b, c| if c.0 < b.0 { c } else { b });
            cost[i][j] = best.0;
            split[i][j] = best.1;
        }
    }
    if !cost[0][n - 1].is_finite() {
        return Err(format!("no admissible triangulation of loop {lp:?}"));
    }
    let mut stack = vec![(0, n - 1)];
    while let Some((i, j)) = stack.pop() {
        if j < i + 2 {
            continue;
        }
        let k = split[i][j];
        out.push([lp[i] as u8, lp[k] as u8, lp[j] as u8]);
        stack.push((i, k));
        stack.push((k, j));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_corners_are_unit_axis_steps() {
        for (e, &[a, b]) in EDGE_CORNERS.iter().enumerate() {
            let d = corner_pos(b) - corner_pos(a);
            let mut want = DVec3::ZERO;
            want[e / 4] = 1.0;
            assert_eq!(d, want, "edge {e}");
        }
    }

    #[test]
    fn all_cases_build_and_use_each_crossed_edge() {
        for case in 0..=255u8 {
            let tris = build_case(case).unwrap_or_else(|m| panic!("{m}"));
            let inside = |c: u8| (case >> c) & 1 == 1;
            for (e, &[a, b]) in EDGE_CORNERS.iter().enumerate() {
                let crossed = inside(a) != inside(b);
                let used = tris.iter().any(|t| t.contains(&(e as u8)));
                assert_eq!(crossed, used, "case {case} edge {e}");
            }
            // Complementary cases need not mirror each other (the ambiguity
            // rule favours separating inside corners), but trivial ones are empty.
            if case == 0 || case == 255 {
                assert!(tris.is_empty());
            }
        }
        assert_eq!(case_table().triangles(1).len(), 1);
    }
}
