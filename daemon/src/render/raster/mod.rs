use glam::{Affine3A, DAffine3, Vec3};

use super::{PinholeCamera, RenderScene, RenderTarget};

mod avx2;
mod batches;

use avx2::Avx2;
use batches::LANES;
pub(crate) use batches::TriangleBatches;

/// Sub-pixel precision of vertex positions: 8 bits.
const SUBPIXEL: f32 = 256.0;
const SUBPIXEL_I: i64 = 256;

/// Triangles whose pixel box spans at most this many columns and rows beyond its first
/// (10×10 centres) are scanned without plane set-up, by both paths. (The vector pass scans
/// these in lanes over the largest box of a batch; 10×10 against 4×4 took the Panda's frame
/// from 1.69 to 1.56 ms and the iiwa's from 0.80 to 0.68 ms: fewer triangles reach the
/// scalar set-up, and 8×8 or 16×16 were no better. The two 1/z formulas differ in the last
/// bits, which moves single VVS runs but not their means; README, "10×10 boxes".)
const SMALL_SPAN: i64 = 9;

/// Largest |screen coordinate| kept, 1/256 px: 2^30, so that 32-bit coordinates never wrap.
const SCREEN_LIMIT: f32 = (1i64 << 30) as f32;

/// Vertex flags: in front of the near plane, beyond the far plane.
const BEHIND_NEAR: u32 = 1;
const BEYOND_FAR: u32 = 2;

/// A screen-space vertex in 16 bytes: fixed-point position, reciprocal depth, clip flags.
/// `repr(C)`: the vector pass gathers its fields as 32-bit words 0 to 3.
#[derive(Debug, Clone, Copy)]
#[repr(C)]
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

/// What the last frame did with its triangles.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RasterStats {
    /// Triangles submitted.
    pub triangles: u64,
    /// Wholly behind the near plane, beyond the far plane or off the image.
    pub outside: u64,
    /// Back faces of closed meshes, and degenerate triangles.
    pub back_faces: u64,
    /// Triangles whose bounding box holds no pixel centre (most of a dense mesh's).
    pub no_centre: u64,
    /// Triangles cut by the near plane (drawn as up to two clipped triangles).
    pub near_clipped: u64,
    /// Triangles set up and scanned.
    pub scanned: u64,
    /// Batches of eight triangles skipped whole because their normal cone faces away from the
    /// camera (their triangles are counted in `back_faces` too).
    pub back_facing_batches: u64,
    /// Pixels covered before the depth test. Equal to the number of covered pixels for a
    /// single layer of geometry: the check that shared edges are drawn once.
    pub fragments: u64,
}

/// The rasteriser and its scratch buffers (sized once from the scene).
#[derive(Debug, Clone)]
pub struct Rasterizer {
    screen: Vec<ScreenVertex>,
    /// Present when triangles go through the AVX2 pass (detected at construction).
    vector: Option<Avx2>,
    /// Whether batches facing wholly away from the camera are skipped before any vertex of
    /// theirs is read (on by default).
    skip_batches: bool,
    /// Counts of the last frame.
    pub stats: RasterStats,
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

/// Why a triangle was not scanned.
enum Reject {
    BackFace,
    Outside,
    NoCentre,
}

/// The cheap tests before any set-up. Returns the triangle in fill order (edge(a, b, c) > 0)
/// and the pixel box whose centres may be covered, clamped to the image.
#[inline(always)]
fn prepare(
    s0: ScreenVertex,
    s1: ScreenVertex,
    s2: ScreenVertex,
    cull: bool,
    w: i64,
    h: i64,
) -> Result<([ScreenVertex; 3], [i64; 4]), Reject> {
    // Camera frame: x right, y down, so a front face (counter-clockwise seen from outside)
    // has a negative area.
    let area = edge(&s0, &s1, s2.xi(), s2.yi());
    let v = if area < 0 {
        [s0, s2, s1]
    } else if area > 0 && !cull {
        [s0, s1, s2] // a back face of a mesh that is not closed: draw it too
    } else {
        return Err(Reject::BackFace);
    };
    // Columns and rows whose pixel centres (k·256 + 128) lie inside the bounding box.
    // (Arithmetic shifts floor.)
    let half = SUBPIXEL_I / 2;
    let min_x = (s0.x.min(s1.x).min(s2.x) as i64 - half + SUBPIXEL_I - 1) >> 8;
    let max_x = (s0.x.max(s1.x).max(s2.x) as i64 - half) >> 8;
    let min_y = (s0.y.min(s1.y).min(s2.y) as i64 - half + SUBPIXEL_I - 1) >> 8;
    let max_y = (s0.y.max(s1.y).max(s2.y) as i64 - half) >> 8;
    if min_x > max_x || min_y > max_y {
        return Err(Reject::NoCentre);
    }
    if max_x < 0 || max_y < 0 || min_x >= w || min_y >= h {
        return Err(Reject::Outside);
    }
    Ok((
        v,
        [
            min_x.max(0),
            max_x.min(w - 1),
            min_y.max(0),
            max_y.min(h - 1),
        ],
    ))
}

/// What drawing one part's triangles needs besides the triangles.
struct PartDraw<'a> {
    camera: &'a PinholeCamera,
    /// Mesh frame to camera frame.
    camera_from_mesh: Affine3A,
    positions: &'a [Vec3],
    /// The camera centre in the mesh frame, for skipping batches that face away (`None`:
    /// none skipped).
    eye: Option<Vec3>,
    cull: bool,
    width: i64,
    height: i64,
    min_inv_z: f32,
    id: u16,
    /// Whether (and the proof that) the AVX2 kernels may run.
    avx2: Option<Avx2>,
}

