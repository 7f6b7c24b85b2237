//! Paper D's objects (Sec. IV-A, Fig. 3: three bottles and four mugs) with what the dataset
//! needs to know about them: class, size, convexity, mass and centre of mass (with a liquid
//! fill for bottles), surface friction, and the regions the task constraints look at.
//!
//! | name | class | size (cm) | mass | μ, β | stands for |
//! |---|---|---|---|---|---|
//! | detergent | bottle | 10 × 6.8 × 27 | 0.08 kg + 70 % liquid | 0.7, 0.0010 | HDPE detergent bottle |
//! | water | bottle | Ø 6.6 × 23 | 0.02 kg + 80 % | 0.8, 0.0012 | 0.5 l PET bottle |
//! | wine | bottle | Ø 7.6 × 30 | 0.45 kg + 75 % | 0.5, 0.0008 | glass bottle |
//! | mug-1 … mug-4 | mug | Ø 8.2 × 9.5, Ø 7.2 × 11, Ø 9.2 × 8, Ø 6.6 × 7.5 (+ handle) | ceramic, 2300 kg/m³ | 0.7, 0.0010 | glazed mugs |
//!
//! μ is for the hand's rubber pad skins on each material (rubber on plastic 0.7–0.8, on
//! glass and glaze 0.5–0.7); β gives a torsional limit of ≈ 0.03 N·m at 20 N.
//!
//! Derived quantities:
//! - `size`: the extents of the object-frame bounding box (x, y, z), handle included;
//! - `cvox` (paper D, Tab. I, O₃): enclosed volume / convex-hull volume (parry3d's hull). A
//!   bottle is ≈ 0.9–1; an open mug, whose cavity and handle gap lie inside its hull, ≈ 0.3;
//! - mass and centre of mass: the container (solid-mesh centroid for a bottle, the ceramic's
//!   centroid for a mug) plus, for bottles, a liquid that settles at the bottom of the body
//!   along whatever gravity direction the object has ([`GraspObject::load`]); mugs are
//!   handled empty (a 90° pour empties a mug, and dishes are washed empty);
//! - `opening`: sample points of the top disc (bottle) or of the rim and the hole (mug);
//!   `rim` (mugs): the rim ring; `handle` (mugs): the handle tube; `outer_surface`: surface
//!   samples within 3 mm of the convex hull, the part a second hand can reach (hand-over).
//!
//! The body axis of a mug is off the frame origin (the bounding box, handle included, is
//! centred), so every region is stored in the object frame of the collider.

use glam::{DVec2, DVec3, Vec3};
use parry3d::query::PointQuery;
use parry3d::shape::ConvexPolyhedron;
use rand::rngs::SmallRng;
use rand::{Rng, SeedableRng};

use crate::touch::objects::{ObjectError, TouchObjectShape};
use glance::model::TriMesh;

mod shapes;

use shapes::{DETERGENT, MUGS, MugDims, WATER, WINE, mug, revolve, signed_volume};

/// Names of the seven built-in objects, bottles first.
pub const GRASP_OBJECTS: [&str; 7] = [
    "detergent",
    "water",
    "wine",
    "mug-1",
    "mug-2",
    "mug-3",
    "mug-4",
];

/// Object class (paper D, Tab. I, O₁ `obcl`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectClass {
    /// Bottles: pouring from the top opening, no dish-washing.
    Bottle,
    /// Mugs: a handle and a rim; the only class that affords dish-washing.
    Mug,
}

impl ObjectClass {
    /// The `obcl` feature value: 0 bottle, 1 mug.
    pub fn code(self) -> f64 {
        match self {
            Self::Bottle => 0.0,
            Self::Mug => 1.0,
        }
    }

    /// The class of an `obcl` value (0 or 1), `None` otherwise.
    pub fn from_code(v: f64) -> Option<Self> {
        if v == 0.0 {
            Some(Self::Bottle)
        } else if v == 1.0 {
            Some(Self::Mug)
        } else {
            None
        }
    }
}

/// Surface friction in paper B's model: `f_slip = μ f_n`, `τ_slip = β f_n^{4/3}` (paper B,
/// Eqs. 2–3), between the object and the hand's rubber-covered tactile pads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Static friction coefficient μ.
    pub mu: f64,
    /// Torsional coefficient β (N^{-1/3} m).
    pub beta: f64,
}

/// How to turn a user's mesh into a grasp object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshSpec {
    /// Class.
    pub class: ObjectClass,
    /// Mass of the empty object (kg); its centre of mass is the mesh's volume centroid.
    pub mass: f64,
    /// Fraction of the enclosed volume filled with water (bottles only; 0 for none).
    pub fill: f64,
    /// Surface friction.
    pub friction: Friction,
}

