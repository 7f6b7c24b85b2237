use glam::{Affine3A, DAffine3, Vec3};

use super::{PinholeCamera, RenderScene, RenderTarget};

/// Sub-pixel precision of vertex positions: 8 bits.
const SUBPIXEL: f32 = 256.0;
const SUBPIXEL_I: i64 = 256;

/// Vertex flags: in front of the near plane, beyond the far plane.
const BEHIND_NEAR: u32 = 1;
const BEYOND_FAR: u32 = 2;

/// A screen-space vertex in 16 bytes: fixed-point position, reciprocal depth, clip flags.
#[derive(Debug, Clone, Copy)]
struct ScreenVertex {
    x: i32,
    y: i32,
    inv_z: f32,
    flags: u32,
}

impl ScreenVertex {
    const ZERO: Self = Self {
        x: 0,
        y: 0,
        inv_z: 0.0,
        flags: 0,
    };

    fn xi(&self) -> i64 {
        self.x as i64
    }

    fn yi(&self) -> i64 {
        self.y as i64
    }

    /// Position in pixels.
    fn fx(&self) -> f32 {
        self.x as f32 / SUBPIXEL
    }

    fn fy(&self) -> f32 {
        self.y as f32 / SUBPIXEL
    }
}

/// The rasteriser and its scratch buffers (sized once from the scene).
#[derive(Debug, Clone)]
pub struct Rasterizer {
    camera_space: Vec<Vec3>,
    screen: Vec<ScreenVertex>,
    /// Pixels covered by triangles in the last frame, before the depth test. Equal to the
    /// number of covered pixels for a single layer of geometry: the check that shared edges
    /// are drawn once.
    pub fragments: u64,
}

fn edge(a: &ScreenVertex, b: &ScreenVertex, px: i64, py: i64) -> i64 {
    (b.xi() - a.xi()) * (py - a.yi()) - (b.yi() - a.yi()) * (px - a.xi())
}

/// Top-left rule: an edge owns the pixel centres lying exactly on it when its direction is in
/// one half-plane of directions. The rule is antisymmetric, so of two triangles sharing an
/// edge (traversed in opposite directions) exactly one owns it: no cracks, no double cover.
fn owns(a: &ScreenVertex, b: &ScreenVertex) -> bool {
    let (dx, dy) = (b.xi() - a.xi(), b.yi() - a.yi());
    dy < 0 || (dy == 0 && dx > 0)
}

impl Rasterizer {
    /// A rasteriser for `scene`.
    pub fn new(scene: &RenderScene) -> Self {
        let n = scene.max_vertices();
        Self {
            camera_space: vec![Vec3::ZERO; n],
            screen: vec![ScreenVertex::ZERO; n],
            fragments: 0,
        }
    }

    /// Renders `scene` with links at `link_poses` (world frame) seen by `camera` placed at
    /// `camera_from_world`, into `target` (cleared first). Allocation-free.
    pub fn render(
        &mut self,
        scene: &RenderScene,
        link_poses: &[DAffine3],
        camera_from_world: &DAffine3,
        camera: &PinholeCamera,
        target: &mut RenderTarget,
    ) {
        target.clear();
        self.fragments = 0;
        for part in &scene.parts {
            let mesh = &scene.meshes[part.mesh];
            let m: Affine3A =
                Affine3A::from((*camera_from_world * link_poses[part.link]).as_affine3())
                    * part.origin;
            let n = mesh.positions.len();
            let cam = &mut self.camera_space[..n];
            let screen = &mut self.screen[..n];
            // Each vertex is transformed and projected once, not once per triangle using it.
            for ((c, s), p) in cam.iter_mut().zip(screen.iter_mut()).zip(&mesh.positions) {
                *c = m.transform_point3(*p);
                *s = if c.z >= camera.near {
                    let mut v = to_screen(camera, *c);
                    if c.z > camera.far {
                        v.flags = BEYOND_FAR;
                    }
                    v
                } else {
                    ScreenVertex {
                        flags: BEHIND_NEAR,
                        ..ScreenVertex::ZERO
                    }
                };
            }
            let id = part.link as u16 + 1;
            let cull = scene.cull[part.mesh];
            let (w, h) = (target.width as i64, target.height as i64);
            for t in &mesh.triangles {
                let (s0, s1, s2) = (
                    screen[t[0] as usize],
                    screen[t[1] as usize],
                    screen[t[2] as usize],
                );
                if s0.flags & s1.flags & s2.flags != 0 {
                    continue; // wholly behind the near or beyond the far plane
                }
                if (s0.flags | s1.flags | s2.flags) & BEHIND_NEAR != 0 {
                    let v = [cam[t[0] as usize], cam[t[1] as usize], cam[t[2] as usize]];
                    let (poly, n) = clip_near(&v, camera.near);
                    for k in 1..n - 1 {
                        draw(
                            camera,
                            target,
                            &mut self.fragments,
                            id,
                            cull,
                            poly[0],
                            poly[k],
                            poly[k + 1],
                        );
                    }
                    continue;
                }
                // The cheap rejections inline, before any set-up: back faces (front faces
                // have a negative area in y-down coordinates) and triangles whose bounding
                // box holds no pixel centre — most of a dense mesh's triangles.
                let area = edge(&s0, &s2, s1.xi(), s1.yi());
                let (s1, s2) = if area > 0 {
                    (s1, s2)
                } else if area < 0 && !cull {
                    (s2, s1) // a back face of a mesh that is not closed: draw it too
                } else {
                    continue;
                };
                let half = SUBPIXEL_I / 2;
                let min_x = (s0.x.min(s1.x).min(s2.x) as i64 - half + SUBPIXEL_I - 1) >> 8;
                let max_x = (s0.x.max(s1.x).max(s2.x) as i64 - half) >> 8;
                let min_y = (s0.y.min(s1.y).min(s2.y) as i64 - half + SUBPIXEL_I - 1) >> 8;
                let max_y = (s0.y.max(s1.y).max(s2.y) as i64 - half) >> 8;
                if min_x > max_x
                    || min_y > max_y
                    || max_x < 0
                    || max_y < 0
                    || min_x >= w
                    || min_y >= h
                {
                    continue;
                }
                draw_screen(camera, target, &mut self.fragments, id, cull, s0, s1, s2);
            }
        }
    }
}