impl Rasterizer {
    /// A rasteriser for `scene`, using the AVX2 triangle pass where the CPU has it.
    pub fn new(scene: &RenderScene) -> Self {
        Self {
            screen: vec![ScreenVertex::ZERO; scene.max_vertices().next_multiple_of(LANES)],
            vector: Avx2::detect(),
            skip_batches: true,
            stats: RasterStats::default(),
        }
    }

    /// Turns the skipping of batches that face wholly away from the camera off (or back on).
    /// Either way the frame is the same up to triangles seen edge-on, which round to either
    /// side: off, each triangle is tested alone. For comparisons and benchmarks.
    pub fn set_batch_skipping(&mut self, on: bool) {
        self.skip_batches = on;
    }

    /// Turns the AVX2 triangle pass off (or back on where the CPU has it). Both paths draw
    /// the same pixels with the same depths; the scalar one is the reference and the fallback.
    pub fn set_vector(&mut self, on: bool) {
        self.vector = Avx2::detect().filter(|_| on);
    }

    /// Whether triangles go through the AVX2 pass.
    pub fn vector(&self) -> bool {
        self.vector.is_some()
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
        let mut stats = RasterStats::default();
        for part in &scene.parts {
            let mesh = &scene.meshes()[part.mesh];
            let camera_from_mesh =
                Affine3A::from((*camera_from_world * link_poses[part.link]).as_affine3())
                    * part.origin;
            let draw = PartDraw {
                camera,
                camera_from_mesh,
                positions: &mesh.positions,
                eye: self
                    .skip_batches
                    .then(|| camera_from_mesh.inverse().translation.into()),
                cull: scene.cull()[part.mesh],
                width: target.width as i64,
                height: target.height as i64,
                min_inv_z: 1.0 / camera.far,
                id: part.link as u16 + 1,
                avx2: self.vector,
            };
            stats.triangles += mesh.triangles.len() as u64;
            let batches = scene.batches(part.mesh).filter(|b| b.fits(mesh));
            match (batches, draw.avx2) {
                (Some(b), Some(avx2)) => {
                    // Whole batches of vertices: the buffer has room for the padding.
                    let n = mesh.positions.len();
                    let screen = &mut self.screen[..n.next_multiple_of(LANES)];
                    avx2.transform(b, &draw, screen);
                    avx2.draw(b, &screen[..n], &draw, target, &mut stats)
                }
                (batches, _) => {
                    let screen = &mut self.screen[..mesh.positions.len()];
                    // Each vertex is transformed and projected once, not once per triangle
                    // using it.
                    for (s, p) in screen.iter_mut().zip(&mesh.positions) {
                        *s = to_screen(camera, draw.camera_from_mesh.transform_point3(*p));
                    }
                    let Some(b) = batches else {
                        for t in &mesh.triangles {
                            draw_triangle(t, screen, &draw, target, &mut stats);
                        }
                        continue;
                    };
                    // The vector pass's batches, skipped alike, so that both draw the same.
                    for k in 0..b.batches.len() {
                        if b.faces_away(k, draw.eye) {
                            stats.back_facing_batches += 1;
                            stats.back_faces += b.len_of(k) as u64;
                            continue;
                        }
                        for lane in 0..b.len_of(k) {
                            draw_triangle(&b.triangle(k, lane), screen, &draw, target, &mut stats);
                        }
                    }
                }
            }
        }
        self.stats = stats;
    }
}

