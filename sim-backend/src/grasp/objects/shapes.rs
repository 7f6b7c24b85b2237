//! Meshes of paper D's seven objects (Fig. 3: three bottles, four mugs), built from
//! horizontal rings with the touch library's `loft`.
//!
//! The paper gives no dimensions; these are household objects of the kinds shown, sized from
//! typical products. Bottles are closed solids (the cap is part of the body). A mug is an
//! open cup: the loft runs up the outer wall, across the rim, down the inner wall and closes
//! with the inner floor, so the surface is one closed, outward-oriented sheet around the
//! ceramic (the cavity is outside the solid, as it is for the real mug). The handle is a
//! second closed component, a tube whose ends are buried in the wall: the `ORIENTED` parry3d
//! collider's inside test stays right everywhere except inside the wall where the two
//! overlap, which no tactile cell can reach.

use glam::{Vec2, Vec3};

use crate::touch::objects::build::{circle, loft};
use glance::model::TriMesh;

/// Segments around the axis: radius error < 0.1 mm at 5 cm, and few enough triangles for
/// fast distance queries.
const AROUND: usize = 48;

/// A ring of the profile: height and the two half axes of its elliptic section (m).
#[derive(Debug, Clone, Copy)]
pub(super) struct Ring {
    pub z: f32,
    pub rx: f32,
    pub ry: f32,
}

const fn round(z: f32, r: f32) -> Ring {
    Ring { z, rx: r, ry: r }
}

const fn oval(z: f32, rx: f32, ry: f32) -> Ring {
    Ring { z, rx, ry }
}

/// Loft through elliptic rings (all on the same rays, so steps never fold over).
pub(super) fn revolve(profile: &[Ring]) -> TriMesh {
    let unit = circle(1.0, AROUND);
    let rings: Vec<(f32, Vec<Vec2>)> = profile
        .iter()
        .map(|r| {
            let ring = unit.iter().map(|p| Vec2::new(p.x * r.rx, p.y * r.ry));
            (r.z, ring.collect())
        })
        .collect();
    loft(&rings)
}

/// A detergent bottle: oval 10 × 6.8 cm body, 27 cm tall with its screw cap.
pub(super) const DETERGENT: [Ring; 9] = [
    oval(0.0, 0.046, 0.031),
    oval(0.006, 0.050, 0.034),
    oval(0.200, 0.050, 0.034),
    oval(0.220, 0.035, 0.026),
    round(0.235, 0.017),
    round(0.240, 0.017),
    round(0.240, 0.019), // cap overhang
    round(0.268, 0.019),
    round(0.270, 0.017),
];

/// A 0.5 l water bottle: Ø 6.6 cm, 23 cm.
pub(super) const WATER: [Ring; 9] = [
    round(0.0, 0.030),
    round(0.005, 0.033),
    round(0.165, 0.033),
    round(0.195, 0.022),
    round(0.210, 0.0135),
    round(0.212, 0.0135),
    round(0.212, 0.016),
    round(0.228, 0.016),
    round(0.230, 0.014),
];

/// A tall wine-like bottle: Ø 7.6 cm, 30 cm, long neck.
pub(super) const WINE: [Ring; 7] = [
    round(0.0, 0.035),
    round(0.005, 0.038),
    round(0.195, 0.038),
    round(0.225, 0.022),
    round(0.245, 0.015),
    round(0.295, 0.015),
    round(0.300, 0.013),
];

/// Mug dimensions (m).
#[derive(Debug, Clone, Copy)]
pub(super) struct MugDims {
    /// Outer radius.
    pub radius: f32,
    /// Height (rim).
    pub height: f32,
    /// Wall thickness.
    pub wall: f32,
    /// Floor thickness.
    pub floor: f32,
    /// How far the handle juts out from the wall.
    pub handle_reach: f32,
    /// Vertical span of the handle's ends.
    pub handle_span: f32,
}