/// Why a grasp object cannot be built.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GraspObjectError {
    /// The mesh is not a usable closed solid.
    #[error("object {name}: {source}")]
    Mesh {
        /// Object name.
        name: String,
        /// What is wrong with the mesh.
        source: ObjectError,
    },
    /// A mass, fill or friction value is out of range.
    #[error("object {name}: {what} must be {range}, got {value}")]
    Parameter {
        /// Object name.
        name: String,
        /// Which parameter.
        what: &'static str,
        /// Allowed range.
        range: &'static str,
        /// Given value.
        value: f64,
    },
    /// The convex hull could not be computed (degenerate mesh).
    #[error("object {name}: convex hull failed")]
    Hull {
        /// Object name.
        name: String,
    },
}

/// The liquid in a bottle: interior sample points, of which the lowest `fill` fraction
/// along gravity is wet.
#[derive(Debug, Clone)]
struct Liquid {
    points: Vec<DVec3>,
    mass: f64,
    fill: f64,
}

/// An object ready for grasping: geometry, physics and task regions, in its own frame (base
/// on z = 0, bounding box centred on x = y = 0).
#[derive(Debug, Clone)]
pub struct GraspObject {
    shape: TouchObjectShape,
    class: ObjectClass,
    size: DVec3,
    cvox: f64,
    container_mass: f64,
    container_com: DVec3,
    liquid: Option<Liquid>,
    friction: Friction,
    axis: DVec2,
    body_radius: f64,
    opening: Vec<DVec3>,
    rim: Vec<DVec3>,
    handle: Vec<DVec3>,
    outer_surface: Vec<DVec3>,
}

/// Density of water (kg/m³).
const WATER_DENSITY: f64 = 1000.0;
/// Density of glazed ceramic (kg/m³).
const CERAMIC_DENSITY: f64 = 2300.0;
/// Spacing (m) of the interior grid the liquid is sampled on: 1–3 thousand points per bottle.
const LIQUID_GRID: f32 = 0.006;

/// One of the seven built-in objects by name (see the module table); `None` otherwise.
pub fn grasp_object(name: &str) -> Option<GraspObject> {
    let bottle = |profile: &[shapes::Ring], mass, fill, mu, beta| {
        let spec = MeshSpec {
            class: ObjectClass::Bottle,
            mass,
            fill,
            friction: Friction { mu, beta },
        };
        GraspObject::from_mesh(name, revolve(profile), spec)
    };
    let built = match name {
        "detergent" => bottle(&DETERGENT, 0.08, 0.7, 0.7, 0.0010),
        "water" => bottle(&WATER, 0.02, 0.8, 0.8, 0.0012),
        "wine" => bottle(&WINE, 0.45, 0.75, 0.5, 0.0008),
        _ => {
            let i = GRASP_OBJECTS[3..].iter().position(|n| *n == name)?;
            mug_object(name, &MUGS[i])
        }
    };
    // The built-in meshes are closed by construction (checked by the tests).
    Some(built.expect("built-in grasp object is valid"))
}

/// All seven built-in objects, in [`GRASP_OBJECTS`] order.
pub fn grasp_objects() -> Vec<GraspObject> {
    GRASP_OBJECTS
        .iter()
        .filter_map(|n| grasp_object(n))
        .collect()
}

fn mug_object(name: &str, d: &MugDims) -> Result<GraspObject, GraspObjectError> {
    let mesh = mug(d);
    let material = signed_volume(&mesh);
    let spec = MeshSpec {
        class: ObjectClass::Mug,
        mass: material * CERAMIC_DENSITY,
        fill: 0.0,
        friction: Friction {
            mu: 0.7,
            beta: 0.0010,
        },
    };
    // Where the body axis lands once `from_mesh` centres the bounding box.
    let (lo, hi) = mesh.bounds().unwrap_or_default();
    let axis = -0.5 * (lo + hi).truncate().as_dvec2();
    let mut o = GraspObject::from_mesh(name, mesh, spec)?;
    let (r, h, inner) = (
        f64::from(d.radius),
        f64::from(d.height),
        f64::from(d.radius - d.wall),
    );
    let at = |rho: f64, phi: f64, z: f64| {
        DVec3::new(axis.x + rho * phi.cos(), axis.y + rho * phi.sin(), z)
    };
    let ring = |rho: f64, n: usize| -> Vec<DVec3> {
        (0..n)
            .map(|k| at(rho, std::f64::consts::TAU * k as f64 / n as f64, h))
            .collect()
    };
    o.axis = axis;
    o.body_radius = r;
    o.rim = ring(0.5 * (r + inner), 32);
    o.opening = o.rim.clone();
    for rho in [0.0, 0.33 * inner, 0.66 * inner] {
        o.opening.extend(ring(rho, if rho == 0.0 { 1 } else { 12 }));
    }
    o.handle = d
        .handle_path(12)
        .iter()
        .map(|p| p.as_dvec3() + axis.extend(0.0))
        .filter(|p| (p.truncate() - axis).length() > r) // the part outside the wall
        .collect();
    Ok(o)
}

