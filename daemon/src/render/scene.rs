use glam::{Affine3A, Vec3};

use crate::model::{RobotModel, TriMesh};

/// One mesh placed on one link.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// Link index (drawn into T_s as `link + 1`).
    pub link: usize,
    /// Mesh frame in the link frame.
    pub origin: Affine3A,
    /// Index into [`RenderScene::meshes`].
    pub mesh: usize,
}

/// Render-ready geometry: each mesh stored once, parts referring to them.
#[derive(Debug, Clone, Default)]
pub struct RenderScene {
    /// Meshes.
    pub meshes: Vec<TriMesh>,
    /// Placed meshes.
    pub parts: Vec<Part>,
    /// Per mesh: whether back faces may be culled (the mesh is closed and consistently
    /// oriented). Real meshes often have holes or flipped triangles; those are drawn
    /// double-sided so that nothing behind them shows through.
    pub cull: Vec<bool>,
}

impl RenderScene {
    /// Every visual of `robot`.
    pub fn from_robot(robot: &RobotModel) -> Self {
        let parts = robot
            .links
            .iter()
            .enumerate()
            .flat_map(|(l, link)| {
                link.visuals.iter().map(move |v| Part {
                    link: l,
                    origin: Affine3A::from(v.origin.as_affine3()),
                    mesh: v.mesh,
                })
            })
            .collect();
        let cull = robot
            .meshes
            .iter()
            .map(TriMesh::is_closed_and_oriented)
            .collect();
        Self {
            meshes: robot.meshes.clone(),
            parts,
            cull,
        }
    }

    /// One mesh on link 0 (a rigid object).
    pub fn from_mesh(mesh: TriMesh) -> Self {
        let cull = vec![mesh.is_closed_and_oriented()];
        Self {
            meshes: vec![mesh],
            parts: vec![Part {
                link: 0,
                origin: Affine3A::IDENTITY,
                mesh: 0,
            }],
            cull,
        }
    }

    /// Adds a mesh (its culling decided from its topology) and returns its index.
    pub fn add_mesh(&mut self, mesh: TriMesh) -> usize {
        self.cull.push(mesh.is_closed_and_oriented());
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }

    /// Triangles drawn per frame.
    pub fn triangle_count(&self) -> usize {
        self.parts
            .iter()
            .map(|p| self.meshes[p.mesh].triangle_count())
            .sum()
    }

    /// Largest vertex count of one mesh (the rasteriser's scratch size).
    pub fn max_vertices(&self) -> usize {
        self.meshes
            .iter()
            .map(|m| m.positions.len())
            .max()
            .unwrap_or(0)
    }

    /// All geometry in one mesh in the world frame for the given link poses (for ray casting
    /// and checks, not for the hot path).
    pub fn world_mesh(&self, link_poses: &[glam::DAffine3]) -> Vec<(usize, TriMesh)> {
        self.parts
            .iter()
            .map(|p| {
                let m = Affine3A::from(link_poses[p.link].as_affine3()) * p.origin;
                (p.link, self.meshes[p.mesh].transformed(&m))
            })
            .collect()
    }

    /// The scene's vertex positions transformed, for bounds.
    pub fn bounds(&self, link_poses: &[glam::DAffine3]) -> Option<(Vec3, Vec3)> {
        let mut out: Option<(Vec3, Vec3)> = None;
        for (_, m) in self.world_mesh(link_poses) {
            if let Some((lo, hi)) = m.bounds() {
                out = Some(out.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
            }
        }
        out
    }
}
