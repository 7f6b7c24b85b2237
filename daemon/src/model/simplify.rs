//! A lighter tracking mesh: the same surface with fewer triangles, within a stated distance
//! of the original (meshoptimizer's quadric-error edge collapse, through the `meshopt`
//! crate). The full mesh is kept; the simplified one is a separate copy.

use super::TriMesh;

impl TriMesh {
    /// The mesh simplified by edge collapses for as long as the surface stays within
    /// `max_error` metres of the original (meshoptimizer's error estimate, absolute). Returns
    /// the mesh and the error reached, m. Vertices are welded first, so that collapses are
    /// not blocked by duplicated normals; unused vertices are dropped.
    pub fn simplified(&self, max_error: f32) -> (Self, f32) {
        let (welded, _) = self.welded();
        let indices: Vec<u32> = welded.triangles.iter().flatten().copied().collect();
        let positions: Vec<[f32; 3]> = welded.positions.iter().map(|p| p.to_array()).collect();
        let mut reached = 0.0f32;
        let kept = meshopt::simplify_decoder(
            &indices,
            &positions,
            0, // as few triangles as the error allows
            max_error.max(0.0),
            meshopt::SimplifyOptions::ErrorAbsolute,
            Some(&mut reached),
        );
        // Only the vertices still in use, in first-use order.
        let triangles = kept.chunks_exact(3).map(|t| [t[0], t[1], t[2]]);
        let out = TriMesh::compacted(&welded.positions, triangles);
        (out, reached)
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::model::{box_mesh, sphere_mesh};

    #[test]
    fn a_box_is_already_minimal() {
        let b = box_mesh(Vec3::splat(0.1));
        let (s, err) = b.simplified(0.001);
        assert_eq!(s.triangle_count(), 12);
        assert!(err <= 1e-6);
        assert!((s.volume() - b.volume()).abs() < 1e-9);
    }

    #[test]
    fn a_fine_sphere_loses_triangles_within_the_bound() {
        let fine = sphere_mesh(0.1, 48);
        let (s, err) = fine.simplified(0.001);
        assert!(
            s.triangle_count() * 2 < fine.triangle_count(),
            "{}",
            s.triangle_count()
        );
        assert!(err <= 0.001);
        // Every kept vertex still lies on the sphere to within the bound.
        for p in &s.positions {
            assert!((p.length() - 0.1).abs() <= 0.001 + 1e-5, "{p}");
        }
        assert!(s.is_closed_and_oriented());
        // And the volume barely changes.
        assert!((s.volume() / fine.volume() - 1.0).abs() < 0.05);
    }
}
