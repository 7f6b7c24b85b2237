//! Which triangles of a closed mesh can be seen from outside it at all. CAD exports carry
//! geometry that no camera sees: parts modelled inside others, the halves of parts that pass
//! into each other. A renderer that culls back faces still sets up and scans those triangles
//! every frame, only to lose the depth test (the Panda: 11 % of the triangles it draws).
//!
//! A point p of a front face is seen by a camera at c exactly when the segment from p to c
//! meets no other surface. For a camera outside the mesh's convex hull that is the same as
//! the ray from p towards c escaping to infinity, so "seen from some camera outside" is "some
//! ray from p in front of the face escapes". This is tested by sampling: points on each
//! triangle, directions of a spherical lattice. Sampling can miss a sliver seen only along a
//! narrow set of directions, so every triangle next to a seen one (sharing an edge) is kept
//! too; renders with and without the hidden triangles are compared in the tests. (Without
//! that ring, 0.04 % of the Panda's covered pixels changed in random views, with 7 or 22
//! points per triangle and 128 or 512 directions alike.) A point inside a part is settled
//! without trying every direction: where the winding number of the surface around it is at
//! least one (counted along a probe ray, crossings out minus crossings in), every ray from
//! it crosses the surface.

use std::collections::HashMap;
use std::thread;

use glam::{DVec3, Vec3};
use parry3d::math::Vector;
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh as RayMesh;

use super::TriMesh;

/// Default number of lattice directions on the whole sphere; each triangle tries the half in
/// front of it. On the Panda (before the ring of neighbours is added) 128 and 512 directions
/// disagree on 0.3 % of the triangles, 64 and 512 on 0.6 %.
pub const DEFAULT_DIRECTIONS: usize = 128;

/// Barycentric sample points per triangle: the centroid, one near each corner, one near each
/// edge's middle (a triangle partly inside another part is often seen only near one edge).
const SAMPLES: [[f64; 3]; 7] = [
    [1.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0],
    [0.9, 0.05, 0.05],
    [0.05, 0.9, 0.05],
    [0.05, 0.05, 0.9],
    [0.48, 0.48, 0.04],
    [0.04, 0.48, 0.48],
    [0.48, 0.04, 0.48],
];

/// Ray origins are lifted off their triangle by this fraction of the mesh's bounding-box
/// diagonal, so that a ray does not hit its own triangle or a neighbour through rounding.
const LIFT: f64 = 1e-5;

/// Two directions with no simple relation to a CAD model's axes, for the winding number.
const PROBES: [[f32; 3]; 2] = [[0.2718, 0.5772, 0.7699], [-0.6180, 0.3247, -0.4142]];

/// Crossings followed along a probe before giving up (undecided).
const MAX_CROSSINGS: usize = 64;

/// A probe restarts this fraction of the bounding-box diagonal past each crossing.
const STEP: f64 = 1e-6;

/// `n` directions spread evenly over the unit sphere (a Fibonacci lattice).
fn sphere_lattice(n: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let t = golden * i as f64;
            DVec3::new(r * t.cos(), r * t.sin(), z)
        })
        .collect()
}

impl TriMesh {
    /// Per triangle, whether it can be seen from outside the mesh (see the module's
    /// documentation): some sample point has a ray in front of the triangle, among
    /// `directions` lattice directions, that meets no triangle; or it shares an edge with
    /// such a triangle. Meant for closed meshes whose back faces are culled, and for welded
    /// ones (edges are shared by index). Degenerate triangles are reported seen (they cost
    /// nothing to keep). When the ray-casting structure cannot be built, every triangle is.
    ///
    /// Runs on all cores: about 2 s for the Panda's 105 000 triangles on two.
    pub fn seen_from_outside(&self, directions: usize) -> Vec<bool> {
        self.with_edge_neighbours(&self.seen_by_rays(directions))
    }