impl GraspObject {
    /// A grasp object from any closed mesh (an OBJ/STL loaded with `glance::model::load_mesh`;
    /// repaired and re-centred by [`TouchObjectShape::from_mesh`]). The opening is taken as
    /// the top 1 cm of the mesh's vertices, the rim likewise for mugs; a file mesh has no
    /// known handle, so hand-over on it relies on the free surface alone.
    pub fn from_mesh(name: &str, mesh: TriMesh, spec: MeshSpec) -> Result<Self, GraspObjectError> {
        let param = |what, range, value: f64, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(GraspObjectError::Parameter {
                    name: name.to_owned(),
                    what,
                    range,
                    value,
                })
            }
        };
        param(
            "mass",
            "> 0 kg",
            spec.mass,
            spec.mass > 0.0 && spec.mass.is_finite(),
        )?;
        param(
            "fill",
            "in [0, 1]",
            spec.fill,
            (0.0..=1.0).contains(&spec.fill),
        )?;
        let f = spec.friction;
        param("mu", "> 0", f.mu, f.mu > 0.0 && f.mu.is_finite())?;
        param("beta", "> 0", f.beta, f.beta > 0.0 && f.beta.is_finite())?;
        let shape =
            TouchObjectShape::from_mesh(name, mesh).map_err(|source| GraspObjectError::Mesh {
                name: name.to_owned(),
                source,
            })?;
        let hull_err = || GraspObjectError::Hull {
            name: name.to_owned(),
        };
        let (hull_points, hull_tris) =
            parry3d::transformation::try_convex_hull(&shape.mesh().positions)
                .map_err(|_| hull_err())?;
        let hull_mesh = TriMesh {
            positions: hull_points.clone(),
            triangles: hull_tris.clone(),
        };
        let hull_volume = signed_volume(&hull_mesh).abs();
        if hull_volume <= 0.0 {
            return Err(hull_err());
        }
        let hull =
            ConvexPolyhedron::from_convex_mesh(hull_points, &hull_tris).ok_or_else(hull_err)?;
        let (lo, hi) = shape.mesh().bounds().unwrap_or_default();
        let size = (hi - lo).as_dvec3();
        let height = size.z;
        let liquid = (spec.class == ObjectClass::Bottle && spec.fill > 0.0).then(|| Liquid {
            points: interior_points(&shape),
            mass: spec.fill * shape.volume() * WATER_DENSITY,
            fill: spec.fill,
        });
        let top: Vec<DVec3> = shape
            .mesh()
            .positions
            .iter()
            .map(|p| p.as_dvec3())
            .filter(|p| p.z >= height - 0.01)
            .collect();
        let outer_surface = surface_samples(shape.mesh(), 600)
            .into_iter()
            .filter(|p| {
                let proj = hull.project_local_point(p.as_vec3(), false);
                (proj.point - p.as_vec3()).length() < 0.003 && p.z > 0.002
            })
            .collect();
        Ok(Self {
            class: spec.class,
            size,
            cvox: (shape.volume() / hull_volume).min(1.0),
            container_mass: spec.mass,
            container_com: shape.centroid().as_dvec3(),
            liquid,
            friction: spec.friction,
            axis: DVec2::ZERO,
            body_radius: 0.5 * size.x.min(size.y),
            rim: if spec.class == ObjectClass::Mug {
                top.clone()
            } else {
                Vec::new()
            },
            opening: top,
            handle: Vec::new(),
            outer_surface,
            shape,
        })
    }

    /// Name.
    pub fn name(&self) -> &str {
        self.shape.name()
    }

    /// Geometry and collider (the tactile hand grasps this).
    pub fn shape(&self) -> &TouchObjectShape {
        &self.shape
    }

    /// Class.
    pub fn class(&self) -> ObjectClass {
        self.class
    }

    /// Bounding-box extents (x, y, z) in m (paper D, Tab. I, O₂ `size`).
    pub fn size(&self) -> DVec3 {
        self.size
    }

    /// Enclosed volume / convex-hull volume (paper D, Tab. I, O₃ `cvox`).
    pub fn cvox(&self) -> f64 {
        self.cvox
    }

    /// Centre of the bounding box in the object frame: the origin of `npos` and `rad`.
    pub fn centre(&self) -> DVec3 {
        DVec3::new(0.0, 0.0, 0.5 * self.size.z)
    }

    /// Horizontal position of the body's axis (differs from the origin for mugs).
    pub fn axis(&self) -> DVec2 {
        self.axis
    }

    /// Radius of the body (m): a mug's outer wall, half the smaller width of other objects.
    pub fn body_radius(&self) -> f64 {
        self.body_radius
    }

    /// Surface friction with the pads.
    pub fn friction(&self) -> Friction {
        self.friction
    }

    /// Total mass (kg), liquid included.
    pub fn mass(&self) -> f64 {
        self.container_mass + self.liquid.as_ref().map_or(0.0, |l| l.mass)
    }

    /// Mass (kg) and centre of mass (object frame) when gravity points along `down` (object
    /// frame, any length): the liquid fills the lowest `fill` fraction of the interior along
    /// `down` (paper D, Fig. 1: pouring rotates a bottle that contains liquid).
    pub fn load(&self, down: DVec3) -> (f64, DVec3) {
        let Some(l) = &self.liquid else {
            return (self.container_mass, self.container_com);
        };
        let n = l.points.len();
        let wet = ((l.fill * n as f64).round() as usize).clamp(1, n.max(1));
        let com_liquid = if n == 0 {
            self.container_com
        } else {
            let mut depth: Vec<(f64, usize)> = l
                .points
                .iter()
                .enumerate()
                .map(|(i, p)| (-p.dot(down), i))
                .collect();
            if wet < n {
                depth.select_nth_unstable_by(wet - 1, |a, b| a.0.total_cmp(&b.0));
            }
            depth[..wet]
                .iter()
                .map(|&(_, i)| l.points[i])
                .sum::<DVec3>()
                / wet as f64
        };
        let m = self.container_mass + l.mass;
        (
            m,
            (self.container_com * self.container_mass + com_liquid * l.mass) / m,
        )
    }

    /// Sample points of the opening: a bottle's top disc, a mug's rim and hole.
    pub fn opening(&self) -> &[DVec3] {
        &self.opening
    }

    /// Sample points of a mug's rim (empty for bottles).
    pub fn rim(&self) -> &[DVec3] {
        &self.rim
    }

    /// Sample points along a mug's handle, outside the wall (empty when unknown).
    pub fn handle(&self) -> &[DVec3] {
        &self.handle
    }

    /// Surface samples a second hand could reach (within 3 mm of the convex hull, off the
    /// table).
    pub fn outer_surface(&self) -> &[DVec3] {
        &self.outer_surface
    }
}