/// Sutherland–Hodgman against the plane z = near; at most 4 vertices.
fn clip_near(v: &[Vec3; 3], near: f32) -> ([Vec3; 4], usize) {
    let mut out = [Vec3::ZERO; 4];
    let mut n = 0;
    for i in 0..3 {
        let (a, b) = (v[i], v[(i + 1) % 3]);
        let (ina, inb) = (a.z >= near, b.z >= near);
        if ina {
            out[n] = a;
            n += 1;
        }
        if ina != inb {
            let t = (near - a.z) / (b.z - a.z);
            out[n] = a + (b - a) * t;
            n += 1;
        }
    }
    (out, n)
}

/// Smallest k ≥ 0 with `e + k·a ≥ 0`, for e < 0 < a: a floating-point estimate (a multiply
/// instead of a 64-bit division per row) corrected exactly in integers.
#[inline]
fn first_inside(e: i64, a: i64) -> i64 {
    let mut k = ((-e) as f64 / a as f64) as i64;
    while e + k * a < 0 {
        k += 1;
    }
    while k > 0 && e + (k - 1) * a >= 0 {
        k -= 1;
    }
    k
}

/// Largest k with `e + k·a ≥ 0`, for a < 0 ≤ e.
#[inline]
fn last_inside(e: i64, a: i64) -> i64 {
    let mut k = (e as f64 / (-a) as f64) as i64;
    while e + k * a < 0 {
        k -= 1;
    }
    while e + (k + 1) * a >= 0 {
        k += 1;
    }
    k
}

/// Rounds to the nearest integer with a single truncating conversion (`f32::round` is a libm
/// call on the x86-64 baseline, 15 % of a frame).
#[inline]
fn round_to_i64(v: f32) -> i64 {
    (v + 0.5f32.copysign(v)) as i64
}

fn to_screen(camera: &PinholeCamera, p: Vec3) -> ScreenVertex {
    // One reciprocal per vertex serves both coordinates and the depth buffer.
    let inv_z = 1.0 / p.z;
    let sx = camera.fx * p.x * inv_z + camera.cx + 0.5;
    let sy = camera.fy * p.y * inv_z + camera.cy + 0.5;
    ScreenVertex {
        x: round_to_i64(sx * SUBPIXEL) as i32,
        y: round_to_i64(sy * SUBPIXEL) as i32,
        inv_z,
        flags: 0,
    }
}

#[allow(clippy::too_many_arguments)]
fn draw(
    camera: &PinholeCamera,
    target: &mut RenderTarget,
    fragments: &mut u64,
    id: u16,
    cull: bool,
    a: Vec3,
    b: Vec3,
    c: Vec3,
) {
    draw_screen(
        camera,
        target,
        fragments,
        id,
        cull,
        to_screen(camera, a),
        to_screen(camera, b),
        to_screen(camera, c),
    );
}