    /// Per triangle, whether a sampled ray in front of it escapes (before widening).
    fn seen_by_rays(&self, directions: usize) -> Vec<bool> {
        let n = self.triangles.len();
        let Some((lo, hi)) = self.bounds() else {
            return vec![true; n];
        };
        let vertices: Vec<Vector> = self
            .positions
            .iter()
            .map(|p| Vector::new(p.x, p.y, p.z))
            .collect();
        let Ok(rays) = RayMesh::new(vertices, self.triangles.clone()) else {
            return vec![true; n];
        };
        let lattice = sphere_lattice(directions.max(2));
        let diagonal = (hi - lo).as_dvec3().length();
        let lift = LIFT * diagonal;
        let reach = f32::MAX;
        let normals: Vec<Vec3> = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize]);
                (b - a).cross(c - a).normalize_or_zero()
            })
            .collect();
        let step = (STEP * diagonal) as f32;
        // Whether `o` is proven inside the solid: the winding number along `d` (crossings
        // out minus crossings in, to infinity) is at least one, so that every ray from `o`
        // crosses the surface.
        let inside_along = |o: Vec3, d: Vec3| -> bool {
            let (mut winding, mut from) = (0i32, o);
            for _ in 0..MAX_CROSSINGS {
                let ray = Ray::new(
                    Vector::new(from.x, from.y, from.z),
                    Vector::new(d.x, d.y, d.z),
                );
                let Some(hit) = rays.cast_local_ray_and_get_normal(&ray, reach, false) else {
                    return winding >= 1;
                };
                let facing = normals[hit.subshape as usize].dot(d);
                if facing == 0.0 {
                    return false; // grazing or degenerate: undecided
                }
                winding += if facing > 0.0 { 1 } else { -1 };
                from += d * (hit.time_of_impact + step);
            }
            false
        };
        let seen_one = |t: &[u32; 3]| -> bool {
            let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
            let Some(normal) = (b - a).cross(c - a).try_normalize() else {
                return true;
            };
            let front: Vec<Vec3> = lattice
                .iter()
                .filter(|d| d.dot(normal) > 0.0)
                .map(|d| d.as_vec3())
                .collect();
            SAMPLES.iter().any(|w| {
                let o = (a * w[0] + b * w[1] + c * w[2] + normal * lift).as_vec3();
                // A point inside a part (a part modelled inside another) is settled by two
                // probes instead of every direction.
                if PROBES
                    .iter()
                    .all(|&d| inside_along(o, Vec3::from(d).normalize()))
                {
                    return false;
                }
                front.iter().any(|d| {
                    let ray = Ray::new(Vector::new(o.x, o.y, o.z), Vector::new(d.x, d.y, d.z));
                    rays.cast_local_ray(&ray, reach, false).is_none()
                })
            })
        };
        // Hidden triangles cost every ray and come in runs (whole inner parts): deal them
        // out round-robin so that the threads finish together.
        let threads = thread::available_parallelism()
            .map_or(1, |c| c.get())
            .min(n.max(1));
        let mut seen = vec![false; n];
        thread::scope(|s| {
            let workers: Vec<_> = (0..threads)
                .map(|k| {
                    let seen_one = &seen_one;
                    let triangles = &self.triangles;
                    s.spawn(move || {
                        (k..n)
                            .step_by(threads)
                            .map(|i| seen_one(&triangles[i]))
                            .collect::<Vec<bool>>()
                    })
                })
                .collect();
            for (k, w) in workers.into_iter().enumerate() {
                let part = w.join().expect("a visibility worker panicked");
                for (j, v) in part.into_iter().enumerate() {
                    seen[k + j * threads] = v;
                }
            }
        });
        seen
    }

    /// `marked` widened by one ring: every triangle sharing an edge with a marked one.
    fn with_edge_neighbours(&self, marked: &[bool]) -> Vec<bool> {
        let key = |a: u32, b: u32| (a.min(b), a.max(b));
        let mut by_edge: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
        for (i, t) in self.triangles.iter().enumerate() {
            for k in 0..3 {
                by_edge
                    .entry(key(t[k], t[(k + 1) % 3]))
                    .or_default()
                    .push(i);
            }
        }
        let mut out = marked.to_vec();
        for (i, t) in self.triangles.iter().enumerate() {
            if marked[i] {
                for k in 0..3 {
                    for &j in &by_edge[&key(t[k], t[(k + 1) % 3])] {
                        out[j] = true;
                    }
                }
            }
        }
        out
    }

    /// The mesh with only the triangles marked in `keep`, and only the vertices they use (in
    /// their first-use order).
    pub fn with_triangles(&self, keep: &[bool]) -> Self {
        let kept = self.triangles.iter().zip(keep).filter(|(_, k)| **k);
        TriMesh::compacted(&self.positions, kept.map(|(t, _)| *t))
    }
}

