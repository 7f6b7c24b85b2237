//! The object library of paper A's experiments (Sec. IV, Fig. 4): four cylinders, three
//! boxes and three spray bottles, as closed meshes standing on z = 0, plus a parry3d
//! collider for inside/outside and contact queries.
//!
//! The paper gives no dimensions; these are household objects of the kinds named, sized so
//! that the statements it does make hold: *cyl-2* and *box-2* are low enough that only 3 and
//! 2 of the 6 touch heights fit (27 and 18 touches instead of 54), *box-1* is thinner than
//! the other boxes, *cyl-4* is elongated and *cyl-1* short and wide, and *cyl-3*'s
//! height/width ratio matches *box-1*'s and *box-3*'s (≈ 1.8–2).
//!
//! | name | category | size (cm): Ø × h, or x × y × h | stands for |
//! |---|---|---|---|
//! | cyl-1 | cylinder | Ø 9.0 × 13.5 | wide can / jar |
//! | cyl-2 | cylinder | Ø 8.0 × 7.5 | short food can (3 heights) |
//! | cyl-3 | cylinder | Ø 7.5 × 15.0 | drinking glass (h/w 2.0) |
//! | cyl-4 | cylinder | Ø 6.0 × 22.0 | tube / crisps can (elongated) |
//! | box-1 | box | 9.0 × 3.5 × 16.0 | thin box (h/w 1.8) |
//! | box-2 | box | 9.0 × 7.0 × 5.5 | low box (2 heights) |
//! | box-3 | box | 8.0 × 6.0 × 16.0 | box (h/w 2.0) |
//! | spray-1 | spray | body 8.0 × 5.2, total h 25.0 | trigger spray, flat-oval body |
//! | spray-2 | spray | body 7.2 × 6.4, total h 27.0 | trigger spray, rounder body |
//! | spray-3 | spray | body 6.6 × 4.4, total h 22.0 | small trigger spray, squarish body |
//!
//! A spray bottle is lofted through star-shaped cross-sections: a superelliptic body with a
//! bevelled base, an eased shoulder, a round neck and a trigger head that juts 3–3.5 cm
//! forward (+x) over the neck, its flat underside being the overhang. The trigger lever is
//! left out (it would need a cross-section in two pieces).
//!
//! Collider: a parry3d `TriMesh` with `ORIENTED` pseudo-normals (vertices merged), so
//! `project_point(.., solid = false)` returns the nearest surface point *and* a correct
//! `is_inside` for any closed, outward-oriented mesh (Bærentzen & Aanæs' angle-weighted
//! pseudo-normal test). That works for the paper objects and for any closed OBJ/STL mesh
//! alike, and the signed distance it gives is what the tactile cells need.

use glam::{Affine3A, DVec3, Quat, Vec3};
use parry3d::math::Pose;
use parry3d::shape::{TriMesh as ParryMesh, TriMeshBuilderError, TriMeshFlags};

// The one line to swap for `glance::model::TriMesh` (same fields).
use glance::model::TriMesh;

pub(crate) mod build;

use build::{SPRAYS, cuboid, cylinder, spray};

/// Names of the ten objects of paper A, in the paper's order.
pub const PAPER_OBJECTS: [&str; 10] = [
    "cyl-1", "cyl-2", "cyl-3", "cyl-4", "box-1", "box-2", "box-3", "spray-1", "spray-2", "spray-3",
];

/// Lowest palm-centre height (m above the table) a touch may use: the thumb pad (20.4 mm
/// wide, centred on the palm line) then clears the table by ≈ 5 mm.
pub const MIN_PALM_HEIGHT: f64 = 0.015;
/// How far (m) below the object's top the palm line must stay, so that ≥ 15 mm of the
/// thumb pad's width lies on the object.
pub const TOP_MARGIN: f64 = 0.005;