#[allow(clippy::too_many_arguments)]
fn draw_screen(
    camera: &PinholeCamera,
    target: &mut RenderTarget,
    fragments: &mut u64,
    id: u16,
    cull: bool,
    v0: ScreenVertex,
    v1: ScreenVertex,
    v2: ScreenVertex,
) {
    // Camera frame: x right, y down. A front face (counter-clockwise seen from outside) has a
    // negative area in these coordinates; draw it as (v0, v2, v1) so the area is positive.
    let area = edge(&v0, &v2, v1.xi(), v1.yi());
    let (v1, v2) = if area > 0 {
        (v1, v2)
    } else if area < 0 && !cull {
        (v2, v1)
    } else {
        return; // back face or degenerate
    };
    let (v1, v2) = (v2, v1);
    let (w, h) = (target.width as i64, target.height as i64);
    // Columns and rows whose pixel centres (k·256 + 128) lie inside the bounding box; most of
    // a dense mesh's triangles contain no centre and stop here. (Arithmetic shifts floor.)
    let half = SUBPIXEL_I / 2;
    let min_x = ((v0.xi().min(v1.xi()).min(v2.xi()) - half + SUBPIXEL_I - 1) >> 8).max(0);
    let max_x = ((v0.xi().max(v1.xi()).max(v2.xi()) - half) >> 8).min(w - 1);
    let min_y = ((v0.yi().min(v1.yi()).min(v2.yi()) - half + SUBPIXEL_I - 1) >> 8).max(0);
    let max_y = ((v0.yi().max(v1.yi()).max(v2.yi()) - half) >> 8).min(h - 1);
    if min_x > max_x || min_y > max_y {
        return;
    }
    // Reciprocal depth is affine in screen space: a plane through the three vertices.
    let af = (v1.fx() - v0.fx()) * (v2.fy() - v0.fy()) - (v2.fx() - v0.fx()) * (v1.fy() - v0.fy());
    let (d1, d2) = (v1.inv_z - v0.inv_z, v2.inv_z - v0.inv_z);
    let inv_af = 1.0 / af;
    let didx = (d1 * (v2.fy() - v0.fy()) - d2 * (v1.fy() - v0.fy())) * inv_af;
    let didy = (d2 * (v1.fx() - v0.fx()) - d1 * (v2.fx() - v0.fx())) * inv_af;
    let min_inv_z = 1.0 / camera.far;
    let bias = |a: &ScreenVertex, b: &ScreenVertex| if owns(a, b) { 0 } else { -1 };
    let (b0, b1, b2) = (bias(&v1, &v2), bias(&v2, &v0), bias(&v0, &v1));
    // Edge-function steps per pixel in x and y.
    let (a0, a1, a2) = (
        -(v2.yi() - v1.yi()) * SUBPIXEL_I,
        -(v0.yi() - v2.yi()) * SUBPIXEL_I,
        -(v1.yi() - v0.yi()) * SUBPIXEL_I,
    );
    let (c0, c1, c2) = (
        (v2.xi() - v1.xi()) * SUBPIXEL_I,
        (v0.xi() - v2.xi()) * SUBPIXEL_I,
        (v1.xi() - v0.xi()) * SUBPIXEL_I,
    );
    let (px0, py0) = (
        min_x * SUBPIXEL_I + SUBPIXEL_I / 2,
        min_y * SUBPIXEL_I + SUBPIXEL_I / 2,
    );
    let mut r0 = edge(&v1, &v2, px0, py0) + b0;
    let mut r1 = edge(&v2, &v0, px0, py0) + b1;
    let mut r2 = edge(&v0, &v1, px0, py0) + b2;
    let iz_origin =
        v0.inv_z + didx * (min_x as f32 + 0.5 - v0.fx()) + didy * (min_y as f32 + 0.5 - v0.fy());
    let mut iz_row = iz_origin;
    let width = max_x - min_x;
    for y in min_y..=max_y {
        let row = (y * w + min_x) as usize;
        if width < 8 {
            // Narrow box: test each pixel, cheaper than solving for the span.
            let (mut e0, mut e1, mut e2) = (r0, r1, r2);
            let mut iz = iz_row;
            for i in row..=row + width as usize {
                if (e0 | e1 | e2) >= 0 {
                    *fragments += 1;
                    plot(target, i, iz, min_inv_z, id);
                }
                e0 += a0;
                e1 += a1;
                e2 += a2;
                iz += didx;
            }
        } else if let Some((lo, hi)) = row_span(width, [(r0, a0), (r1, a1), (r2, a2)]) {
            let mut iz = iz_row + didx * lo as f32;
            *fragments += (hi - lo + 1) as u64;
            for i in row + lo as usize..=row + hi as usize {
                plot(target, i, iz, min_inv_z, id);
                iz += didx;
            }
        }
        r0 += c0;
        r1 += c1;
        r2 += c2;
        iz_row += didy;
    }
}

/// The covered pixels `lo..=hi` (offsets from the box's left column) of one row, solved from
/// the three edge functions (each linear in x: value `e` at the left column, step `a`)
/// instead of testing every pixel: thin diagonal triangles cost their rows, not their box.
fn row_span(width: i64, edges: [(i64, i64); 3]) -> Option<(i64, i64)> {
    let (mut lo, mut hi) = (0i64, width);
    for (e, a) in edges {
        if a > 0 {
            if e < 0 {
                lo = lo.max(first_inside(e, a));
            }
        } else if a < 0 {
            if e < 0 {
                return None;
            }
            hi = hi.min(last_inside(e, a));
        } else if e < 0 {
            return None;
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// Depth test and write of one covered pixel.
#[inline]
fn plot(target: &mut RenderTarget, i: usize, iz: f32, min_inv_z: f32, id: u16) {
    if iz > target.inv_depth[i] && iz >= min_inv_z {
        target.inv_depth[i] = iz;
        target.link[i] = id;
    }
}