#[cfg(test)]
mod tests {
    use glam::Affine3A;

    use super::*;
    use crate::model::{box_mesh, sphere_mesh};

    fn moved(m: TriMesh, by: Vec3) -> TriMesh {
        m.transformed(&Affine3A::from_translation(by))
    }

    #[test]
    fn the_lattice_covers_the_sphere_evenly() {
        let l = sphere_lattice(128);
        assert!(l.iter().all(|d| (d.length() - 1.0).abs() < 1e-12));
        // Every direction has a lattice point within 15°.
        for d in sphere_lattice(1000) {
            let best = l.iter().map(|p| p.dot(d)).fold(-1.0, f64::max);
            assert!(best > 15f64.to_radians().cos(), "{d:?}: {best}");
        }
    }

    #[test]
    fn every_triangle_of_a_convex_mesh_is_seen() {
        let s = sphere_mesh(0.1, 12);
        assert!(s.seen_from_outside(DEFAULT_DIRECTIONS).iter().all(|&v| v));
    }

    #[test]
    fn a_part_modelled_inside_another_is_hidden() {
        let mut m = box_mesh(Vec3::splat(0.2));
        let inner = moved(box_mesh(Vec3::splat(0.05)), Vec3::new(0.02, 0.0, 0.0));
        m.append(&inner);
        let seen = m.seen_from_outside(DEFAULT_DIRECTIONS);
        let outer = box_mesh(Vec3::splat(0.2)).triangle_count();
        assert!(seen[..outer].iter().all(|&v| v), "the outer box is seen");
        assert!(seen[outer..].iter().all(|&v| !v), "the inner box is not");
        let kept = m.with_triangles(&seen);
        assert_eq!(kept.triangle_count(), outer);
        assert_eq!(kept.positions.len(), 8, "the inner box's vertices go too");
        assert_eq!(kept.bounds(), box_mesh(Vec3::splat(0.2)).bounds());
    }

    #[test]
    fn the_walls_of_a_channel_are_seen_and_overlaps_are_not() {
        // A U of three overlapping boxes: a base and two walls standing on it, each wall's
        // foot inside the base (no faces coplanar). The channel between the walls is open
        // to the sky.
        let base = box_mesh(Vec3::new(0.3, 0.1, 0.04));
        let wall = box_mesh(Vec3::new(0.04, 0.08, 0.2));
        let left = moved(wall.clone(), Vec3::new(-0.12, 0.0, 0.09));
        let right = moved(wall, Vec3::new(0.12, 0.0, 0.09));
        let mut m = base.clone();
        m.append(&left);
        m.append(&right);
        let by_rays = m.seen_by_rays(DEFAULT_DIRECTIONS);
        let seen = m.seen_from_outside(DEFAULT_DIRECTIONS);
        let per_box = base.triangle_count();
        for (i, t) in m.triangles.iter().enumerate() {
            let [a, b, c] = t.map(|k| m.positions[k as usize]);
            let centre = (a + b + c) / 3.0;
            let normal = (b - a).cross(c - a).normalize();
            if i >= per_box && normal.z < -0.9 {
                // A wall's underside (z = -0.01) lies inside the base (-0.02..0.02): no ray
                // escapes. It is kept all the same, next to the wall's sides, which are seen.
                assert!(!by_rays[i], "triangle {i}: a wall's foot, inside the base");
                assert!(seen[i], "triangle {i}: next to a seen one");
            }
            let facing_channel = i >= per_box && centre.x.abs() < 0.11 && normal.x.abs() > 0.9;
            if facing_channel {
                assert!(
                    seen[i],
                    "triangle {i}: a wall's inner face, seen from above"
                );
            }
        }
    }
}