/// Four mugs: classic, tall, wide and low, small.
pub(super) const MUGS: [MugDims; 4] = [
    MugDims {
        radius: 0.041,
        height: 0.095,
        wall: 0.005,
        floor: 0.008,
        handle_reach: 0.028,
        handle_span: 0.060,
    },
    MugDims {
        radius: 0.036,
        height: 0.110,
        wall: 0.005,
        floor: 0.008,
        handle_reach: 0.026,
        handle_span: 0.070,
    },
    MugDims {
        radius: 0.046,
        height: 0.080,
        wall: 0.006,
        floor: 0.008,
        handle_reach: 0.028,
        handle_span: 0.050,
    },
    MugDims {
        radius: 0.033,
        height: 0.075,
        wall: 0.004,
        floor: 0.007,
        handle_reach: 0.024,
        handle_span: 0.045,
    },
];

impl MugDims {
    /// Centreline of the handle (a half ellipse in the x–z plane, from the wall out to
    /// `handle_reach` and back), `n + 1` points.
    pub fn handle_path(&self, n: usize) -> Vec<Vec3> {
        let x0 = self.radius - 0.5 * self.wall; // ends buried mid-wall
        let w = self.handle_reach + 0.5 * self.wall;
        let zm = 0.55 * self.height;
        (0..=n)
            .map(|i| {
                let s = std::f32::consts::PI * i as f32 / n as f32;
                Vec3::new(x0 + w * s.sin(), 0.0, zm + 0.5 * self.handle_span * s.cos())
            })
            .collect()
    }
}

/// Handle tube half thickness in the path plane and half width across it (m).
const HANDLE_HALF: (f32, f32) = (0.0045, 0.007);

/// The open cup (outer wall, rim, inner wall, floor) plus the handle tube.
pub(super) fn mug(d: &MugDims) -> TriMesh {
    let inner = d.radius - d.wall;
    let mut mesh = revolve(&[
        round(0.0, d.radius - 0.003), // rounded foot
        round(0.003, d.radius),
        round(d.height, d.radius),
        round(d.height, inner),
        round(d.floor, inner),
    ]);
    mesh.append(&tube(&d.handle_path(24), HANDLE_HALF.0, HANDLE_HALF.1, 12));
    mesh
}

/// Closed tube with an elliptic section (`a` in the path plane, `b` along y) along a path in
/// the x–z plane, capped with fans; outward-oriented.
fn tube(path: &[Vec3], a: f32, b: f32, around: usize) -> TriMesh {
    let n = path.len();
    let mut positions = Vec::with_capacity(n * around + 2);
    for i in 0..n {
        let prev = path[i.saturating_sub(1)];
        let next = path[(i + 1).min(n - 1)];
        let t = (next - prev).normalize();
        let normal = t.cross(Vec3::Y).normalize();
        for k in 0..around {
            let phi = std::f32::consts::TAU * k as f32 / around as f32;
            positions.push(path[i] + normal * (a * phi.cos()) + Vec3::Y * (b * phi.sin()));
        }
    }
    let first = positions.len() as u32;
    positions.push(path[0]);
    positions.push(path[n - 1]);
    let last = first + 1;
    let m = around as u32;
    let mut triangles = Vec::new();
    for k in 0..m {
        let k1 = (k + 1) % m;
        triangles.push([first, k1, k]);
        let base = (n as u32 - 1) * m;
        triangles.push([last, base + k, base + k1]);
        for i in 0..n as u32 - 1 {
            let (lo, hi) = (i * m, (i + 1) * m);
            triangles.push([lo + k, lo + k1, hi + k1]);
            triangles.push([lo + k, hi + k1, hi + k]);
        }
    }
    let mut mesh = TriMesh {
        positions,
        triangles,
    };
    if signed_volume(&mesh) < 0.0 {
        for t in &mut mesh.triangles {
            t.swap(1, 2);
        }
    }
    mesh
}

/// Signed enclosed volume (m³; negative when the triangles face inward).
pub(super) fn signed_volume(mesh: &TriMesh) -> f64 {
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| mesh.positions[i as usize].as_dvec3());
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}
