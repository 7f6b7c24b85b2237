//! The renderer's AVX2 kernels (chosen at run time; the scalar path is the reference and the
//! fallback, and both draw the same bits).
//!
//! A dense CAD mesh at 640×480 is mostly triangles that draw nothing (back faces, triangles
//! between pixel centres) or cover a few pixel centres: the Panda's 105 656 triangles give
//! about 31 000 scanned and 61 000 fragments. The scalar path spends its time in the
//! branches that sort them. Here:
//! - vertices are transformed and projected eight at a time, and a batch's corners are read
//!   back one 16-byte record per lane (no gathers: slow on AMD Zen);
//! - the normal cones of eight batches are tested at once, and a batch facing wholly away is
//!   skipped before its corners are read;
//! - triangles are sorted eight at a time, with the scalar path's integer tests and fill
//!   rule, and those whose box holds at most 10×10 centres are scanned in the same lanes, down
//!   to the 1/z of each candidate pixel (same operations in the same order, so the same
//!   bits) and, moved to the front of the lanes by a permutation table, queued; only the
//!   depth test and write are scalar (and branch-free), one per covered pixel;
//! - boxes up to eight columns wide that reach the scalar set-up are scanned eight pixels of
//!   a row at a time, or eight rows of a column for tall slivers; the exact spans of wider
//!   ones (`RowSpans`, as the scalar path steps them) are written eight pixels at a time.
//!
//! What lanes cannot settle exactly in 32 bits (a triangle cut by the near plane, a vertex
//! far out of the image, a triangle more than 64 px across) goes to the scalar set-up, and so
//! do boxes of more than 10×10 centres.

use super::batches::LANES;
use super::{PartDraw, RasterStats, RenderTarget, RowSpans, ScreenVertex, TriangleBatches};

/// Proof that this CPU has AVX2 (and POPCNT and BMI1): only [`Avx2::detect`] makes one, so
/// holding one makes the vector kernels safe to call.
#[derive(Debug, Clone, Copy)]
pub(super) struct Avx2(());

impl Avx2 {
    /// The proof, where this CPU has AVX2, POPCNT and BMI1.
    pub(super) fn detect() -> Option<Self> {
        #[cfg(target_arch = "x86_64")]
        // POPCNT and BMI1 (lane counts and lowest set lane in one instruction each) come
        // with every AVX2 CPU, but are their own features to the compiler: without them a
        // lane count is a dozen instructions, in the innermost loop.
        if std::is_x86_feature_detected!("avx2")
            && std::is_x86_feature_detected!("popcnt")
            && std::is_x86_feature_detected!("bmi1")
        {
            return Some(Self(()));
        }
        None
    }

    /// Transforms and projects a mesh's vertices eight at a time into `screen` (whole batches:
    /// its length is the vertex count rounded up to eight), as the scalar `to_screen` does,
    /// to the bit.
    pub(super) fn transform(
        self,
        b: &TriangleBatches,
        draw: &PartDraw,
        screen: &mut [ScreenVertex],
    ) {
        assert!(screen.len() >= b.positions.len() * LANES);
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `self` proves AVX2.
        unsafe {
            x86::transform(b, draw, screen)
        };
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (b, draw, screen);
            unreachable!("no Avx2 proof exists off x86-64")
        }
    }

    /// Draws one part's triangles (their batches `b`) through the vector pass.
    pub(super) fn draw(
        self,
        b: &TriangleBatches,
        screen: &[ScreenVertex],
        draw: &PartDraw,
        target: &mut RenderTarget,
        stats: &mut RasterStats,
    ) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `self` proves AVX2.
        unsafe {
            x86::draw(b, screen, draw, target, stats)
        };
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (b, screen, draw, target, stats);
            unreachable!("no Avx2 proof exists off x86-64")
        }
    }

    /// Writes a wide box's rows (see [`WideBox`]), as the scalar loop over its spans does, to
    /// the bit; returns the pixels covered.
    pub(super) fn wide(
        self,
        target: &mut RenderTarget,
        b: &WideBox,
        min_inv_z: f32,
        id: u16,
    ) -> u64 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `self` proves AVX2; the kernel checks each chunk it writes against the
        // buffers' ends.
        return unsafe { x86::wide(target, b, min_inv_z, id) };
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (target, b, min_inv_z, id);
            unreachable!("no Avx2 proof exists off x86-64")
        }
    }

    /// Scans a narrow box with eight pixels in lanes (see [`NarrowBox`]); returns the pixels
    /// covered, or `None` when its edge functions do not fit 32-bit lanes (the caller scans it).
    pub(super) fn narrow(
        self,
        target: &mut RenderTarget,
        b: &NarrowBox,
        min_inv_z: f32,
        id: u16,
    ) -> Option<u64> {
        // Largest |edge function| anywhere in the box: exact in i32 below 2^31.
        let reach =
            |k: usize| b.edges[k].abs() + 8 * b.right[k].abs() + b.rows as i64 * b.down[k].abs();
        // (Pixel indices travel in i32 lanes.)
        let fits = (0..3).all(|k| reach(k) < i32::MAX as i64)
            && target.inv_depth.len() <= i32::MAX as usize
            && b.width <= 8
            && b.first + (b.rows - 1) * target.width as usize + b.width <= target.inv_depth.len();
        if !fits {
            return None;
        }
        #[cfg(target_arch = "x86_64")]
        {
            // Eight rows in lanes, column by column, where that takes fewer steps than eight
            // columns in lanes, row by row: a tall sliver (a cylinder's facet) is scanned
            // in a fraction of its rows.
            let by_columns = b.width * b.rows.div_ceil(LANES) < b.rows;
            // SAFETY: `self` proves AVX2; the box lies inside the buffers (checked above).
            Some(unsafe {
                if by_columns {
                    x86::narrow_by_columns(target, b, min_inv_z, id)
                } else {
                    x86::narrow(target, b, min_inv_z, id)
                }
            })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = (target, min_inv_z, id);
            unreachable!("no Avx2 proof exists off x86-64")
        }
    }
}

