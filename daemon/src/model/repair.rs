//! Mesh repair for rendering: vertices merged where their positions are identical, and small
//! holes capped so that a mesh which is closed but for a few gaps (CAD exports usually are)
//! becomes closed, and its back faces can be culled — half the triangles of every frame.

use std::collections::HashMap;

use glam::Vec3;

use super::TriMesh;

/// What [`TriMesh::repaired`] did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RepairReport {
    /// Vertices before merging.
    pub vertices_before: usize,
    /// Vertices after merging identical positions.
    pub vertices_after: usize,
    /// Triangles dropped because two of their corners merged.
    pub degenerate_dropped: usize,
    /// Boundary edges before capping (edges used by one triangle only).
    pub boundary_edges: usize,
    /// Holes capped.
    pub holes_capped: usize,
    /// The largest capped hole's radius (farthest boundary vertex from its centroid), m.
    pub largest_hole: f32,
    /// Area of the caps over the area of the mesh before capping.
    pub cap_area_fraction: f64,
    /// Whether the result is closed and consistently oriented (back faces may be culled).
    pub closed: bool,
}

impl TriMesh {
    /// The mesh with vertices at bit-identical positions merged (OBJ and STL readers
    /// duplicate a vertex per normal or per facet) and triangles that became degenerate
    /// dropped. Vertices keep their first-use order, so index locality is preserved.
    pub fn welded(&self) -> (Self, usize) {
        let mut id: HashMap<[u32; 3], u32> = HashMap::with_capacity(self.positions.len());
        let mut positions = Vec::new();
        let canon: Vec<u32> = self
            .positions
            .iter()
            .map(|p| {
                *id.entry(p.to_array().map(f32::to_bits)).or_insert_with(|| {
                    positions.push(*p);
                    positions.len() as u32 - 1
                })
            })
            .collect();
        let mut triangles = Vec::with_capacity(self.triangles.len());
        let mut dropped = 0;
        for t in &self.triangles {
            let c = t.map(|v| canon[v as usize]);
            if c[0] == c[1] || c[1] == c[2] || c[0] == c[2] {
                dropped += 1;
            } else {
                triangles.push(c);
            }
        }
        (
            Self {
                positions,
                triangles,
            },
            dropped,
        )
    }

    /// Welds the mesh, then caps its holes, each with a fan around the hole's centroid oriented
    /// like the surrounding surface, if the caps together have at most `max_cap_area` times
    /// the mesh's area (seams and gaps have almost none; a sheet or an open cup has a lot).
    /// A mesh with larger openings, or whose boundary is not a set of simple loops
    /// (non-manifold or inconsistently oriented), is left open: it must be drawn double-sided.
    pub fn repaired(&self, max_cap_area: f64) -> (Self, RepairReport) {
        let (mut mesh, dropped) = self.welded();
        let mut report = RepairReport {
            vertices_before: self.positions.len(),
            vertices_after: mesh.positions.len(),
            degenerate_dropped: dropped,
            ..RepairReport::default()
        };
        let Some(loops) = boundary_loops(&mesh.triangles) else {
            return (mesh, report);
        };
        report.boundary_edges = loops.iter().map(Vec::len).sum();
        let area = mesh.area();
        let mut caps = Vec::new();
        let mut cap_area = 0.0;
        for l in &loops {
            let p = |v: u32| mesh.positions[v as usize];
            let centroid = l.iter().fold(Vec3::ZERO, |s, &v| s + p(v)) / l.len() as f32;
            let radius = l
                .iter()
                .map(|&v| p(v).distance(centroid))
                .fold(0.0f32, f32::max);
            for (k, &a) in l.iter().enumerate() {
                let b = l[(k + 1) % l.len()];
                cap_area += 0.5 * f64::from((p(a) - centroid).cross(p(b) - centroid).length());
            }
            report.largest_hole = report.largest_hole.max(radius);
            caps.push((centroid, l));
        }
        report.cap_area_fraction = if area > 0.0 { cap_area / area } else { 0.0 };
        if report.cap_area_fraction > max_cap_area {
            return (mesh, report);
        }
        for (centroid, l) in caps {
            let c = mesh.positions.len() as u32;
            mesh.positions.push(centroid);
            // The surface runs a→b along the hole; the cap runs b→a, so each edge is then
            // shared by two triangles in opposite directions.
            for (k, &a) in l.iter().enumerate() {
                let b = l[(k + 1) % l.len()];
                mesh.triangles.push([b, a, c]);
            }
            report.holes_capped += 1;
        }
        report.closed = mesh.is_closed_and_oriented();
        (mesh, report)
    }
}