/// Shape category of paper A (the groups the curvature descriptor should find).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Category {
    /// Cans, glasses, tubes.
    Cylinder,
    /// Boxes.
    Box,
    /// Trigger spray bottles.
    Spray,
}

/// Why a mesh cannot be used as a touch object.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ObjectError {
    /// The mesh has no triangles.
    #[error("mesh has no triangles")]
    Empty,
    /// A vertex is NaN or infinite, or a triangle index is out of range.
    #[error("mesh has a non-finite vertex or an out-of-range index")]
    Invalid,
    /// Some edges are not shared by exactly two oppositely oriented triangles, so
    /// inside/outside is undefined.
    #[error("mesh is not closed and consistently oriented ({bad_edges} bad edges)")]
    NotClosed {
        /// Directed edges without a matching opposite edge.
        bad_edges: usize,
    },
    /// The mesh is closed but its triangles face inward (negative volume).
    #[error("mesh is inside out (volume {volume} m³)")]
    InsideOut {
        /// Signed volume.
        volume: f64,
    },
    /// parry3d refused the mesh.
    #[error("collider: {0}")]
    Collider(#[from] TriMeshBuilderError),
}

/// An object's geometry in its own frame: base on z = 0, centred at x = y = 0.
#[derive(Clone)]
pub struct TouchObjectShape {
    name: String,
    category: Option<Category>,
    mesh: TriMesh,
    collider: ParryMesh,
    height: f32,
    radius: f32,
    volume: f64,
    centroid: Vec3,
}

impl std::fmt::Debug for TouchObjectShape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TouchObjectShape")
            .field("name", &self.name)
            .field("category", &self.category)
            .field("triangles", &self.mesh.triangles.len())
            .field("height", &self.height)
            .field("radius", &self.radius)
            .field("volume", &self.volume)
            .finish()
    }
}

/// One of the ten paper objects by name (see the module table); `None` for another name.
pub fn paper_object(name: &str) -> Option<TouchObjectShape> {
    let (category, mesh) = match name {
        "cyl-1" => (Category::Cylinder, cylinder(0.045, 0.135)),
        "cyl-2" => (Category::Cylinder, cylinder(0.040, 0.075)),
        "cyl-3" => (Category::Cylinder, cylinder(0.0375, 0.150)),
        "cyl-4" => (Category::Cylinder, cylinder(0.030, 0.220)),
        "box-1" => (Category::Box, cuboid(0.090, 0.035, 0.160)),
        "box-2" => (Category::Box, cuboid(0.090, 0.070, 0.055)),
        "box-3" => (Category::Box, cuboid(0.080, 0.060, 0.160)),
        "spray-1" => (Category::Spray, spray(&SPRAYS[0])),
        "spray-2" => (Category::Spray, spray(&SPRAYS[1])),
        "spray-3" => (Category::Spray, spray(&SPRAYS[2])),
        _ => return None,
    };
    // The built-in meshes are closed by construction (checked by the tests).
    let mut shape = TouchObjectShape::from_mesh(name, mesh).expect("built-in mesh is closed");
    shape.category = Some(category);
    Some(shape)
}

