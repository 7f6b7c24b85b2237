//! Mesh repair for rendering: vertices merged where their positions are identical, and small
//! holes capped so that a mesh which is closed but for a few gaps (CAD exports usually are)
//! becomes closed, and its back faces can be culled — half the triangles of every frame.

use std::collections::HashMap;

use glam::Vec3;

use super::TriMesh;
use super::mesh::directed_edge_uses;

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
    /// The boundary is every edge traversed more often one way than the other, so a hole
    /// whose rim runs along another part's surface (a third triangle on an edge) is capped
    /// too, and so is a single face turned inside out (covered by its reversed copy). A mesh
    /// with larger openings, whose boundary does not close into loops, or inside out
    /// (negative volume), is not closed: it must be drawn double-sided.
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

/// The boundary of a welded mesh chained into loops: each directed edge a→b as many times
/// as it is traversed more often than b→a (once for an ordinary boundary edge; also where a
/// third triangle meets an edge, as where two parts of a CAD export touch). `None` when these
/// edges do not form loops.
fn boundary_loops(triangles: &[[u32; 3]]) -> Option<Vec<Vec<u32>>> {
    let uses = directed_edge_uses(triangles);
    let mut edges: Vec<(u32, u32)> = Vec::new();
    for (&(a, b), &n) in &uses {
        let back = uses.get(&(b, a)).copied().unwrap_or(0);
        edges.extend(std::iter::repeat_n((a, b), n.saturating_sub(back) as usize));
    }
    let mut next: HashMap<u32, Vec<u32>> = HashMap::new();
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
    fn a_face_turned_inside_out_is_covered_by_its_reversed_copy() {
        let b = box_mesh(Vec3::new(0.1, 0.1, 0.1));
        let mut m = b.clone();
        m.triangles[0].swap(1, 2);
        assert!(!m.is_closed_and_oriented());
        let (r, report) = m.repaired(1.0);
        // Each of its edges is traversed twice one way and never the other: one loop, twice.
        assert_eq!(report.boundary_edges, 6);
        assert_eq!(report.holes_capped, 2);
        assert!(report.closed);
        assert!((r.volume() - b.volume()).abs() < 1e-9);
    }

    #[test]
    fn a_hole_whose_rim_runs_along_another_surface_is_capped() {
        // A closed box with a fin: one triangle hinged on a box edge, so that edge has three
        // triangles (two one way, one the other), as where two parts of a CAD export meet.
        let mut m = box_mesh(Vec3::new(0.1, 0.1, 0.1));
        let t = m.triangles[0];
        let tip = m.positions.len() as u32;
        m.positions.push(Vec3::new(0.3, 0.3, 0.3));
        m.triangles.push([t[1], t[0], tip]);
        assert!(!m.is_closed_and_oriented());
        let (r, report) = m.repaired(1.0);
        assert_eq!(report.boundary_edges, 3);
        assert_eq!(report.holes_capped, 1);
        assert!(report.closed && r.is_closed_and_oriented());
    }

    #[test]
    fn a_mesh_inside_out_is_not_closed() {
        // Every edge balanced, but the normals face inwards.
        let mut m = box_mesh(Vec3::new(0.2, 0.2, 0.2));
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        assert!(m.volume() < 0.0);
        assert!(!m.is_closed_and_oriented());
        let (_, report) = m.repaired(1.0);
        assert_eq!(report.boundary_edges, 0);
        assert!(!report.closed);
    }

    #[test]
    fn two_boxes_sharing_an_edge_are_closed() {
        // Four triangles on the shared edge, two each way.
        let a = box_mesh(Vec3::new(0.1, 0.1, 0.1));
        let mut m = a.clone();
        let (lo, hi) = a.bounds().unwrap();
        let shift = Vec3::new(hi.x - lo.x, hi.y - lo.y, 0.0);
        m.append(&a.transformed(&glam::Affine3A::from_translation(shift)));
        let (w, _) = m.welded();
        let uses = directed_edge_uses(&w.triangles);
        assert!(uses.values().any(|&n| n == 2), "the boxes share an edge");
        assert!(m.is_closed_and_oriented());
    }
}
