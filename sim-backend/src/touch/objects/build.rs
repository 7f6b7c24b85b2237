//! Mesh construction for the paper objects: lofts through star-shaped cross-sections.

use glam::{Vec2, Vec3};

use super::TriMesh;

/// Closed mesh through horizontal rings (`z`, CCW points seen from +z, all of equal length,
/// each star-shaped about the z axis), capped with fans at both ends. Consecutive rings may
/// share a z: that gives a flat step (an overhang or a shoulder).
pub(crate) fn loft(rings: &[(f32, Vec<Vec2>)]) -> TriMesh {
    let n = rings.first().map_or(0, |r| r.1.len());
    let mut positions: Vec<Vec3> = Vec::with_capacity(rings.len() * n + 2);
    for (z, ring) in rings {
        debug_assert_eq!(ring.len(), n);
        positions.extend(ring.iter().map(|p| p.extend(*z)));
    }
    let (Some(first), Some(last)) = (rings.first(), rings.last()) else {
        return TriMesh::default();
    };
    let bottom = positions.len() as u32;
    positions.push(Vec3::new(0.0, 0.0, first.0));
    positions.push(Vec3::new(0.0, 0.0, last.0));
    let top = bottom + 1;
    let n32 = n as u32;
    let mut triangles = Vec::with_capacity(2 * n * rings.len());
    for k in 0..n32 {
        let k1 = (k + 1) % n32;
        triangles.push([bottom, k1, k]);
        let base = (rings.len() as u32 - 1) * n32;
        triangles.push([top, base + k, base + k1]);
        for i in 0..rings.len() as u32 - 1 {
            let (lo, hi) = (i * n32, (i + 1) * n32);
            triangles.push([lo + k, lo + k1, hi + k1]);
            triangles.push([lo + k, hi + k1, hi + k]);
        }
    }
    TriMesh {
        positions,
        triangles,
    }
}

pub(crate) fn circle(r: f32, n: usize) -> Vec<Vec2> {
    (0..n)
        .map(|k| Vec2::from_angle(std::f32::consts::TAU * k as f32 / n as f32) * r)
        .collect()
}

/// Cylinder of radius `r`, height `h` (64 facets: radius error < 0.05 mm at 4.5 cm).
pub(super) fn cylinder(r: f32, h: f32) -> TriMesh {
    let ring = circle(r, 64);
    loft(&[(0.0, ring.clone()), (h, ring)])
}

/// Box `x` × `y` × `h`.
pub(super) fn cuboid(x: f32, y: f32, h: f32) -> TriMesh {
    let (a, b) = (0.5 * x, 0.5 * y);
    let ring = vec![
        Vec2::new(-a, -b),
        Vec2::new(a, -b),
        Vec2::new(a, b),
        Vec2::new(-a, b),
    ];
    loft(&[(0.0, ring.clone()), (h, ring)])
}

/// Superellipse |(x − cx)/a|ⁿ + |y/b|ⁿ = 1 (convex for n ≥ 1; must contain the origin).
#[derive(Debug, Clone, Copy)]
struct Section {
    a: f32,
    b: f32,
    cx: f32,
    n: f32,
}

impl Section {
    const fn round(r: f32) -> Self {
        Self {
            a: r,
            b: r,
            cx: 0.0,
            n: 2.0,
        }
    }

    fn lerp(self, o: Self, t: f32) -> Self {
        let l = |p: f32, q: f32| p + (q - p) * t;
        Self {
            a: l(self.a, o.a),
            b: l(self.b, o.b),
            cx: l(self.cx, o.cx),
            n: l(self.n, o.n),
        }
    }

    fn scaled(self, s: f32) -> Self {
        Self {
            a: self.a * s,
            b: self.b * s,
            cx: self.cx * s,
            n: self.n,
        }
    }

    fn inside(&self, p: Vec2) -> bool {
        ((p.x - self.cx) / self.a).abs().powf(self.n) + (p.y / self.b).abs().powf(self.n) <= 1.0
    }

    /// Boundary points on `count` rays from the origin at equal angles (CCW), so rings of
    /// different sections correspond ray by ray and steps between them never fold over.
    fn ring(&self, count: usize) -> Vec<Vec2> {
        let far = self.cx.abs() + self.a.max(self.b) + 1e-3;
        (0..count)
            .map(|k| {
                let dir = Vec2::from_angle(std::f32::consts::TAU * k as f32 / count as f32);
                let (mut lo, mut hi) = (0.0f32, far);
                for _ in 0..40 {
                    let mid = 0.5 * (lo + hi);
                    if self.inside(dir * mid) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                dir * (0.5 * (lo + hi))
            })
            .collect()
    }
}

/// Trigger spray bottle dimensions (m).
pub(super) struct SprayDims {
    body: Section,
    body_height: f32,
    shoulder_height: f32,
    neck_radius: f32,
    neck_height: f32,
    head: Section,
    head_height: f32,
}

pub(super) const SPRAYS: [SprayDims; 3] = [
    SprayDims {
        body: Section {
            a: 0.040,
            b: 0.026,
            cx: 0.0,
            n: 2.6,
        },
        body_height: 0.150,
        shoulder_height: 0.030,
        neck_radius: 0.014,
        neck_height: 0.020,
        head: Section {
            a: 0.034,
            b: 0.016,
            cx: 0.014,
            n: 4.0,
        },
        head_height: 0.050,
    },
    SprayDims {
        body: Section {
            a: 0.036,
            b: 0.032,
            cx: 0.0,
            n: 2.2,
        },
        body_height: 0.165,
        shoulder_height: 0.035,
        neck_radius: 0.015,
        neck_height: 0.020,
        head: Section {
            a: 0.035,
            b: 0.017,
            cx: 0.015,
            n: 4.0,
        },
        head_height: 0.050,
    },
    SprayDims {
        body: Section {
            a: 0.033,
            b: 0.022,
            cx: 0.0,
            n: 3.0,
        },
        body_height: 0.125,
        shoulder_height: 0.030,
        neck_radius: 0.013,
        neck_height: 0.020,
        head: Section {
            a: 0.030,
            b: 0.015,
            cx: 0.012,
            n: 4.0,
        },
        head_height: 0.045,
    },
];

pub(super) fn spray(d: &SprayDims) -> TriMesh {
    const RAYS: usize = 48;
    let neck = Section::round(d.neck_radius);
    let mut keys: Vec<(f32, Section)> = vec![
        (0.0, d.body.scaled(0.93)), // bevelled base
        (0.008, d.body),
        (d.body_height, d.body),
    ];
    const SHOULDER_STEPS: usize = 6;
    for s in 1..=SHOULDER_STEPS {
        let t = s as f32 / SHOULDER_STEPS as f32;
        let ease = t * t * (3.0 - 2.0 * t); // smoothstep: rounded shoulder
        keys.push((
            d.body_height + d.shoulder_height * t,
            d.body.lerp(neck, ease),
        ));
    }
    let neck_top = d.body_height + d.shoulder_height + d.neck_height;
    let top = neck_top + d.head_height;
    keys.push((neck_top, neck));
    keys.push((neck_top, d.head)); // flat underside: the head's overhang
    keys.push((top - 0.004, d.head));
    keys.push((top, d.head.scaled(0.9)));
    let rings: Vec<(f32, Vec<Vec2>)> = keys.iter().map(|(z, s)| (*z, s.ring(RAYS))).collect();
    loft(&rings)
}