/// The boundary edges (a→b used once, b→a never) of a welded mesh chained into loops;
/// `None` when an edge is used twice in one direction or the boundary does not form loops.
fn boundary_loops(triangles: &[[u32; 3]]) -> Option<Vec<Vec<u32>>> {
    let mut uses: HashMap<(u32, u32), u32> = HashMap::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            *uses.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    if uses.values().any(|&n| n > 1) {
        return None;
    }
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
    let mut edges: Vec<(u32, u32)> = uses
        .keys()
        .filter(|&&(a, b)| !uses.contains_key(&(b, a)))
        .copied()
        .collect();
    edges.sort_unstable(); // deterministic loops whatever the hash order
    for &(a, b) in &edges {
        next.entry(a).or_default().push(b);
    }
    // Walk boundary edges; whenever the walk returns to a vertex already on it, the part
    // from there is a simple loop (holes that touch at a vertex are capped separately, so no
    // cap spoke is used twice).
    let mut loops = Vec::new();
    let mut on_path: HashMap<u32, usize> = HashMap::new();
    for &(start, _) in &edges {
        while next.get(&start).is_some_and(|v| !v.is_empty()) {
            let mut path = vec![start];
            on_path.clear();
            on_path.insert(start, 0);
            loop {
                let at = *path.last()?;
                let b = next.get_mut(&at)?.pop()?;
                if let Some(&j) = on_path.get(&b) {
                    for v in &path[j + 1..] {
                        on_path.remove(v);
                    }
                    loops.push(path.split_off(j));
                    if j == 0 {
                        break;
                    }
                    path.push(b);
                } else {
                    on_path.insert(b, path.len());
                    path.push(b);
                }
            }
        }
    }
    Some(loops)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::box_mesh;

    #[test]
    fn welding_an_unindexed_box_gives_eight_vertices() {
        let b = box_mesh(Vec3::new(0.1, 0.2, 0.3));
        // Unindex: three fresh vertices per triangle, as an STL file stores them.
        let mut soup = TriMesh::default();
        for t in &b.triangles {
            let n = soup.positions.len() as u32;
            soup.positions
                .extend(t.iter().map(|&v| b.positions[v as usize]));
            soup.triangles.push([n, n + 1, n + 2]);
        }
        assert_eq!(soup.positions.len(), 36);
        let (w, dropped) = soup.welded();
        assert_eq!(w.positions.len(), 8);
        assert_eq!(dropped, 0);
        assert_eq!(w.triangles.len(), 12);
        assert!(w.is_closed_and_oriented());
    }

    #[test]
    fn a_box_with_a_missing_face_is_capped_and_closed() {
        let b = box_mesh(Vec3::new(0.1, 0.1, 0.1));
        let mut open = b.clone();
        open.triangles.truncate(10); // drop one face (two triangles)
        assert!(!open.is_closed_and_oriented());
        let (r, report) = open.repaired(0.25);
        assert_eq!(report.holes_capped, 1);
        assert_eq!(report.boundary_edges, 4);
        assert!(report.closed);
        assert!(r.is_closed_and_oriented());
        // The cap restores the volume: it is the missing face (split into a fan).
        assert!((r.volume() - b.volume()).abs() < 1e-9);
    }

    #[test]
    fn a_hole_larger_than_the_limit_stays_open() {
        let mut open = box_mesh(Vec3::new(0.1, 0.1, 0.1));
        open.triangles.truncate(10);
        // The missing face is a fifth of the rest.
        let (r, report) = open.repaired(0.1);
        assert!((report.cap_area_fraction - 0.2).abs() < 1e-6);
        assert_eq!(report.holes_capped, 0);
        assert!(!report.closed);
        assert_eq!(r.triangles.len(), 10);
    }

    #[test]
    fn an_inconsistently_oriented_mesh_is_left_alone() {
        let mut m = box_mesh(Vec3::new(0.1, 0.1, 0.1));
        m.triangles[0].swap(1, 2);
        let (_, report) = m.repaired(1.0);
        assert!(!report.closed);
        assert_eq!(report.holes_capped, 0);
    }
}
