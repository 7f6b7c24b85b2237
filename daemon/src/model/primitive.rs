//! URDF primitives tessellated into closed, outward-oriented triangle meshes.

use std::f32::consts::{PI, TAU};

use glam::Vec3;

use super::TriMesh;

/// A box of full extents `size`, centred at the origin.
pub fn box_mesh(size: Vec3) -> TriMesh {
    let h = size * 0.5;
    let positions = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { -h.z } else { h.z },
            )
        })
        .collect();
    // Two triangles per face, counter-clockwise from outside.
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3], // -z
        [4, 5, 6],
        [5, 7, 6], // +z
        [0, 1, 4],
        [1, 5, 4], // -y
        [2, 6, 3],
        [3, 6, 7], // +y
        [0, 4, 2],
        [2, 4, 6], // -x
        [1, 3, 5],
        [3, 7, 5], // +x
    ];
    TriMesh {
        positions,
        triangles,
    }
}

/// A cylinder along z, centred at the origin, with `segments` sides.
pub fn cylinder_mesh(radius: f32, length: f32, segments: u32) -> TriMesh {
    let n = segments.max(3);
    let h = length * 0.5;
    let mut positions = vec![Vec3::new(0.0, 0.0, -h), Vec3::new(0.0, 0.0, h)];
    for i in 0..n {
        let a = TAU * i as f32 / n as f32;
        let (s, c) = a.sin_cos();
        positions.push(Vec3::new(radius * c, radius * s, -h));
        positions.push(Vec3::new(radius * c, radius * s, h));
    }
    let mut triangles = Vec::new();
    for i in 0..n {
        let j = (i + 1) % n;
        let (b0, t0, b1, t1) = (2 + 2 * i, 3 + 2 * i, 2 + 2 * j, 3 + 2 * j);
        triangles.push([b0, b1, t0]);
        triangles.push([t0, b1, t1]);
        triangles.push([0, b1, b0]);
        triangles.push([1, t0, t1]);
    }
    TriMesh {
        positions,
        triangles,
    }
}

/// A UV sphere centred at the origin with `rings` latitude bands and `2·rings` longitudes.
pub fn sphere_mesh(radius: f32, rings: u32) -> TriMesh {
    let rings = rings.max(2);
    let sectors = 2 * rings;
    let mut positions = vec![Vec3::new(0.0, 0.0, radius), Vec3::new(0.0, 0.0, -radius)];
    for r in 1..rings {
        let theta = PI * r as f32 / rings as f32;
        for s in 0..sectors {
            let phi = TAU * s as f32 / sectors as f32;
            positions.push(
                radius
                    * Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    ),
            );
        }
    }
    let idx = |r: u32, s: u32| 2 + (r - 1) * sectors + (s % sectors);
    let mut triangles = Vec::new();
    for s in 0..sectors {
        triangles.push([0, idx(1, s), idx(1, s + 1)]);
        triangles.push([1, idx(rings - 1, s + 1), idx(rings - 1, s)]);
    }
    for r in 1..rings - 1 {
        for s in 0..sectors {
            let (a, b, c, d) = (idx(r, s), idx(r, s + 1), idx(r + 1, s), idx(r + 1, s + 1));
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

/// A capsule along z: a cylinder of `length` with hemispherical caps (the surfaces are joined
/// as one closed hull: the sphere's rings are split at the equator and moved apart).
pub fn capsule_mesh(radius: f32, length: f32, rings: u32) -> TriMesh {
    let mut m = sphere_mesh(radius, rings.max(2) * 2);
    for p in &mut m.positions {
        // Points exactly on the equator belong to the lower cap.
        p.z += if p.z > 1e-7 * radius {
            0.5 * length
        } else {
            -0.5 * length
        };
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_have_the_analytic_area_and_volume() {
        let b = box_mesh(Vec3::new(0.1, 0.2, 0.3));
        assert!(
            (b.volume() - 0.006).abs() < 1e-9
                && (b.area() - 2.0 * (0.02 + 0.03 + 0.06)).abs() < 1e-7
        );
        let c = cylinder_mesh(0.05, 0.2, 256);
        let v = std::f64::consts::PI * 0.05f64.powi(2) * 0.2;
        assert!((c.volume() - v).abs() / v < 1e-3, "{}", c.volume());
        let s = sphere_mesh(0.1, 64);
        let v = 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
        assert!((s.volume() - v).abs() / v < 2e-3, "{}", s.volume());
        let cap = capsule_mesh(0.05, 0.2, 32);
        let v = std::f64::consts::PI * 0.0025 * 0.2
            + 4.0 / 3.0 * std::f64::consts::PI * 0.05f64.powi(3);
        assert!(
            (cap.volume() - v).abs() / v < 5e-3,
            "{} vs {v}",
            cap.volume()
        );
    }

    #[test]
    fn closed_and_oriented_detects_holes_and_flipped_triangles() {
        for m in [
            box_mesh(Vec3::ONE),
            cylinder_mesh(0.1, 0.2, 16),
            sphere_mesh(0.1, 8),
            capsule_mesh(0.05, 0.1, 4),
        ] {
            assert!(m.is_closed_and_oriented());
        }
        let mut flipped = box_mesh(Vec3::ONE);
        flipped.triangles[3].swap(1, 2);
        assert!(!flipped.is_closed_and_oriented());
        let mut holed = box_mesh(Vec3::ONE);
        holed.triangles.pop();
        assert!(!holed.is_closed_and_oriented());
    }
}