/// A triangle's pixel box wider than eight columns, set up by the scalar `fill`: its rows'
/// spans and the plane of 1/z. Row j's span starting at column k has 1/z
/// `(iz_first + didy·j) + didx·k` there, as in the scalar loop.
pub(super) struct WideBox {
    /// Buffer index of the box's first pixel.
    pub first: usize,
    /// Rows.
    pub rows: usize,
    /// The rows' spans, from the first row on.
    pub spans: RowSpans,
    /// 1/z at the first centre.
    pub iz_first: f32,
    /// 1/z step one column right.
    pub didx: f32,
    /// 1/z step one row down.
    pub didy: f32,
}

/// A triangle's pixel box at most eight columns wide, set up by the scalar `fill`: the edge
/// functions (fill-rule bias included) at its first centre and their steps, and the plane of
/// 1/z. Row j, column k has 1/z = `(iz_first + didy·j) + didx·k`, as in the scalar loop.
pub(super) struct NarrowBox {
    /// Buffer index of the box's first pixel.
    pub first: usize,
    /// Rows.
    pub rows: usize,
    /// Columns (1 to 8).
    pub width: usize,
    /// Edge functions at the first centre.
    pub edges: [i64; 3],
    /// Their steps one column right.
    pub right: [i64; 3],
    /// Their steps one row down.
    pub down: [i64; 3],
    /// 1/z at the first centre.
    pub iz_first: f32,
    /// 1/z step one column right.
    pub didx: f32,
    /// 1/z step one row down.
    pub didy: f32,
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;

    use super::super::batches::ConeLanes;
    use super::super::batches::LANES;
    use super::super::{
        BEHIND_NEAR, BEYOND_FAR, SCREEN_LIMIT, SMALL_SPAN, SUBPIXEL, draw_triangle, plot_span,
    };
    use super::{
        NarrowBox, PartDraw, RasterStats, RenderTarget, ScreenVertex, TriangleBatches, WideBox,
    };

    /// Vertices within ±2^24 (65 536 px) and triangles under 2^14 (64 px) across keep every
    /// product of the edge functions under 2^29: exact in 32-bit lanes.
    const COORD_LIMIT: i32 = 1 << 24;
    const SPAN_LIMIT: i32 = 1 << 14;