/// Points of a regular grid inside the solid.
fn interior_points(shape: &TouchObjectShape) -> Vec<DVec3> {
    let (lo, hi) = shape.mesh().bounds().unwrap_or_default();
    let n = ((hi - lo) / LIQUID_GRID).ceil().as_uvec3();
    let mut out = Vec::new();
    for i in 0..n.x {
        for j in 0..n.y {
            for k in 0..n.z {
                let p = lo + (Vec3::new(i as f32, j as f32, k as f32) + 0.5) * LIQUID_GRID;
                if shape.collider().project_local_point(p, false).is_inside {
                    out.push(p.as_dvec3());
                }
            }
        }
    }
    out
}

/// `n` area-weighted surface samples (a fixed seed: the samples are part of the object).
fn surface_samples(mesh: &TriMesh, n: usize) -> Vec<DVec3> {
    let tri = |t: &[u32; 3]| t.map(|i| mesh.positions[i as usize].as_dvec3());
    let areas: Vec<f64> = mesh
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = tri(t);
            0.5 * (b - a).cross(c - a).length()
        })
        .collect();
    let total: f64 = areas.iter().sum();
    let mut cumulative = Vec::with_capacity(areas.len());
    let mut acc = 0.0;
    for a in &areas {
        acc += a;
        cumulative.push(acc);
    }
    let mut rng = SmallRng::seed_from_u64(0x5eed);
    (0..n)
        .filter_map(|_| {
            let x = rng.random::<f64>() * total;
            let i = cumulative
                .partition_point(|&c| c < x)
                .min(areas.len().checked_sub(1)?);
            let [a, b, c] = tri(&mesh.triangles[i]);
            let (mut u, mut v) = (rng.random::<f64>(), rng.random::<f64>());
            if u + v > 1.0 {
                (u, v) = (1.0 - u, 1.0 - v);
            }
            Some(a + (b - a) * u + (c - a) * v)
        })
        .collect()
}