impl TouchObjectShape {
    /// A shape from any closed, outward-oriented mesh (an OBJ/STL the caller loaded; holes
    /// are welded and capped first, see [`TriMesh::repaired`]), moved so
    /// that its base sits on z = 0 and its bounding-box centre on x = y = 0. No category.
    pub fn from_mesh(name: &str, mesh: TriMesh) -> Result<Self, ObjectError> {
        if mesh.triangles.is_empty() {
            return Err(ObjectError::Empty);
        }
        let n = mesh.positions.len();
        if mesh.positions.iter().any(|p| !p.is_finite())
            || mesh.triangles.iter().flatten().any(|&i| i as usize >= n)
        {
            return Err(ObjectError::Invalid);
        }
        // Real meshes often have small holes or split seams: weld and cap them (as the
        // renderer does, caps ≤ 50 % of the area) before deciding the mesh is unusable.
        let mesh = if unmatched_edges(&mesh) > 0 {
            mesh.repaired(0.5).0
        } else {
            mesh
        };
        let bad_edges = unmatched_edges(&mesh);
        if bad_edges > 0 {
            return Err(ObjectError::NotClosed { bad_edges });
        }
        let (lo, hi) = bounds(&mesh.positions);
        let shift = Vec3::new(-0.5 * (lo.x + hi.x), -0.5 * (lo.y + hi.y), -lo.z);
        let mesh = TriMesh {
            positions: mesh.positions.iter().map(|p| *p + shift).collect(),
            triangles: mesh.triangles,
        };
        let (volume, centroid) = volume_centroid(&mesh);
        if volume <= 0.0 {
            return Err(ObjectError::InsideOut { volume });
        }
        let collider = ParryMesh::with_flags(
            mesh.positions.clone(),
            mesh.triangles.clone(),
            TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES,
        )?;
        let radius = mesh
            .positions
            .iter()
            .map(|p| p.truncate().length())
            .fold(0.0f32, f32::max);
        Ok(Self {
            name: name.to_owned(),
            category: None,
            height: hi.z - lo.z,
            radius,
            volume,
            centroid: centroid.as_vec3(),
            mesh,
            collider,
        })
    }

    /// Object name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Category (paper objects only).
    pub fn category(&self) -> Option<Category> {
        self.category
    }

    /// The mesh in the object frame.
    pub fn mesh(&self) -> &TriMesh {
        &self.mesh
    }

    /// parry3d collider (object frame): `ORIENTED`, so point projections report inside/outside.
    pub fn collider(&self) -> &ParryMesh {
        &self.collider
    }

    /// Height of the top above the base (m).
    pub fn height(&self) -> f32 {
        self.height
    }

    /// Largest horizontal distance of a vertex from the object's z axis (m).
    pub fn radius(&self) -> f32 {
        self.radius
    }

    /// Enclosed volume (m³).
    pub fn volume(&self) -> f64 {
        self.volume
    }

    /// Volume centroid in the object frame.
    pub fn centroid(&self) -> Vec3 {
        self.centroid
    }

    /// Whether a touch with its palm line at height `h` (m above the base) is feasible:
    /// `MIN_PALM_HEIGHT ≤ h ≤ height − TOP_MARGIN`. Of the paper's six heights (centroid ± 1,
    /// 3, 5 cm) this keeps 3 for *cyl-2*, 2 for *box-2* and all 6 for the other objects.
    pub fn valid_height(&self, h: f64) -> bool {
        h >= MIN_PALM_HEIGHT && h <= f64::from(self.height) - TOP_MARGIN
    }
}

/// An object's pose on the table: a yaw about its own vertical axis, then a translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectPose {
    /// Position of the object's base centre (world, m).
    pub translation: Vec3,
    /// Rotation about world z (rad).
    pub yaw: f32,
}

impl Default for ObjectPose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl ObjectPose {
    /// At the world origin, unrotated.
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        yaw: 0.0,
    };

    /// On the table (z = 0) at (`x`, `y`) with `yaw`.
    pub fn new(x: f32, y: f32, yaw: f32) -> Self {
        Self {
            translation: Vec3::new(x, y, 0.0),
            yaw,
        }
    }

    /// The rotation.
    pub fn rotation(&self) -> Quat {
        Quat::from_rotation_z(self.yaw)
    }

    /// As a parry3d pose (object frame to world).
    pub fn to_parry(&self) -> Pose {
        Pose::from_parts(self.translation, self.rotation())
    }

    /// As an affine transform (object frame to world).
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_rotation_translation(self.rotation(), self.translation)
    }

    /// Object-frame point to world.
    pub fn transform_point(&self, p: Vec3) -> Vec3 {
        self.rotation() * p + self.translation
    }
}