/// The scalar path for one triangle: classification, near-plane clipping, set-up and scan.
#[inline(always)]
fn draw_triangle(
    t: &[u32; 3],
    screen: &[ScreenVertex],
    draw: &PartDraw,
    target: &mut RenderTarget,
    stats: &mut RasterStats,
) {
    let (w, h) = (draw.width, draw.height);
    let (s0, s1, s2) = (
        screen[t[0] as usize],
        screen[t[1] as usize],
        screen[t[2] as usize],
    );
    if s0.flags & s1.flags & s2.flags != 0 {
        stats.outside += 1; // wholly behind the near or beyond the far plane
        return;
    }
    if (s0.flags | s1.flags | s2.flags) & BEHIND_NEAR != 0 {
        // Rare: recompute the camera-frame corners rather than store them all.
        stats.near_clipped += 1;
        let v = t.map(|i| {
            draw.camera_from_mesh
                .transform_point3(draw.positions[i as usize])
        });
        let (poly, n) = clip_near(&v, draw.camera.near);
        for k in 1..n.saturating_sub(1) {
            let c = [poly[0], poly[k], poly[k + 1]].map(|p| to_screen(draw.camera, p));
            if let Ok((v, bbox)) = prepare(c[0], c[1], c[2], draw.cull, w, h) {
                stats.fragments += fill(target, draw.min_inv_z, draw.id, v, bbox, draw.avx2);
            }
        }
        return;
    }
    match prepare(s0, s1, s2, draw.cull, w, h) {
        Ok((v, bbox)) => {
            stats.scanned += 1;
            stats.fragments += fill(target, draw.min_inv_z, draw.id, v, bbox, draw.avx2);
        }
        Err(Reject::BackFace) => stats.back_faces += 1,
        Err(Reject::NoCentre) => stats.no_centre += 1,
        Err(Reject::Outside) => stats.outside += 1,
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

/// Rounds to the nearest integer with a single truncating conversion (`f32::round` is a libm
/// call on the x86-64 baseline, 15 % of a frame).
#[inline]
fn round_to_i64(v: f32) -> i64 {
    (v + 0.5f32.copysign(v)) as i64
}

/// Projects a camera-frame point; behind the near plane only the flag is meaningful.
#[inline(always)]
fn to_screen(camera: &PinholeCamera, p: Vec3) -> ScreenVertex {
    if p.z < camera.near {
        return ScreenVertex {
            flags: BEHIND_NEAR,
            ..ScreenVertex::ZERO
        };
    }
    // One reciprocal per vertex serves both coordinates and the depth buffer.
    let inv_z = 1.0 / p.z;
    let sx = camera.fx * p.x * inv_z + camera.cx + 0.5;
    let sy = camera.fy * p.y * inv_z + camera.cy + 0.5;
    // Clamped so that a vertex nearly in the image plane (millions of pixels out) cannot
    // wrap around in 32 bits; the edge functions are evaluated in 64 bits.
    ScreenVertex {
        x: round_to_i64((sx * SUBPIXEL).clamp(-SCREEN_LIMIT, SCREEN_LIMIT)) as i32,
        y: round_to_i64((sy * SUBPIXEL).clamp(-SCREEN_LIMIT, SCREEN_LIMIT)) as i32,
        inv_z,
        flags: if p.z > camera.far { BEYOND_FAR } else { 0 },
    }
}

/// Scans one triangle in fill order over its pixel box; returns the pixels it covered.
fn fill(
    target: &mut RenderTarget,
    min_inv_z: f32,
    id: u16,
    [v0, v1, v2]: [ScreenVertex; 3],
    [min_x, max_x, min_y, max_y]: [i64; 4],
    avx2: Option<Avx2>,
) -> u64 {
    let w = target.width as i64;
    let bias = |a: &ScreenVertex, b: &ScreenVertex| if owns(a, b) { 0 } else { -1 };
    let (b0, b1, b2) = (bias(&v1, &v2), bias(&v2, &v0), bias(&v0, &v1));
    let (px0, py0) = (
        min_x * SUBPIXEL_I + SUBPIXEL_I / 2,
        min_y * SUBPIXEL_I + SUBPIXEL_I / 2,
    );
    // Edge functions at the box's first pixel centre; each is the weight of the opposite
    // vertex (times twice the area).
    let mut r0 = edge(&v1, &v2, px0, py0) + b0;
    let mut r1 = edge(&v2, &v0, px0, py0) + b1;
    let mut r2 = edge(&v0, &v1, px0, py0) + b2;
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
    let width = (max_x - min_x) as usize;
    let mut fragments = 0;
    target.mark_dirty(min_x as u16, max_x as u16, min_y as usize, max_y as usize);
    if width as i64 <= SMALL_SPAN && max_y - min_y <= SMALL_SPAN {
        // At most 10×10 centres, the common case of a dense mesh: test them and interpolate
        // 1/z from the barycentric weights, with no plane set-up. (The vector pass draws
        // these boxes itself, with the same operations.)
        let inv_area = 1.0 / edge(&v0, &v1, v2.xi(), v2.yi()) as f32;
        for y in min_y..=max_y {
            let row = (y * w + min_x) as usize;
            let (mut e0, mut e1, mut e2) = (r0, r1, r2);
            for i in row..=row + width {
                if (e0 | e1 | e2) >= 0 {
                    fragments += 1;
                    // Remove the fill-rule bias before weighting.
                    let iz = ((e0 - b0) as f32 * v0.inv_z
                        + (e1 - b1) as f32 * v1.inv_z
                        + (e2 - b2) as f32 * v2.inv_z)
                        * inv_area;
                    plot(
                        &mut target.inv_depth[i],
                        &mut target.link[i],
                        iz,
                        min_inv_z,
                        id,
                    );
                }
                e0 += a0;
                e1 += a1;
                e2 += a2;
            }
            r0 += c0;
            r1 += c1;
            r2 += c2;
        }
        return fragments;
    }
    // Reciprocal depth is affine in screen space: a plane through the three vertices.
    let af = (v1.fx() - v0.fx()) * (v2.fy() - v0.fy()) - (v2.fx() - v0.fx()) * (v1.fy() - v0.fy());
    let (d1, d2) = (v1.inv_z - v0.inv_z, v2.inv_z - v0.inv_z);
    let inv_af = 1.0 / af;
    let didx = (d1 * (v2.fy() - v0.fy()) - d2 * (v1.fy() - v0.fy())) * inv_af;
    let didy = (d2 * (v1.fx() - v0.fx()) - d1 * (v2.fx() - v0.fx())) * inv_af;
    let mut iz_row =
        v0.inv_z + didx * (min_x as f32 + 0.5 - v0.fx()) + didy * (min_y as f32 + 0.5 - v0.fy());
    if width < 8 {
        // Narrow box: test each pixel without branches (coverage at a triangle's rim is
        // unpredictable); cheaper than solving for the span. 1/z at row j and column k is
        // `(iz_first + didy·j) + didx·k`, as the vector kernels compute it.
        if let Some(avx2) = avx2 {
            let narrow = avx2::NarrowBox {
                first: (min_y * w + min_x) as usize,
                rows: (max_y - min_y + 1) as usize,
                width: width + 1,
                edges: [r0, r1, r2],
                right: [a0, a1, a2],
                down: [c0, c1, c2],
                iz_first: iz_row,
                didx,
                didy,
            };
            if let Some(fragments) = avx2.narrow(target, &narrow, min_inv_z, id) {
                return fragments;
            }
        }
        let iz_first = iz_row;
        for (j, y) in (min_y..=max_y).enumerate() {
            let row = (y * w + min_x) as usize;
            let iz_row = iz_first + didy * j as f32;
            let depth = &mut target.inv_depth[row..=row + width];
            let link = &mut target.link[row..=row + width];
            let (mut e0, mut e1, mut e2) = (r0, r1, r2);
            for (k, (d, l)) in depth.iter_mut().zip(link.iter_mut()).enumerate() {
                let inside = (e0 | e1 | e2) >= 0;
                fragments += u64::from(inside);
                let iz = iz_row + didx * k as f32;
                let pass = inside & (iz > *d) & (iz >= min_inv_z);
                *d = if pass { iz } else { *d };
                *l = if pass { id } else { *l };
                e0 += a0;
                e1 += a1;
                e2 += a2;
            }
            r0 += c0;
            r1 += c1;
            r2 += c2;
        }
        return fragments;
    }
    // Wide box: each row's covered span comes from the three edges' exact bounds, stepped
    // from row to row with integer adds: no per-pixel test, no division per row.
    let mut spans = RowSpans::new(width as i64, [(r0, a0, c0), (r1, a1, c1), (r2, a2, c2)]);
    if let Some(avx2) = avx2 {
        let wide = avx2::WideBox {
            first: (min_y * w + min_x) as usize,
            rows: (max_y - min_y + 1) as usize,
            spans,
            iz_first: iz_row,
            didx,
            didy,
        };
        return avx2.wide(target, &wide, min_inv_z, id);
    }
    for y in min_y..=max_y {
        let (lo, hi) = spans.next_row();
        if lo <= hi {
            let row = (y * w + min_x) as usize;
            let (lo, hi) = (row + lo as usize, row + hi as usize);
            fragments += (hi - lo + 1) as u64;
            let iz = iz_row + didx * (lo - row) as f32;
            plot_span(
                &mut target.inv_depth[lo..=hi],
                &mut target.link[lo..=hi],
                iz,
                didx,
                min_inv_z,
                id,
            );
        }
        iz_row += didy;
    }
    fragments
}

/// The covered columns (offsets from the box's left column, `0..=width`) of each row of a
/// wide box, row after row, from its three edges' exact bounds, with no branch per row (the
/// carry along a sloped edge is irregular, and a branch on it was mispredicted). Shared by
/// the scalar loop and the AVX2 kernel.
#[derive(Debug, Clone, Copy)]
struct RowSpans {
    width: i64,
    bounds: [SpanBound; 3],
    /// A level edge's function on the row (a = 0: its rows are wholly in or out) and its
    /// growth per row; 0 and 0 (never outside) without one.
    level: i64,
    level_step: i64,
}

impl RowSpans {
    /// For edge functions `e + k·a` on the first row (fill-rule bias included), growing by
    /// `c` per row. A triangle has at most one level edge (two would make it degenerate, and
    /// degenerate triangles are not drawn).
    fn new(width: i64, edges: [(i64, i64, i64); 3]) -> Self {
        let mut spans = Self {
            width,
            bounds: [SpanBound::NONE; 3],
            level: 0,
            level_step: 0,
        };
        for (bound, (e, a, c)) in spans.bounds.iter_mut().zip(edges) {
            match SpanBound::new(e, a, c) {
                Some(b) => *bound = b,
                None => (spans.level, spans.level_step) = (e, c),
            }
        }
        spans
    }

    /// The next row's span `lo..=hi` (empty when `lo > hi`).
    #[inline(always)]
    fn next_row(&mut self) -> (i64, i64) {
        let (mut lo, mut hi) = (0, self.width);
        for b in &mut self.bounds {
            b.clamp(&mut lo, &mut hi);
            b.step();
        }
        let hi = if self.level < 0 { -1 } else { hi };
        self.level += self.level_step;
        (lo, hi)
    }
}

/// The columns of a row (offsets k from the box's left column) on the inside of one sloped
/// edge, whose edge function is `e + k·a` on the current row and grows by `c` per row: the
/// bound `k` kept exactly as a quotient and remainder `m`, so that moving down a row is a few
/// integer adds. For a > 0 the inside starts at `k = ceil(-e / a)` (`m = k·a + e` ∈ [0, a));
/// for a < 0 it ends at `k = floor(e / -a)` (`m = e - k·(-a)` ∈ [0, -a)).
#[derive(Debug, Clone, Copy)]
struct SpanBound {
    k: i64,
    m: i64,
    /// |a|.
    divisor: i64,
    /// The remainder of c by |a|.
    rc: i64,
    /// k's change per row before the carry: -floor(c / a) for a left bound, floor(c / -a)
    /// for a right one.
    step: i64,
    /// k's change when the remainder wraps: -1 left, +1 right.
    carry: i64,
    /// a > 0: the bound raises the span's first column; else it lowers its last.
    left: bool,
}

impl SpanBound {
    /// Changes nothing: a left bound at −2^62 that never moves.
    const NONE: Self = Self {
        k: -(1 << 62),
        m: 0,
        divisor: 1,
        rc: 0,
        step: 0,
        carry: 0,
        left: true,
    };

    /// The bound of a sloped edge; `None` for a level one (a = 0).
    fn new(e: i64, a: i64, c: i64) -> Option<Self> {
        if a > 0 {
            // -e shrinks by c = qc·a + rc per row.
            let n = -e;
            let k = n.div_euclid(a) + i64::from(n.rem_euclid(a) != 0);
            Some(Self {
                k,
                m: k * a - n,
                divisor: a,
                rc: c.rem_euclid(a),
                step: -c.div_euclid(a),
                carry: -1,
                left: true,
            })
        } else if a < 0 {
            // e grows by c = qc·b + rc per row.
            let b = -a;
            let k = e.div_euclid(b);
            Some(Self {
                k,
                m: e - k * b,
                divisor: b,
                rc: c.rem_euclid(b),
                step: c.div_euclid(b),
                carry: 1,
                left: false,
            })
        } else {
            None
        }
    }

    /// Narrows the row's span `lo..=hi` to this edge's inside (cmovs, no branch).
    #[inline(always)]
    fn clamp(&self, lo: &mut i64, hi: &mut i64) {
        let (l, h) = if self.left {
            (self.k, i64::MAX)
        } else {
            (i64::MIN, self.k)
        };
        *lo = (*lo).max(l);
        *hi = (*hi).min(h);
    }

    /// Moves to the next row.
    #[inline(always)]
    fn step(&mut self) {
        let s = self.m + self.rc;
        let wraps = -i64::from(s >= self.divisor);
        self.k += self.step + (self.carry & wraps);
        self.m = s - (self.divisor & wraps);
    }
}

/// Depth test and write of a run of covered pixels, 1/z starting at `iz0` and stepping by
/// `didx`. Eight pixels at a time without branches, so that it compiles to vector code.
#[inline]
fn plot_span(depth: &mut [f32], link: &mut [u16], iz0: f32, didx: f32, min_inv_z: f32, id: u16) {
    const LANES: usize = 8;
    let mut dc = depth.chunks_exact_mut(LANES);
    let mut lc = link.chunks_exact_mut(LANES);
    let mut base = iz0;
    for (d, l) in (&mut dc).zip(&mut lc) {
        let d: &mut [f32; LANES] = d.try_into().expect("chunk of LANES");
        let l: &mut [u16; LANES] = l.try_into().expect("chunk of LANES");
        for j in 0..LANES {
            let iz = base + didx * j as f32;
            let pass = (iz > d[j]) & (iz >= min_inv_z);
            d[j] = if pass { iz } else { d[j] };
            l[j] = if pass { id } else { l[j] };
        }
        base += didx * LANES as f32;
    }
    for (j, (d, l)) in dc
        .into_remainder()
        .iter_mut()
        .zip(lc.into_remainder())
        .enumerate()
    {
        plot(d, l, base + didx * j as f32, min_inv_z, id);
    }
}

/// Depth test and write of one covered pixel.
#[inline(always)]
fn plot(depth: &mut f32, link: &mut u16, iz: f32, min_inv_z: f32, id: u16) {
    if iz > *depth && iz >= min_inv_z {
        *depth = iz;
        *link = id;
    }
}
