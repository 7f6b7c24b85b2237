use glam::{Affine3A, Vec3};

use super::raster::TriangleBatches;
use crate::model::{RepairReport, RobotModel, TriMesh};

/// A mesh's holes are capped when a scene is built if the caps add at most this fraction to
/// its area. CAD exports leave seams and small gaps that make a mesh "open" although the part
/// is solid; capped, the mesh is closed and its back faces are culled. Visible pixels change
/// only where a ray would have passed through a gap into the part's inside.
pub const MAX_CAP_AREA: f64 = 0.5;

/// A mesh prepared for rendering: welded, small holes capped; whether it may be culled.
fn prepare(mesh: &TriMesh) -> (TriMesh, RepairReport) {
    mesh.repaired(MAX_CAP_AREA)
}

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
    /// Meshes (private, with `cull`, `repairs` and `batches`: they are built together and
    /// must stay in step).
    meshes: Vec<TriMesh>,
    /// Placed meshes.
    pub parts: Vec<Part>,
    /// Per mesh: whether back faces may be culled (the mesh is closed and consistently
    /// oriented, after repair). Meshes that stay open or have flipped triangles are drawn
    /// double-sided so that nothing behind them shows through.
    cull: Vec<bool>,
    /// Per mesh: what the repair did (vertices merged, holes capped).
    repairs: Vec<RepairReport>,
    /// Per mesh: its triangles regrouped for the vector pass (`None`: scalar only).
    batches: Vec<Option<TriangleBatches>>,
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
        let mut scene = Self {
            parts,
            ..Self::default()
        };
        for m in &robot.meshes {
            scene.add_mesh(m.clone());
        }
        scene
    }

    /// Every visual of `robot` as its files give it: no welding, no capping, every mesh drawn
    /// double-sided. The reference for what repair changes in a picture.
    pub fn from_robot_unrepaired(robot: &RobotModel) -> Self {
        let mut scene = Self::from_robot(robot);
        scene.meshes = robot.meshes.clone();
        scene.cull = vec![false; robot.meshes.len()];
        scene.repairs = vec![RepairReport::default(); robot.meshes.len()];
        scene.batches = robot
            .meshes
            .iter()
            .map(|m| TriangleBatches::new(m, false))
            .collect();
        scene
    }

    /// The meshes, each stored once.
    pub fn meshes(&self) -> &[TriMesh] {
        &self.meshes
    }

    /// Per mesh: whether back faces are culled (the mesh is closed and consistently oriented,
    /// after repair). Meshes that stay open or have flipped triangles are drawn double-sided
    /// so that nothing behind them shows through.
    pub fn cull(&self) -> &[bool] {
        &self.cull
    }

    /// Per mesh: what the repair did (vertices merged, holes capped).
    pub fn repairs(&self) -> &[RepairReport] {
        &self.repairs
    }

    /// Per mesh: its triangles regrouped for the vector pass.
    pub(crate) fn batches(&self, mesh: usize) -> Option<&TriangleBatches> {
        self.batches.get(mesh).and_then(Option::as_ref)
    }

    /// One mesh on link 0 (a rigid object).
    pub fn from_mesh(mesh: TriMesh) -> Self {
        let mut scene = Self {
            parts: vec![Part {
                link: 0,
                origin: Affine3A::IDENTITY,
                mesh: 0,
            }],
            ..Self::default()
        };
        scene.add_mesh(mesh);
        scene
    }

    /// Adds a mesh (welded, small holes capped, culling decided from the result) and returns
    /// its index.
    pub fn add_mesh(&mut self, mesh: TriMesh) -> usize {
        let (mesh, report) = prepare(&mesh);
        self.cull.push(report.closed);
        self.batches
            .push(TriangleBatches::new(&mesh, report.closed));
        self.repairs.push(report);
        self.meshes.push(mesh);
        self.meshes.len() - 1
    }

    /// A lighter copy for tracking, kept apart from the full scene: every mesh simplified to
    /// within `max_error` metres of its surface ([`TriMesh::simplified`]). Returns the copy
    /// and the largest error reached, m. At 1 m from a 525 px focal length, 1 mm is 0.5 px.
    pub fn simplified(&self, max_error: f32) -> (Self, f32) {
        let mut out = Self {
            parts: self.parts.clone(),
            ..Self::default()
        };
        let mut worst = 0.0f32;
        for m in &self.meshes {
            let (s, err) = m.simplified(max_error);
            worst = worst.max(err);
            let closed = s.is_closed_and_oriented();
            out.cull.push(closed);
            out.repairs.push(RepairReport {
                vertices_before: m.positions.len(),
                vertices_after: s.positions.len(),
                closed: *out.cull.last().unwrap_or(&false),
                ..RepairReport::default()
            });
            out.batches.push(TriangleBatches::new(&s, closed));
            out.meshes.push(s);
        }
        (out, worst)
    }

    /// The scene with the triangles that no camera outside their part can see dropped from
    /// every culled mesh ([`TriMesh::seen_from_outside`], `directions` on the sphere), and
    /// how many fewer triangles a frame draws. The maps stay those of the full scene wherever
    /// the camera is outside every part (the tests compare them on the real robots); where
    /// the near plane cuts into a part, what shows inside it differs. Meshes drawn
    /// double-sided are kept whole. Simplify the full scene for a tracking mesh, not this
    /// one: its meshes are no longer closed, and would be drawn double-sided.
    pub fn without_hidden(&self, directions: usize) -> (Self, usize) {
        let mut out = self.clone();
        for (i, mesh) in self.meshes.iter().enumerate() {
            if !self.cull[i] {
                continue;
            }
            let seen = mesh.seen_from_outside(directions);
            if seen.iter().all(|&s| s) {
                continue;
            }
            let kept = mesh.with_triangles(&seen);
            out.batches[i] = TriangleBatches::new(&kept, true);
            out.meshes[i] = kept;
        }
        let dropped = self.triangle_count() - out.triangle_count();
        (out, dropped)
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