/// An object placed in the world.
#[derive(Debug, Clone)]
pub struct TouchObject {
    /// Its geometry.
    pub shape: TouchObjectShape,
    /// Where it stands.
    pub pose: ObjectPose,
}

impl TouchObject {
    /// `shape` at `pose`.
    pub fn new(shape: TouchObjectShape, pose: ObjectPose) -> Self {
        Self { shape, pose }
    }

    /// The mesh in the world frame.
    pub fn world_mesh(&self) -> TriMesh {
        TriMesh {
            positions: self
                .shape
                .mesh
                .positions
                .iter()
                .map(|p| self.pose.transform_point(*p))
                .collect(),
            triangles: self.shape.mesh.triangles.clone(),
        }
    }

    /// Push the object: translate by (`dx`, `dy`) and turn by `dyaw` about its own axis.
    pub fn move_by(&mut self, dx: f32, dy: f32, dyaw: f32) {
        self.pose.translation += Vec3::new(dx, dy, 0.0);
        self.pose.yaw += dyaw;
    }

    /// Whether world point `p` is inside the object.
    pub fn contains(&self, p: Vec3) -> bool {
        use parry3d::query::PointQuery;
        self.shape
            .collider
            .project_point(&self.pose.to_parry(), p, false)
            .is_inside
    }

    /// The volume centroid in the world frame.
    pub fn world_centroid(&self) -> Vec3 {
        self.pose.transform_point(self.shape.centroid)
    }

    /// World-frame axis-aligned bounds (min, max) of the mesh.
    pub fn world_bounds(&self) -> (Vec3, Vec3) {
        let r = self.pose.rotation();
        let t = self.pose.translation;
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for p in &self.shape.mesh.positions {
            let w = r * *p + t;
            lo = lo.min(w);
            hi = hi.max(w);
        }
        (lo, hi)
    }
}

// ---------------------------------------------------------------------------------------
// Mesh helpers (free functions so the stand-in TriMesh stays a plain pair of fields).

fn bounds(points: &[Vec3]) -> (Vec3, Vec3) {
    points.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// Signed volume and volume centroid (sum of tetrahedra to the origin), in f64.
fn volume_centroid(mesh: &TriMesh) -> (f64, DVec3) {
    let mut vol = 0.0;
    let mut moment = DVec3::ZERO;
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
        let v = a.dot(b.cross(c)) / 6.0;
        vol += v;
        moment += (a + b + c) * (v / 4.0);
    }
    let centroid = if vol.abs() > 0.0 {
        moment / vol
    } else {
        DVec3::ZERO
    };
    (vol, centroid)
}

/// Directed edges (after welding identical positions) with no opposite partner, or shared
/// by more than one triangle in the same direction: 0 for a closed, consistently oriented mesh.
fn unmatched_edges(mesh: &TriMesh) -> usize {
    use std::collections::HashMap;
    let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
    let ids: Vec<u32> = mesh
        .positions
        .iter()
        .map(|p| {
            let key = p.to_array().map(|c| (c + 0.0).to_bits());
            let next = weld.len() as u32;
            *weld.entry(key).or_insert(next)
        })
        .collect();
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in &mesh.triangles {
        let v = t.map(|i| ids[i as usize]);
        if v[0] == v[1] || v[1] == v[2] || v[2] == v[0] {
            continue; // degenerate: contributes no surface
        }
        for k in 0..3 {
            *edges.entry((v[k], v[(k + 1) % 3])).or_default() += 1;
        }
    }
    edges
        .iter()
        // Each directed edge must be matched by as many reverse ones: closed and consistently
        // oriented. Counts above 1 (closed parts touching along a seam, like a mug's handle
        // on its body) are accepted; the inside test still holds away from the seam.
        .filter(|&(&(a, b), &n)| edges.get(&(b, a)) != Some(&n))
        .count()
}

#[cfg(test)]
mod tests;