    /// One bit per lane of a comparison mask.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn bits(m: __m256i) -> u32 {
        _mm256_movemask_ps(_mm256_castsi256_ps(m)) as u32
    }

    /// The largest of the eight lanes.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn max_lane(v: __m256i) -> i32 {
        let m = _mm_max_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256::<1>(v));
        let m = _mm_max_epi32(m, _mm_shuffle_epi32::<0b01_00_11_10>(m));
        _mm_cvtsi128_si32(_mm_max_epi32(m, _mm_shuffle_epi32::<0b10_11_00_01>(m)))
    }

    /// The smallest of the eight lanes.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn min_lane(v: __m256i) -> i32 {
        let m = _mm_min_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256::<1>(v));
        let m = _mm_min_epi32(m, _mm_shuffle_epi32::<0b01_00_11_10>(m));
        _mm_cvtsi128_si32(_mm_min_epi32(m, _mm_shuffle_epi32::<0b10_11_00_01>(m)))
    }

    /// Lanes set in `m`, counted.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn count(m: __m256i) -> u64 {
        u64::from(bits(m).count_ones())
    }

    /// The screen vertices of one corner of a batch, `index` being the corner's row of the
    /// batch (vertex index × 4 per lane): x, y, 1/z and flags, eight lanes each. Each lane's
    /// 16-byte record is one load and the four fields come apart in a 4×8 transpose: cheaper
    /// than four gathers of eight words on this kind of CPU (AMD Zen), where a gather costs
    /// about one micro-op per element.
    ///
    /// # Safety
    /// Every lane of `index` must name a vertex of `screen` (times four).
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    unsafe fn corner(
        screen: &[ScreenVertex],
        index: &[i32; LANES],
    ) -> (__m256i, __m256i, __m256, __m256i) {
        let words = screen.as_ptr().cast::<i32>();
        // SAFETY: the caller's promise; a vertex is four 32-bit words (`repr(C)`), so a
        // record starts at word `index` and holds 16 bytes.
        let record =
            |l: usize| unsafe { _mm_loadu_si128(words.add(index[l] as usize).cast::<__m128i>()) };
        let pair = |a: usize, b: usize| _mm256_set_m128i(record(b), record(a));
        let (a0, a1, a2, a3) = (pair(0, 4), pair(1, 5), pair(2, 6), pair(3, 7));
        let t0 = _mm256_unpacklo_epi32(a0, a1);
        let t1 = _mm256_unpackhi_epi32(a0, a1);
        let t2 = _mm256_unpacklo_epi32(a2, a3);
        let t3 = _mm256_unpackhi_epi32(a2, a3);
        (
            _mm256_unpacklo_epi64(t0, t2),
            _mm256_unpackhi_epi64(t0, t2),
            _mm256_castsi256_ps(_mm256_unpacklo_epi64(t1, t3)),
            _mm256_unpackhi_epi64(t1, t3),
        )
    }

    /// Which of eight batches face wholly away from the eye at `eye` (x, y, z in every
    /// lane): bit k for batch k, as `NormalCone::faces_away` decides, operation for operation.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn faces_away(c: &ConeLanes, eye: [__m256; 3]) -> u32 {
        let load = |v: &[f32; LANES]| {
            // SAFETY: eight f32.
            unsafe { _mm256_loadu_ps(v.as_ptr()) }
        };
        let d = [0, 1, 2].map(|a| _mm256_sub_ps(load(&c.center[a]), eye[a]));
        let axis = [0, 1, 2].map(|a| load(&c.axis[a]));
        let dot3 = |p: [__m256; 3], q: [__m256; 3]| {
            _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(p[0], q[0]), _mm256_mul_ps(p[1], q[1])),
                _mm256_mul_ps(p[2], q[2]),
            )
        };
        let length = _mm256_sqrt_ps(dot3(d, d));
        let bound = _mm256_add_ps(_mm256_mul_ps(length, load(&c.sin)), load(&c.reach));
        _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_GT_OQ>(dot3(d, axis), bound)) as u32
    }

    /// The edge function of the edge from `(ax, ay)` to `(bx, by)` at `(px, py)` (as the
    /// scalar `edge`), plus `bias`.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    #[allow(clippy::too_many_arguments)]
    fn edge_at(
        ax: __m256i,
        ay: __m256i,
        dx: __m256i,
        dy: __m256i,
        px: __m256i,
        py: __m256i,
        bias: __m256i,
    ) -> __m256i {
        let a = _mm256_mullo_epi32(dx, _mm256_sub_epi32(py, ay));
        let b = _mm256_mullo_epi32(dy, _mm256_sub_epi32(px, ax));
        _mm256_add_epi32(_mm256_sub_epi32(a, b), bias)
    }

    /// A barycentric weight as a float: the edge function with its fill-rule bias removed.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn weight(e: __m256i, bias: __m256i) -> __m256 {
        _mm256_cvtepi32_ps(_mm256_sub_epi32(e, bias))
    }

    /// The top-left rule's bias of an edge with direction `(dx, dy)`: 0 where the edge owns
    /// the centres on it, -1 where not (as the scalar `owns`).
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    fn bias(dx: __m256i, dy: __m256i) -> __m256i {
        let zero = _mm256_setzero_si256();
        let owns = _mm256_or_si256(
            _mm256_cmpgt_epi32(zero, dy),
            _mm256_and_si256(_mm256_cmpeq_epi32(dy, zero), _mm256_cmpgt_epi32(dx, zero)),
        );
        _mm256_xor_si256(owns, _mm256_set1_epi32(-1))
    }

    /// See [`super::Avx2::draw`].
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    pub(super) unsafe fn draw(
        b: &TriangleBatches,
        screen: &[ScreenVertex],
        draw: &PartDraw,
        target: &mut RenderTarget,
        stats: &mut RasterStats,
    ) {
        // Every record read below is a vertex < `vertices_needed`; this keeps them in bounds.
        assert!(b.vertices_needed <= screen.len());
        let (w, h) = (draw.width as i32, draw.height as i32);
        let zero = _mm256_setzero_si256();
        let ones = _mm256_set1_epi32(-1);
        let lane_index = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let near_flag = _mm256_set1_epi32(BEHIND_NEAR as i32);
        let (lim, neg_lim) = (
            _mm256_set1_epi32(COORD_LIMIT),
            _mm256_set1_epi32(-COORD_LIMIT),
        );
        let span_lim = _mm256_set1_epi32(SPAN_LIMIT);
        let (last_col, last_row) = (_mm256_set1_epi32(w - 1), _mm256_set1_epi32(h - 1));
        let (c127, c128) = (_mm256_set1_epi32(127), _mm256_set1_epi32(128));
        let min_inv_z = _mm256_set1_ps(draw.min_inv_z);
        // The fragments of the small boxes that pass the far plane, queued in scan order and
        // written together (no branch on how many lanes of a step pass, which varies from
        // step to step).
        let mut queue = Fragments::<QUEUE>::new();
        // The pixel indices, kept in i32 lanes, rely on this.
        let pixels = (w as usize) * (h as usize);
        assert!(target.inv_depth.len() == pixels && target.link.len() == pixels);
        assert!(pixels <= i32::MAX as usize);
        let eye = draw
            .eye
            .filter(|_| !b.cone_lanes.is_empty())
            .map(|e| e.to_array().map(|v| _mm256_set1_ps(v)));
        let mut away = 0;
        let (low, high) = (_mm256_set1_epi32(i32::MIN), _mm256_set1_epi32(i32::MAX));
        // The union of the boxes scanned, per lane, over up to eight batches, marked dirty
        // once for them: they are neighbours (`coherent_order`), so the union adds little to
        // clear. Marking each batch's union (six lane reductions and a loop over its rows)
        // was a tenth of this pass.
        let mut dirty = [high, low, high, low];
        let mark = |target: &mut RenderTarget, dirty: &mut [__m256i; 4]| {
            let [first, last, top, bottom] = [
                min_lane(dirty[0]),
                max_lane(dirty[1]),
                min_lane(dirty[2]),
                max_lane(dirty[3]),
            ];
            if first <= last {
                target.mark_dirty(first as u16, last as u16, top as usize, bottom as usize);
            }
            *dirty = [high, low, high, low];
        };
        for (k, batch) in b.batches.iter().enumerate() {
            let first = k * LANES;
            if k % LANES == 0 {
                away = eye.map_or(0, |e| faces_away(&b.cone_lanes[k / LANES], e));
                mark(target, &mut dirty);
            }
            if away & (1 << (k % LANES)) != 0 {
                stats.back_facing_batches += 1;
                stats.back_faces += b.len_of(k) as u64;
                continue;
            }
            let live = _mm256_cmpgt_epi32(
                _mm256_set1_epi32((b.count - first).min(LANES) as i32),
                lane_index,
            );
            // SAFETY: every index is below `vertices_needed` (asserted above); padded lanes
            // name vertex 0, which exists in a mesh with triangles.
            let ((x0, y0, z0, f0), (x1, y1, z1, f1), (x2, y2, z2, f2)) = unsafe {
                (
                    corner(screen, &batch[0]),
                    corner(screen, &batch[1]),
                    corner(screen, &batch[2]),
                )
            };
            // Wholly behind the near plane or beyond the far plane.
            let common = _mm256_and_si256(_mm256_and_si256(f0, f1), f2);
            let out_all = _mm256_andnot_si256(_mm256_cmpeq_epi32(common, zero), live);
            stats.outside += count(out_all);
            let rest = _mm256_andnot_si256(out_all, live);
            let any = _mm256_or_si256(_mm256_or_si256(f0, f1), f2);
            let near = _mm256_cmpeq_epi32(_mm256_and_si256(any, near_flag), near_flag);
            let (min_x, max_x) = (
                _mm256_min_epi32(_mm256_min_epi32(x0, x1), x2),
                _mm256_max_epi32(_mm256_max_epi32(x0, x1), x2),
            );
            let (min_y, max_y) = (
                _mm256_min_epi32(_mm256_min_epi32(y0, y1), y2),
                _mm256_max_epi32(_mm256_max_epi32(y0, y1), y2),
            );
            // Out of the 32-bit exact range; the spans are only meaningful (no overflow)
            // where the coordinates are in range, and that is tested in the same mask.
            let big = _mm256_or_si256(
                _mm256_or_si256(
                    _mm256_or_si256(
                        _mm256_cmpgt_epi32(neg_lim, min_x),
                        _mm256_cmpgt_epi32(max_x, lim),
                    ),
                    _mm256_or_si256(
                        _mm256_cmpgt_epi32(neg_lim, min_y),
                        _mm256_cmpgt_epi32(max_y, lim),
                    ),
                ),
                _mm256_or_si256(
                    _mm256_cmpgt_epi32(_mm256_sub_epi32(max_x, min_x), span_lim),
                    _mm256_cmpgt_epi32(_mm256_sub_epi32(max_y, min_y), span_lim),
                ),
            );
            let scalar = _mm256_or_si256(near, big);
            let mut defer = _mm256_and_si256(rest, scalar);
            let mut cand = _mm256_andnot_si256(scalar, rest);
            // Orientation (the scalar `prepare`): front faces have a negative area.
            let area = _mm256_sub_epi32(
                _mm256_mullo_epi32(_mm256_sub_epi32(x1, x0), _mm256_sub_epi32(y2, y0)),
                _mm256_mullo_epi32(_mm256_sub_epi32(y1, y0), _mm256_sub_epi32(x2, x0)),
            );
            let negative = _mm256_cmpgt_epi32(zero, area);
            let front = if draw.cull {
                negative
            } else {
                _mm256_andnot_si256(_mm256_cmpeq_epi32(area, zero), ones)
            };
            stats.back_faces += count(_mm256_andnot_si256(front, cand));
            cand = _mm256_and_si256(cand, front);
            // Columns and rows of the pixel centres inside the bounding box.
            let bx0 = _mm256_srai_epi32::<8>(_mm256_add_epi32(min_x, c127));
            let bx1 = _mm256_srai_epi32::<8>(_mm256_sub_epi32(max_x, c128));
            let by0 = _mm256_srai_epi32::<8>(_mm256_add_epi32(min_y, c127));
            let by1 = _mm256_srai_epi32::<8>(_mm256_sub_epi32(max_y, c128));
            let no_centre =
                _mm256_or_si256(_mm256_cmpgt_epi32(bx0, bx1), _mm256_cmpgt_epi32(by0, by1));
            stats.no_centre += count(_mm256_and_si256(cand, no_centre));
            cand = _mm256_andnot_si256(no_centre, cand);
            let off = _mm256_or_si256(
                _mm256_or_si256(_mm256_cmpgt_epi32(zero, bx1), _mm256_cmpgt_epi32(zero, by1)),
                _mm256_or_si256(
                    _mm256_cmpgt_epi32(bx0, last_col),
                    _mm256_cmpgt_epi32(by0, last_row),
                ),
            );
            stats.outside += count(_mm256_and_si256(cand, off));
            cand = _mm256_andnot_si256(off, cand);
            let (cx0, cx1) = (_mm256_max_epi32(bx0, zero), _mm256_min_epi32(bx1, last_col));
            let (cy0, cy1) = (_mm256_max_epi32(by0, zero), _mm256_min_epi32(by1, last_row));
            let (span_x, span_y) = (_mm256_sub_epi32(cx1, cx0), _mm256_sub_epi32(cy1, cy0));
            let small_span = _mm256_set1_epi32(SMALL_SPAN as i32 + 1);
            let small = _mm256_and_si256(
                _mm256_cmpgt_epi32(small_span, span_x),
                _mm256_cmpgt_epi32(small_span, span_y),
            );
            defer = _mm256_or_si256(defer, _mm256_andnot_si256(small, cand));
            cand = _mm256_and_si256(cand, small);
            let scanned = bits(cand);
            stats.scanned += u64::from(scanned.count_ones());
            if scanned != 0 {
                // The largest box of the batch, and the union of the boxes marked dirty
                // once: a batch's triangles are neighbours (`coherent_order`), so the union
                // adds little to clear. Marking every row of every triangle's box, and the
                // per-lane loop that took the largest box, were about 15 % of this pass.
                let columns = max_lane(_mm256_blendv_epi8(low, span_x, cand));
                let rows = max_lane(_mm256_blendv_epi8(low, span_y, cand));
                dirty = [
                    _mm256_min_epi32(dirty[0], _mm256_blendv_epi8(high, cx0, cand)),
                    _mm256_max_epi32(dirty[1], _mm256_blendv_epi8(low, cx1, cand)),
                    _mm256_min_epi32(dirty[2], _mm256_blendv_epi8(high, cy0, cand)),
                    _mm256_max_epi32(dirty[3], _mm256_blendv_epi8(low, cy1, cand)),
                ];
                // The fragment count held in a register for the box.
                let mut fragments = 0u64;
                // Fill order (edge(v0, v1, v2) > 0): swap the second and third corners where
                // the area is negative.
                let neg_ps = _mm256_castsi256_ps(negative);
                let v1x = _mm256_blendv_epi8(x1, x2, negative);
                let v2x = _mm256_blendv_epi8(x2, x1, negative);
                let v1y = _mm256_blendv_epi8(y1, y2, negative);
                let v2y = _mm256_blendv_epi8(y2, y1, negative);
                let v1z = _mm256_blendv_ps(z1, z2, neg_ps);
                let v2z = _mm256_blendv_ps(z2, z1, neg_ps);
                // Edges opposite v0, v1, v2: v1→v2, v2→v0, v0→v1.
                let (dx0, dy0) = (_mm256_sub_epi32(v2x, v1x), _mm256_sub_epi32(v2y, v1y));
                let (dx1, dy1) = (_mm256_sub_epi32(x0, v2x), _mm256_sub_epi32(y0, v2y));
                let (dx2, dy2) = (_mm256_sub_epi32(v1x, x0), _mm256_sub_epi32(v1y, y0));
                let (b0, b1, b2) = (bias(dx0, dy0), bias(dx1, dy1), bias(dx2, dy2));
                let px = _mm256_add_epi32(_mm256_slli_epi32::<8>(cx0), c128);
                let py = _mm256_add_epi32(_mm256_slli_epi32::<8>(cy0), c128);
                let mut row_start = [
                    edge_at(v1x, v1y, dx0, dy0, px, py, b0),
                    edge_at(v2x, v2y, dx1, dy1, px, py, b1),
                    edge_at(x0, y0, dx2, dy2, px, py, b2),
                ];
                // Steps of the edge functions one pixel right and one down.
                let right = [
                    _mm256_sub_epi32(zero, _mm256_slli_epi32::<8>(dy0)),
                    _mm256_sub_epi32(zero, _mm256_slli_epi32::<8>(dy1)),
                    _mm256_sub_epi32(zero, _mm256_slli_epi32::<8>(dy2)),
                ];
                let down = [
                    _mm256_slli_epi32::<8>(dx0),
                    _mm256_slli_epi32::<8>(dx1),
                    _mm256_slli_epi32::<8>(dx2),
                ];
                let inv_area = _mm256_div_ps(
                    _mm256_set1_ps(1.0),
                    _mm256_cvtepi32_ps(_mm256_abs_epi32(area)),
                );
                // Buffer index of each lane's pixel: its box's first, one further per
                // column, one row further per row.
                let mut row_pixel =
                    _mm256_add_epi32(_mm256_mullo_epi32(cy0, _mm256_set1_epi32(w)), cx0);
                let (one, next_row) = (_mm256_set1_epi32(1), _mm256_set1_epi32(w));
                // Every centre of the largest box of the batch, each tested in all lanes.
                for oy in 0..=rows {
                    let in_row = _mm256_and_si256(
                        cand,
                        _mm256_cmpgt_epi32(span_y, _mm256_set1_epi32(oy - 1)),
                    );
                    let mut e = row_start;
                    let mut pixel = row_pixel;
                    for ox in 0..=columns {
                        let valid = _mm256_and_si256(
                            in_row,
                            _mm256_cmpgt_epi32(span_x, _mm256_set1_epi32(ox - 1)),
                        );
                        let inside = _mm256_cmpgt_epi32(
                            _mm256_or_si256(_mm256_or_si256(e[0], e[1]), e[2]),
                            ones,
                        );
                        let covered = _mm256_and_si256(inside, valid);
                        fragments += count(covered);
                        // 1/z from the barycentric weights, bias removed: the scalar small-box
                        // formula, operation for operation. Computed at every step, covered
                        // or not: at a small triangle's rim whether a step covers anything
                        // is a coin toss, and a branch on it was mispredicted about as often
                        // as not (a fifth of the frame).
                        let iz = _mm256_mul_ps(
                            _mm256_add_ps(
                                _mm256_add_ps(
                                    _mm256_mul_ps(weight(e[0], b0), z0),
                                    _mm256_mul_ps(weight(e[1], b1), v1z),
                                ),
                                _mm256_mul_ps(weight(e[2], b2), v2z),
                            ),
                            inv_area,
                        );
                        let near_enough =
                            _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(iz, min_inv_z));
                        let pass = bits(_mm256_and_si256(covered, near_enough));
                        queue.push(iz, pixel, pass);
                        for (e, s) in e.iter_mut().zip(&right) {
                            *e = _mm256_add_epi32(*e, *s);
                        }
                        pixel = _mm256_add_epi32(pixel, one);
                    }
                    row_pixel = _mm256_add_epi32(row_pixel, next_row);
                    for (e, s) in row_start.iter_mut().zip(&down) {
                        *e = _mm256_add_epi32(*e, *s);
                    }
                }
                stats.fragments += fragments;
                if queue.len >= QUEUE_FLUSH {
                    queue.write(target, draw.id);
                }
            }
            let mut lanes = bits(defer);
            while lanes != 0 {
                let l = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                draw_triangle(&b.triangle(k, l), screen, draw, target, stats);
            }
        }
        mark(target, &mut dirty);
        queue.write(target, draw.id);
    }

    /// Fragments (1/z and buffer index) queued to be depth-tested and written together,
    /// at most `N`. Uninitialised past `len`: a queue is made per part and per narrow box,
    /// and zeroing its arrays each time cost more than their writes.
    struct Fragments<const N: usize> {
        iz: [MaybeUninit<f32>; N],
        at: [MaybeUninit<i32>; N],
        len: usize,
    }

    impl<const N: usize> Fragments<N> {
        fn new() -> Self {
            Self {
                iz: [const { MaybeUninit::uninit() }; N],
                at: [const { MaybeUninit::uninit() }; N],
                len: 0,
            }
        }

        /// Queues the lanes set in `pass`, in lane order: moved to the front by a
        /// permutation table and stored as whole vectors, the lanes past the passing ones
        /// overwritten by the next push. Panics when eight more would not fit.
        #[inline]
        #[target_feature(enable = "avx2,popcnt,bmi1")]
        fn push(&mut self, iz: __m256, at: __m256i, pass: u32) {
            assert!(self.len + LANES <= N, "fragment queue full");
            let order = _mm256_cvtepu8_epi32(_mm_set1_epi64x(i64::from_le_bytes(
                COMPRESS[pass as usize & 0xff],
            )));
            // SAFETY: eight f32 and eight i32 at `len`, below N (asserted).
            unsafe {
                _mm256_storeu_ps(
                    self.iz.as_mut_ptr().add(self.len).cast(),
                    _mm256_permutevar8x32_ps(iz, order),
                );
                _mm256_storeu_si256(
                    self.at.as_mut_ptr().add(self.len).cast(),
                    _mm256_permutevar8x32_epi32(at, order),
                );
            }
            self.len += (pass & 0xff).count_ones() as usize;
        }

        /// Depth-tests and writes the queued fragments in queue order, and empties the
        /// queue.
        #[inline]
        #[target_feature(enable = "avx2,popcnt,bmi1")]
        fn write(&mut self, target: &mut RenderTarget, id: u16) {
            let pixels = target.inv_depth.len().min(target.link.len());
            // The buffers' addresses held in registers: written through `target`, the
            // compiler must assume each store may change the vectors' own pointers, and
            // reloads them.
            let depth_at = target.inv_depth.as_mut_ptr();
            let link_at = target.link.as_mut_ptr();
            for k in 0..self.len {
                // SAFETY: the first `len` entries were written by `push`.
                let (iz, i) =
                    unsafe { (self.iz[k].assume_init(), self.at[k].assume_init() as usize) };
                assert!(i < pixels);
                // SAFETY: below the length of both buffers (asserted), which are not
                // otherwise touched here.
                unsafe { keep_nearer(&mut *depth_at.add(i), &mut *link_at.add(i), iz, id) };
            }
            self.len = 0;
        }
    }

    /// Fragments queued before they are written together: several boxes' worth, so that
    /// the write loop's exit is mispredicted once per several boxes, not once per box.
    const QUEUE_FLUSH: usize = 1024;

    /// Steps of a small box's scan: it holds at most 10×10 centres.
    const STEPS: usize = (SMALL_SPAN as usize + 1) * (SMALL_SPAN as usize + 1);

    /// Room for a flush's worth and one more box of full steps.
    const QUEUE: usize = QUEUE_FLUSH + STEPS * LANES;

    /// A narrow box's queue: written out whenever eight more might not fit.
    const NARROW_QUEUE: usize = 512;

    /// For each 8-bit lane mask, the indices of its set lanes in order, then zeros: the
    /// permutation that moves a step's passing lanes to the front.
    const COMPRESS: [[u8; LANES]; 256] = {
        let mut table = [[0u8; LANES]; 256];
        let mut mask = 0;
        while mask < 256 {
            let (mut lane, mut n) = (0, 0);
            while lane < LANES {
                if mask & (1 << lane) != 0 {
                    table[mask][n] = lane as u8;
                    n += 1;
                }
                lane += 1;
            }
            mask += 1;
        }
        table
    };

    /// The depth test of one fragment and its write where it passes, without a branch:
    /// whether a fragment is nearer is unpredictable where layers of a mesh overlap. The
    /// depth is a `maxss`; the link index is a compare and a `cmov` in assembly, because LLVM
    /// turns any select it can see whose operand comes from memory back into a jump (its x86
    /// cmov conversion), which was mispredicted on about every tenth fragment. (`vucomiss`
    /// sets "above" exactly when `iz > d`; not for NaN.)
    #[inline(always)]
    fn keep_nearer(depth: &mut f32, link: &mut u16, iz: f32, id: u16) {
        let d = *depth;
        *depth = if iz > d { iz } else { d }; // maxss
        let mut l = u32::from(*link);
        // SAFETY: register-only: a compare and a conditional move; this module's callers
        // hold the AVX proof that `vucomiss` needs.
        unsafe {
            std::arch::asm!(
                "vucomiss {iz}, {d}",
                "cmova {l:e}, {n:e}",
                iz = in(xmm_reg) iz,
                d = in(xmm_reg) d,
                n = in(reg) u32::from(id),
                l = inout(reg) l,
                options(pure, nomem, nostack),
            );
        }
        *link = l as u16;
    }

    /// Queues the fragments of a narrow box's row or column that lie `inside` the triangle
    /// and whose 1/z `iz` is not beyond the far plane, lane k at buffer index `at[k]`; writes
    /// the queue out first when it is full. Only those fragments are depth-tested and
    /// written, with no branch on how many there are.
    #[inline]
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    #[allow(clippy::too_many_arguments)]
    fn queue_nearer(
        queue: &mut Fragments<NARROW_QUEUE>,
        target: &mut RenderTarget,
        inside: __m256i,
        iz: __m256,
        min_inv_z: __m256,
        id: u16,
        at: __m256i,
    ) {
        if queue.len + LANES > NARROW_QUEUE {
            queue.write(target, id);
        }
        let near_enough = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GE_OQ>(iz, min_inv_z));
        queue.push(iz, at, bits(_mm256_and_si256(inside, near_enough)));
    }

    /// See [`super::Avx2::wide`]. Each row's span goes eight pixels at a time: depth and
    /// link read whole, the passing lanes blended in and both written back whole (the pixels
    /// past the span get their own values back), so that neither the write nor the loop
    /// branches on the depth test; a row whose last chunk would pass the buffers' end is
    /// written by the scalar `plot_span`.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    pub(super) unsafe fn wide(
        target: &mut RenderTarget,
        b: &WideBox,
        min_inv_z: f32,
        id: u16,
    ) -> u64 {
        let mut spans = b.spans;
        let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        // The scalar `base + didx·j` per lane, `base` growing by `didx·8` per chunk.
        let steps = _mm256_mul_ps(
            _mm256_set1_ps(b.didx),
            _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0),
        );
        let min_inv_z_v = _mm256_set1_ps(min_inv_z);
        let ids = _mm_set1_epi16(id as i16);
        let pixels = target.inv_depth.len().min(target.link.len());
        let width = target.width as usize;
        let mut fragments = 0;
        let mut iz_row = b.iz_first;
        for j in 0..b.rows {
            let (lo, hi) = spans.next_row();
            if lo <= hi {
                let row = b.first + j * width;
                let (first, len) = (row + lo as usize, (hi - lo + 1) as usize);
                fragments += len as u64;
                let iz = iz_row + b.didx * lo as f32;
                if first + len.next_multiple_of(LANES) > pixels {
                    plot_span(
                        &mut target.inv_depth[first..first + len],
                        &mut target.link[first..first + len],
                        iz,
                        b.didx,
                        min_inv_z,
                        id,
                    );
                } else {
                    let depth = target.inv_depth.as_mut_ptr();
                    let link = target.link.as_mut_ptr();
                    let mut base = iz;
                    let mut at = 0;
                    while at < len {
                        let live = _mm256_cmpgt_epi32(_mm256_set1_epi32((len - at) as i32), lanes);
                        let iz = _mm256_add_ps(_mm256_set1_ps(base), steps);
                        // SAFETY: chunk `at` lies below the rounded-up end, checked above
                        // against both buffers' lengths.
                        unsafe {
                            let d_at = depth.add(first + at);
                            let d = _mm256_loadu_ps(d_at);
                            let pass = _mm256_and_ps(
                                _mm256_castsi256_ps(live),
                                _mm256_and_ps(
                                    _mm256_cmp_ps::<_CMP_GT_OQ>(iz, d),
                                    _mm256_cmp_ps::<_CMP_GE_OQ>(iz, min_inv_z_v),
                                ),
                            );
                            _mm256_storeu_ps(d_at, _mm256_blendv_ps(d, iz, pass));
                            let pass = _mm256_castps_si256(pass);
                            let pass16 = _mm_packs_epi32(
                                _mm256_castsi256_si128(pass),
                                _mm256_extracti128_si256::<1>(pass),
                            );
                            let l_at = link.add(first + at).cast::<__m128i>();
                            _mm_storeu_si128(
                                l_at,
                                _mm_blendv_epi8(_mm_loadu_si128(l_at), ids, pass16),
                            );
                        }
                        base += b.didx * LANES as f32;
                        at += LANES;
                    }
                }
            }
            iz_row += b.didy;
        }
        fragments
    }

    /// See [`super::Avx2::narrow`].
    ///
    /// # Safety
    /// The CPU must have AVX2; the box's rows must lie inside the target's buffers, and its
    /// edge functions must fit i32 everywhere in the box.
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    pub(super) unsafe fn narrow(
        target: &mut RenderTarget,
        b: &NarrowBox,
        min_inv_z: f32,
        id: u16,
    ) -> u64 {
        let columns = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let in_box = _mm256_cmpgt_epi32(_mm256_set1_epi32(b.width as i32), columns);
        let ones = _mm256_set1_epi32(-1);
        let step = |k: usize| _mm256_mullo_epi32(_mm256_set1_epi32(b.right[k] as i32), columns);
        let steps = [step(0), step(1), step(2)];
        // didx·k first, then the row's 1/z added: the scalar loop's operations.
        let iz_steps = _mm256_mul_ps(
            _mm256_set1_ps(b.didx),
            _mm256_setr_ps(0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0),
        );
        let min_inv_z = _mm256_set1_ps(min_inv_z);
        let mut edges = b.edges.map(|e| e as i32);
        let down = b.down.map(|d| d as i32);
        let mut fragments = 0;
        let mut queue = Fragments::<NARROW_QUEUE>::new();
        let width = target.width as usize;
        for y in 0..b.rows {
            let row = b.first + y * width;
            let e0 = _mm256_add_epi32(_mm256_set1_epi32(edges[0]), steps[0]);
            let e1 = _mm256_add_epi32(_mm256_set1_epi32(edges[1]), steps[1]);
            let e2 = _mm256_add_epi32(_mm256_set1_epi32(edges[2]), steps[2]);
            let inside = _mm256_and_si256(
                _mm256_cmpgt_epi32(_mm256_or_si256(_mm256_or_si256(e0, e1), e2), ones),
                in_box,
            );
            fragments += count(inside);
            let iz_row = b.iz_first + b.didy * y as f32;
            let iz = _mm256_add_ps(_mm256_set1_ps(iz_row), iz_steps);
            let at = _mm256_add_epi32(_mm256_set1_epi32(row as i32), columns);
            queue_nearer(&mut queue, target, inside, iz, min_inv_z, id, at);
            for (e, d) in edges.iter_mut().zip(&down) {
                *e += d;
            }
        }
        queue.write(target, id);
        fragments
    }

    /// As [`narrow`], with eight rows of one column in lanes: 1/z and coverage per lane, the
    /// depth test and writes down the column.
    ///
    /// # Safety
    /// As [`narrow`].
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    pub(super) unsafe fn narrow_by_columns(
        target: &mut RenderTarget,
        b: &NarrowBox,
        min_inv_z: f32,
        id: u16,
    ) -> u64 {
        let lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let ones = _mm256_set1_epi32(-1);
        let width = target.width as i32;
        let min_inv_z = _mm256_set1_ps(min_inv_z);
        // Per lane j of a group: j rows down.
        let down = b
            .down
            .map(|d| _mm256_mullo_epi32(_mm256_set1_epi32(d as i32), lanes));
        // Lane j's pixel is j rows below the group's.
        let rows_apart = _mm256_mullo_epi32(_mm256_set1_epi32(width), lanes);
        let mut fragments = 0;
        let mut queue = Fragments::<NARROW_QUEUE>::new();
        for group in (0..b.rows).step_by(LANES) {
            let in_box = _mm256_cmpgt_epi32(_mm256_set1_epi32((b.rows - group) as i32), lanes);
            let row_index =
                _mm256_cvtepi32_ps(_mm256_add_epi32(_mm256_set1_epi32(group as i32), lanes));
            // The scalar loop's `iz_first + didy·j`, lane by lane.
            let iz_rows = _mm256_add_ps(
                _mm256_set1_ps(b.iz_first),
                _mm256_mul_ps(_mm256_set1_ps(b.didy), row_index),
            );
            let first = |k: usize| {
                _mm256_add_epi32(
                    _mm256_set1_epi32((b.edges[k] + group as i64 * b.down[k]) as i32),
                    down[k],
                )
            };
            let mut e = [first(0), first(1), first(2)];
            let right = b.right.map(|r| _mm256_set1_epi32(r as i32));
            let group_first = b.first + group * width as usize;
            for k in 0..b.width {
                let inside = _mm256_and_si256(
                    _mm256_cmpgt_epi32(_mm256_or_si256(_mm256_or_si256(e[0], e[1]), e[2]), ones),
                    in_box,
                );
                fragments += count(inside);
                let iz = _mm256_add_ps(iz_rows, _mm256_set1_ps(b.didx * k as f32));
                let column = group_first + k;
                let at = _mm256_add_epi32(_mm256_set1_epi32(column as i32), rows_apart);
                queue_nearer(&mut queue, target, inside, iz, min_inv_z, id, at);
                for (e, r) in e.iter_mut().zip(&right) {
                    *e = _mm256_add_epi32(*e, *r);
                }
            }
        }
        queue.write(target, id);
        fragments
    }

    /// See [`super::Avx2::transform`].
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2,popcnt,bmi1")]
    pub(super) unsafe fn transform(
        b: &TriangleBatches,
        draw: &PartDraw,
        screen: &mut [ScreenVertex],
    ) {
        let m = draw.camera_from_mesh;
        let c = draw.camera;
        let axes = [m.matrix3.x_axis, m.matrix3.y_axis, m.matrix3.z_axis];
        let column = |k: usize| axes.map(|a| _mm256_set1_ps(a[k]));
        let rows = [column(0), column(1), column(2)];
        let t = [0, 1, 2].map(|k| _mm256_set1_ps(m.translation[k]));
        let (near, far) = (_mm256_set1_ps(c.near), _mm256_set1_ps(c.far));
        let (fx, fy) = (_mm256_set1_ps(c.fx), _mm256_set1_ps(c.fy));
        let (cx, cy) = (_mm256_set1_ps(c.cx), _mm256_set1_ps(c.cy));
        let (half, one, subpixel) = (
            _mm256_set1_ps(0.5),
            _mm256_set1_ps(1.0),
            _mm256_set1_ps(SUBPIXEL),
        );
        let (limit, neg_limit) = (_mm256_set1_ps(SCREEN_LIMIT), _mm256_set1_ps(-SCREEN_LIMIT));
        let sign = _mm256_set1_ps(-0.0);
        // The scalar `round_to_i64(v.clamp(-L, L)) as i32`: NaN stays NaN through the clamp
        // (the second operand of min/max is returned when either is NaN) and becomes 0.
        let to_fixed = |v: __m256| {
            let v = _mm256_max_ps(neg_limit, _mm256_min_ps(limit, v));
            let rounded = _mm256_add_ps(v, _mm256_or_ps(_mm256_and_ps(v, sign), half));
            let nan = _mm256_castps_si256(_mm256_cmp_ps::<_CMP_UNORD_Q>(v, v));
            _mm256_andnot_si256(nan, _mm256_cvttps_epi32(rounded))
        };
        for (batch, out) in b.positions.iter().zip(screen.chunks_exact_mut(LANES)) {
            // SAFETY: a batch is three rows of eight f32.
            let (x, y, z) = unsafe {
                (
                    _mm256_loadu_ps(batch[0].as_ptr()),
                    _mm256_loadu_ps(batch[1].as_ptr()),
                    _mm256_loadu_ps(batch[2].as_ptr()),
                )
            };
            // glam's `transform_point3`, operation for operation: ((a·x + b·y) + c·z) + t.
            let p = [0, 1, 2].map(|k| {
                let r = &rows[k];
                _mm256_add_ps(
                    _mm256_add_ps(
                        _mm256_add_ps(_mm256_mul_ps(r[0], x), _mm256_mul_ps(r[1], y)),
                        _mm256_mul_ps(r[2], z),
                    ),
                    t[k],
                )
            });
            let behind = _mm256_cmp_ps::<_CMP_LT_OQ>(p[2], near);
            let inv_z = _mm256_div_ps(one, p[2]);
            let sx = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(fx, p[0]), inv_z), cx),
                half,
            );
            let sy = _mm256_add_ps(
                _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(fy, p[1]), inv_z), cy),
                half,
            );
            let behind_i = _mm256_castps_si256(behind);
            let xs = _mm256_andnot_si256(behind_i, to_fixed(_mm256_mul_ps(sx, subpixel)));
            let ys = _mm256_andnot_si256(behind_i, to_fixed(_mm256_mul_ps(sy, subpixel)));
            let zs = _mm256_castps_si256(_mm256_andnot_ps(behind, inv_z));
            let beyond = _mm256_and_si256(
                _mm256_castps_si256(_mm256_cmp_ps::<_CMP_GT_OQ>(p[2], far)),
                _mm256_set1_epi32(BEYOND_FAR as i32),
            );
            let flags = _mm256_blendv_epi8(beyond, _mm256_set1_epi32(BEHIND_NEAR as i32), behind_i);
            // Eight (x, y, 1/z, flags) records from four vectors: a 4×8 transpose.
            let t0 = _mm256_unpacklo_epi32(xs, ys);
            let t1 = _mm256_unpackhi_epi32(xs, ys);
            let t2 = _mm256_unpacklo_epi32(zs, flags);
            let t3 = _mm256_unpackhi_epi32(zs, flags);
            let u0 = _mm256_unpacklo_epi64(t0, t2);
            let u1 = _mm256_unpackhi_epi64(t0, t2);
            let u2 = _mm256_unpacklo_epi64(t1, t3);
            let u3 = _mm256_unpackhi_epi64(t1, t3);
            let records = [
                _mm256_permute2x128_si256::<0x20>(u0, u1),
                _mm256_permute2x128_si256::<0x20>(u2, u3),
                _mm256_permute2x128_si256::<0x31>(u0, u1),
                _mm256_permute2x128_si256::<0x31>(u2, u3),
            ];
            let out = out.as_mut_ptr().cast::<__m256i>();
            for (k, r) in records.into_iter().enumerate() {
                // SAFETY: eight 16-byte records are 128 bytes, four unaligned 32-byte stores.
                unsafe { _mm256_storeu_si256(out.add(k), r) };
            }
        }
    }
}
