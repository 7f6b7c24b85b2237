//! ORB keypoints (Rublee, Rabaud, Konolige & Bradski, "ORB: an efficient alternative to SIFT or
//! SURF", ICCV 2011): FAST-9 corners on a scale pyramid, ranked by the Harris response,
//! oriented by the intensity centroid and described by steered BRIEF (256 intensity
//! comparisons rotated by that orientation).
//!
//! The comparison pattern is our own seeded Gaussian draw, not OpenCV's learned one, so the
//! descriptors are not interchangeable with OpenCV's. Everything the detector needs is
//! allocated in [`OrbDetector::new`] at its worst-case size, so [`OrbDetector::detect`] never
//! allocates.

use std::cmp::Ordering;
use std::f64::consts::TAU;

use crate::vvs::GrayImage;

/// Seed of the comparison pattern. Changing it (or [`SplitMix64`]) changes every descriptor,
/// which invalidates any stored keypoint database ([`pattern_fingerprint`] tells).
const PATTERN_SEED: u64 = 0x0AB2_2011_5EED_0001;

/// Binary tests per descriptor.
const PAIRS: usize = 256;

/// Harris' k.
const HARRIS_K: f32 = 0.04;

/// Half-width of the Harris window (7 × 7).
const HARRIS_HALF: usize = 3;

/// σ of the Gaussian weights of the Harris window, px. Harris and Stephens weight the window;
/// an unweighted 7 × 7 box (OpenCV's ORB) puts the maximum at a right-angled corner 1–2 px
/// inside it, where the window holds the longest stretch of both edges. With σ = 1.2 it sits
/// on the corner pixel itself, and the window's rim (3 px, weight 0.04) hardly matters.
const HARRIS_SIGMA: f32 = 1.2;

/// Pixels of the Harris window.
const HARRIS_WINDOW: usize = (2 * HARRIS_HALF + 1) * (2 * HARRIS_HALF + 1);

/// Pattern pairs closer than this (level px) are drawn again: after rounding to pixels their
/// two samples would often coincide, and the bit would be noise.
const MIN_PAIR_DISTANCE: f64 = 1.5;

/// The Bresenham circle of radius 3, (dx, dy) clockwise from the top. Indices 0, 4, 8 and 12
/// are the compass points (1, 5, 9, 13 in the paper's numbering).
const CIRCLE: [(isize, isize); 16] = [
    (0, -3),
    (1, -3),
    (2, -2),
    (3, -1),
    (3, 0),
    (3, 1),
    (2, 2),
    (1, 3),
    (0, 3),
    (-1, 3),
    (-2, 2),
    (-3, 1),
    (-3, 0),
    (-3, -1),
    (-2, -2),
    (-1, -3),
];

/// Settings of [`OrbDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbParams {
    /// Pyramid levels, the image itself included (1 to 256).
    pub levels: usize,
    /// Downscale from one level to the next (> 1).
    pub scale_factor: f32,
    /// FAST threshold t, grey levels: a circle pixel counts as brighter above p + t and as
    /// darker below p − t.
    pub fast_threshold: f32,
    /// The most keypoints one [`OrbDetector::detect`] returns.
    pub max_keypoints: usize,
    /// Radius of the orientation and descriptor patch, level px (15: ORB's 31 × 31 patch).
    pub patch_radius: usize,
}

impl Default for OrbParams {
    fn default() -> Self {
        Self {
            levels: 6,
            scale_factor: 1.2,
            fast_threshold: 20.0,
            max_keypoints: 500,
            patch_radius: 15,
        }
    }
}

/// An oriented keypoint with its binary descriptor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint {
    /// Horizontal position, continuous level-0 px (pixel u has its centre at u + 0.5): the
    /// centre of the corner's pixel at its level, scaled to level 0.
    pub x: f32,
    /// Vertical position, continuous level-0 px.
    pub y: f32,
    /// Pyramid level it was found at (0: the image itself).
    pub level: u8,
    /// Patch diameter in level-0 px: (2 · patch_radius + 1) · scale_factor^level.
    pub size: f32,
    /// Orientation, rad in (−π, π]: atan2(m01, m10) of the intensity centroid in image
    /// coordinates (x right, y down, so positive angles turn clockwise on screen).
    pub angle: f32,
    /// Harris response det M − 0.04 (tr M)², M the sum of products of Sobel gradients
    /// (normalised to grey levels per level px) over a 7 × 7 window at its level, weighted by
    /// a Gaussian of σ = 1.2 px (1 at the centre); larger is stronger.
    pub response: f32,
    /// Steered BRIEF: bit i (word i / 64, bit i % 64) is set when the smoothed level image is
    /// darker at the i-th pattern point p than at its partner q. Compare with [`hamming`].
    pub descriptor: [u64; 4],
}

/// Hamming distance of two descriptors: the number of differing bits (0 to 256).
#[inline(always)]
pub fn hamming(a: &[u64; 4], b: &[u64; 4]) -> u32 {
    a.iter().zip(b).map(|(x, y)| (x ^ y).count_ones()).sum()
}

/// Inclusive pixel box [u0, u1, v0, v1].
type PixelBox = [usize; 4];

/// The bounding box of two optional boxes.
fn union(a: Option<PixelBox>, b: Option<PixelBox>) -> Option<PixelBox> {
    match (a, b) {
        (Some(a), Some(b)) => Some([
            a[0].min(b[0]),
            a[1].max(b[1]),
            a[2].min(b[2]),
            a[3].max(b[3]),
        ]),
        (a, None) => a,
        (None, b) => b,
    }
}

/// One pyramid level: its images, its share of the keypoints, and the boxes one `detect`
/// works on (recomputed every call).
#[derive(Debug, Clone)]
struct Level {
    /// Level-0 px per level px, scale_factor^k.
    scale: f64,
    /// The level image (level 0: a copy of the input's needed part).
    image: GrayImage,
    /// `image` blurred (Gaussian, σ = 1 level px): BRIEF's tests compare this, since single
    /// pixels are too noisy.
    smooth: GrayImage,
    /// Scratch of the blur.
    blur_tmp: GrayImage,
    /// Keypoints this level may contribute before others get its unused share.
    quota: usize,
    /// Pixels tested for corners: the region at this level, less the border.
    work: Option<PixelBox>,
    /// Pixels the tests of `work` read: `work` grown by the border (also the blurred part).
    data: Option<PixelBox>,
    /// Pixels of `image` computed: `data` grown by the blur's reach, and what the next level
    /// samples.
    build: Option<PixelBox>,
}

/// A corner that survived non-maximum suppression.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    score: f32,
    level: u8,
    /// Within its level's quota (or picked to fill another level's unused share).
    keep: bool,
    x: u32,
    y: u32,
}

/// Strongest first; ties by level and raster position, so the order (and hence the output) does
/// not depend on the sort algorithm.
fn by_strength(a: &Candidate, b: &Candidate) -> Ordering {
    b.score
        .total_cmp(&a.score)
        .then(a.level.cmp(&b.level))
        .then(a.y.cmp(&b.y))
        .then(a.x.cmp(&b.x))
}

/// Where the bilinear sample for pixel `i` of a level falls in the finer level below (`n`
/// pixels along this axis): the two neighbours and the weight of the second. Pixel centres
/// line up in continuous coordinates, i + 0.5 here being (i + 0.5) · ratio there, so level k
/// pixel i is at (i + 0.5) · scale^k in level 0 exactly.
#[inline]
fn source(i: usize, ratio: f64, n: usize) -> (usize, usize, f32) {
    // Non-negative since ratio ≥ 1.
    let x = (i as f64 + 0.5) * ratio - 0.5;
    let f = x.floor();
    let i0 = f as usize;
    if i0 + 1 >= n {
        (n - 1, n - 1, 0.0)
    } else {
        (i0, i0 + 1, (x - f) as f32)
    }
}

/// ORB detector for images of one size; owns the pyramid and every scratch buffer (a clone
/// has its own).
#[derive(Debug, Clone)]
pub struct OrbDetector {
    params: OrbParams,
    width: u32,
    height: u32,
    /// Pixels kept clear of a level's edge: the patch radius (orientation disc and pattern,
    /// which lies in that disc at every rotation) or the Harris window with its Sobel taps,
    /// whichever is larger, plus one for the rounding of rotated pattern points.
    border: usize,
    levels: Vec<Level>,
    /// Gaussian weights of the Harris window.
    harris_weights: [f32; HARRIS_WINDOW],
    /// Pattern pairs (px, py, qx, qy), level px from the keypoint, within the patch disc.
    pattern: [[f32; 4]; PAIRS],
    /// Half-widths of the patch disc per row offset |dy| (0 to patch_radius).
    disc: Vec<usize>,
    /// Bilinear sources of the columns of the level being resampled (level-0 width).
    columns: Vec<(usize, usize, f32)>,
    /// Sobel gradients (per px) of the current level by pixel index, valid where
    /// `gradient_stamp` equals `stamp`: computed once per pixel however many Harris windows
    /// share it (level-0 size).
    gradients: Vec<[f32; 2]>,
    /// Which level visit computed each entry of `gradients`.
    gradient_stamp: Vec<u32>,
    /// The current level visit, bumped per level and call so that `gradients` never needs
    /// clearing.
    stamp: u32,
    /// FAST corners of the current level, as indices into its image.
    corners: Vec<u32>,
    /// Harris scores of the current level's corners by pixel index, −∞ elsewhere (level-0
    /// size; reset after each level so that it never needs a full clear).
    scores: Vec<f32>,
    /// Corners after non-maximum suppression, all levels, grouped by level.
    candidates: Vec<Candidate>,
    /// Start of each level's group in `candidates`, then its end (levels + 1 entries).
    level_start: Vec<usize>,
}

impl OrbDetector {
    /// A detector for `width` × `height` images. Allocates the pyramid, the sampling pattern
    /// (the same for every detector with the same patch radius) and worst-case scratch, so
    /// that [`Self::detect`] never allocates.
    ///
    /// # Panics
    /// When `params.levels` is not 1 to 256, `scale_factor` is not a finite number above 1 or
    /// `patch_radius` is 0.
    pub fn new(width: u32, height: u32, params: OrbParams) -> Self {
        assert!(
            (1..=256).contains(&params.levels),
            "OrbParams::levels must be 1 to 256, got {}",
            params.levels
        );
        assert!(
            params.scale_factor.is_finite() && params.scale_factor > 1.0,
            "OrbParams::scale_factor must be finite and above 1, got {}",
            params.scale_factor
        );
        assert!(
            params.patch_radius > 0,
            "OrbParams::patch_radius must be positive"
        );
        let r = params.patch_radius;
        let border = r.max(HARRIS_HALF + 1) + 1;
        let s = params.scale_factor as f64;
        let (w, h) = (width as usize, height as usize);

        let mut levels: Vec<Level> = (0..params.levels)
            .map(|k| {
                let scale = s.powi(k as i32);
                // Floor keeps every level's samples inside the one below.
                let (lw, lh) = if k == 0 {
                    (width, height)
                } else {
                    ((w as f64 / scale) as u32, (h as f64 / scale) as u32)
                };
                Level {
                    scale,
                    image: GrayImage::new(lw, lh),
                    smooth: GrayImage::new(lw, lh),
                    blur_tmp: GrayImage::new(lw, lh),
                    quota: 0,
                    work: None,
                    data: None,
                    build: None,
                }
            })
            .collect();

        // Shares in proportion to level area (as ORB distributes them); the rounded
        // cumulative shares telescope, so the quotas add up to max_keypoints exactly.
        let areas: Vec<f64> = levels
            .iter()
            .map(|l| l.image.width as f64 * l.image.height as f64)
            .collect();
        let total: f64 = areas.iter().sum();
        let n = params.max_keypoints as f64;
        let mut cumulative = 0.0;
        let mut given = 0;
        for (level, area) in levels.iter_mut().zip(&areas) {
            cumulative += area;
            let upto = if total > 0.0 {
                (n * cumulative / total).round() as usize
            } else {
                0
            };
            level.quota = upto - given;
            given = upto;
        }

        // Survivors of a strict 3 × 3 non-maximum suppression are never neighbours, so at
        // most one per 2 × 2 block: the candidates' worst case.
        let max_candidates: usize = levels
            .iter()
            .map(|l| (l.image.width as usize).div_ceil(2) * (l.image.height as usize).div_ceil(2))
            .sum();

        let disc = (0..=r)
            .map(|dy| {
                (0..=r)
                    .rev()
                    .find(|dx| dx * dx + dy * dy <= r * r)
                    .unwrap_or(0)
            })
            .collect();

        Self {
            params,
            width,
            height,
            border,
            harris_weights: harris_weights(),
            pattern: sampling_pattern(r),
            disc,
            columns: Vec::with_capacity(w),
            gradients: vec![[0.0; 2]; w * h],
            gradient_stamp: vec![0; w * h],
            stamp: 0,
            corners: Vec::with_capacity(w * h),
            scores: vec![f32::NEG_INFINITY; w * h],
            candidates: Vec::with_capacity(max_candidates),
            level_start: Vec::with_capacity(params.levels + 1),
            levels,
        }
    }

    /// The settings it was made with.
    pub fn params(&self) -> &OrbParams {
        &self.params
    }

    /// Detects keypoints in `image` whose level-0 pixel lies in `region` ([u0, u1, v0, v1],
    /// inclusive; `None`: the whole image; clamped to the image, so an empty or outside box
    /// gives none). Clears `out` and fills it with at most `max_keypoints`, strongest
    /// (largest [`Keypoint::response`]) first. Each level contributes up to its share of
    /// `max_keypoints` (in proportion to its area), and shares a level cannot use go to the
    /// strongest remaining corners of any level.
    ///
    /// Allocation-free apart from `out` growing.
    ///
    /// # Panics
    /// When `image` is not the size the detector was made for.
    pub fn detect(&mut self, image: &GrayImage, region: Option<[u32; 4]>, out: &mut Vec<Keypoint>) {
        assert!(
            image.width == self.width
                && image.height == self.height
                && image.data.len() == self.width as usize * self.height as usize,
            "OrbDetector::detect: a {}×{} image ({} pixels) for a detector made for {}×{}",
            image.width,
            image.height,
            image.data.len(),
            self.width,
            self.height
        );
        out.clear();
        if self.width == 0 || self.height == 0 {
            return;
        }
        let [u0, u1, v0, v1] = region.unwrap_or([0, self.width - 1, 0, self.height - 1]);
        let (u1, v1) = (u1.min(self.width - 1), v1.min(self.height - 1));
        if u0 > u1 || v0 > v1 {
            return;
        }
        self.plan([u0 as usize, u1 as usize, v0 as usize, v1 as usize]);
        self.build_pyramid(image);

        self.candidates.clear();
        self.level_start.clear();
        for k in 0..self.levels.len() {
            self.level_start.push(self.candidates.len());
            self.detect_level(k);
        }
        self.level_start.push(self.candidates.len());
        let n = self.select();

        let r = self.params.patch_radius;
        for c in &self.candidates[..n] {
            let level = &self.levels[c.level as usize];
            let (x, y) = (c.x as usize, c.y as usize);
            let angle = orientation(&level.image, x, y, &self.disc);
            out.push(Keypoint {
                x: ((x as f64 + 0.5) * level.scale) as f32,
                y: ((y as f64 + 0.5) * level.scale) as f32,
                level: c.level,
                size: ((2 * r + 1) as f64 * level.scale) as f32,
                angle,
                response: c.score,
                descriptor: describe(&level.smooth, x, y, angle, &self.pattern),
            });
        }
    }

    /// The boxes of every level for a level-0 `region`: corner tests only where the region is,
    /// and image values only where those tests (and the next level's resampling) read.
    fn plan(&mut self, region: PixelBox) {
        let b = self.border;
        for level in &mut self.levels {
            let (w, h) = (level.image.width as usize, level.image.height as usize);
            level.work = None;
            level.data = None;
            if w < 2 * b + 1 || h < 2 * b + 1 {
                continue;
            }
            // Level pixel i is at level-0 (i + 0.5) · scale, which lies in pixel lo..=hi when
            // lo ≤ (i + 0.5) · scale < hi + 1.
            let scale = level.scale;
            let range = |lo: usize, hi: usize, n: usize| {
                let first = ((lo as f64 / scale - 0.5).ceil().max(0.0) as usize).max(b);
                let last = (((hi + 1) as f64 / scale - 0.5).ceil() as usize).saturating_sub(1);
                let last = last.min(n - 1 - b);
                (first <= last).then_some((first, last))
            };
            if let (Some((x0, x1)), Some((y0, y1))) = (
                range(region[0], region[1], w),
                range(region[2], region[3], h),
            ) {
                level.work = Some([x0, x1, y0, y1]);
                level.data = Some([x0 - b, x1 + b, y0 - b, y1 + b]);
            }
        }
        // Coarse to fine: each level must also cover what the one above samples from it.
        let s = self.params.scale_factor as f64;
        let mut above: Option<PixelBox> = None;
        for level in self.levels.iter_mut().rev() {
            let (w, h) = (level.image.width as usize, level.image.height as usize);
            // The blur reads two pixels beyond what it writes.
            let own = level.data.map(|[x0, x1, y0, y1]| {
                [
                    x0.saturating_sub(2),
                    (x1 + 2).min(w - 1),
                    y0.saturating_sub(2),
                    (y1 + 2).min(h - 1),
                ]
            });
            let sampled = above.map(|[x0, x1, y0, y1]| {
                [
                    source(x0, s, w).0,
                    source(x1, s, w).1,
                    source(y0, s, h).0,
                    source(y1, s, h).1,
                ]
            });
            level.build = union(own, sampled);
            above = level.build;
        }
    }

    /// Fills each level's `build` box (level 0 copied, each further level resampled
    /// bilinearly from the one below: one scale_factor step at a time, the 2 × 2 bilinear
    /// support about covers the 1.2 × 1.2 pixels a new pixel spans, so the levels stay nearly
    /// free of aliasing without a separate prefilter) and blurs its `data` box.
    fn build_pyramid(&mut self, image: &GrayImage) {
        let s = self.params.scale_factor as f64;
        if let Some([x0, x1, y0, y1]) = self.levels[0].build {
            let w = self.width as usize;
            let dst = &mut self.levels[0].image.data;
            for y in y0..=y1 {
                let row = y * w;
                dst[row + x0..=row + x1].copy_from_slice(&image.data[row + x0..=row + x1]);
            }
        }
        for k in 1..self.levels.len() {
            let (finer, coarser) = self.levels.split_at_mut(k);
            let (src, dst) = (&finer[k - 1].image, &mut coarser[0]);
            let Some([x0, x1, y0, y1]) = dst.build else {
                continue;
            };
            let (sw, sh) = (src.width as usize, src.height as usize);
            let dw = dst.image.width as usize;
            // The columns' sources once per level rather than once per pixel.
            self.columns.clear();
            self.columns.extend((x0..=x1).map(|x| source(x, s, sw)));
            for y in y0..=y1 {
                let (r0, r1, fy) = source(y, s, sh);
                let (top, bottom) = (
                    &src.data[r0 * sw..(r0 + 1) * sw],
                    &src.data[r1 * sw..(r1 + 1) * sw],
                );
                let row = &mut dst.image.data[y * dw + x0..=y * dw + x1];
                for (value, &(c0, c1, fx)) in row.iter_mut().zip(&self.columns) {
                    let t = top[c0] + fx * (top[c1] - top[c0]);
                    let b = bottom[c0] + fx * (bottom[c1] - bottom[c0]);
                    *value = t + fy * (b - t);
                }
            }
        }
        for level in &mut self.levels {
            if let Some(data) = level.data {
                level
                    .image
                    .blur_region_into(&mut level.blur_tmp, &mut level.smooth, data);
            }
        }
    }

    /// FAST-9 corners of level `k`'s work box, scored by Harris and thinned by 3 × 3
    /// non-maximum suppression into `candidates`.
    fn detect_level(&mut self, k: usize) {
        let level = &self.levels[k];
        let Some([x0, x1, y0, y1]) = level.work else {
            return;
        };
        let image = &level.image;
        let w = image.width as usize;
        let d = &image.data;
        let offsets = CIRCLE.map(|(dx, dy)| dy * w as isize + dx);
        let t = self.params.fast_threshold;

        self.corners.clear();
        for y in y0..=y1 {
            for x in x0..=x1 {
                let i = y * w + x;
                if is_fast_corner(d, i, &offsets, t) {
                    self.corners.push(i as u32);
                }
            }
        }
        self.stamp = match self.stamp.checked_add(1) {
            Some(stamp) => stamp,
            None => {
                // After 2³² level visits: start the stamps again.
                self.gradient_stamp.fill(0);
                1
            }
        };
        for &i in &self.corners {
            let i = i as usize;
            let mut m = [0.0f32; 3];
            let mut weight = self.harris_weights.iter();
            for v in i / w - HARRIS_HALF..=i / w + HARRIS_HALF {
                for u in i % w - HARRIS_HALF..=i % w + HARRIS_HALF {
                    let j = v * w + u;
                    if self.gradient_stamp[j] != self.stamp {
                        let (gx, gy) = image.sobel(u as i64, v as i64);
                        // Sobel's gain is 8 on a unit ramp.
                        self.gradients[j] = [gx * 0.125, gy * 0.125];
                        self.gradient_stamp[j] = self.stamp;
                    }
                    let [gx, gy] = self.gradients[j];
                    let c = weight.next().copied().unwrap_or(0.0);
                    m[0] += c * gx * gx;
                    m[1] += c * gy * gy;
                    m[2] += c * gx * gy;
                }
            }
            self.scores[i] = harris_response(m);
        }
        // Strictly above the earlier neighbours in raster order and at least the later ones:
        // of a plateau exactly one survives, and survivors are never neighbours. Non-corners
        // hold −∞.
        let scores = &self.scores;
        for &i in &self.corners {
            let i = i as usize;
            let s = scores[i];
            let earlier = [i - w - 1, i - w, i - w + 1, i - 1];
            let later = [i + 1, i + w - 1, i + w, i + w + 1];
            if earlier.iter().all(|&j| s > scores[j]) && later.iter().all(|&j| s >= scores[j]) {
                self.candidates.push(Candidate {
                    score: s,
                    level: k as u8,
                    keep: false,
                    x: (i % w) as u32,
                    y: (i / w) as u32,
                });
            }
        }
        for &i in &self.corners {
            self.scores[i as usize] = f32::NEG_INFINITY;
        }
    }

    /// Orders `candidates` so that the chosen ones come first, strongest first, and returns
    /// how many were chosen: each level's strongest up to its quota, then (when levels fell
    /// short) the strongest of the rest up to max_keypoints.
    fn select(&mut self) -> usize {
        let mut kept = 0;
        for k in 0..self.levels.len() {
            let group = &mut self.candidates[self.level_start[k]..self.level_start[k + 1]];
            let quota = self.levels[k].quota.min(group.len());
            if quota == 0 {
                continue;
            }
            if quota < group.len() {
                group.select_nth_unstable_by(quota - 1, by_strength);
            }
            for c in &mut group[..quota] {
                c.keep = true;
            }
            kept += quota;
        }
        let n = self.params.max_keypoints.min(self.candidates.len());
        if n == 0 {
            return 0;
        }
        // Kept ones first, then the strongest others fill any shortfall.
        let chosen_first =
            |a: &Candidate, b: &Candidate| b.keep.cmp(&a.keep).then_with(|| by_strength(a, b));
        debug_assert!(kept <= n);
        if n < self.candidates.len() {
            self.candidates.select_nth_unstable_by(n - 1, chosen_first);
        }
        self.candidates[..n].sort_unstable_by(by_strength);
        n
    }
}

/// FAST-9: whether 9 contiguous pixels of the radius-3 circle around pixel `i` are all
/// brighter than its value + t or all darker than its value − t.
#[inline]
fn is_fast_corner(d: &[f32], i: usize, offsets: &[isize; 16], t: f32) -> bool {
    let p = d[i];
    let (bright, dark) = (p + t, p - t);
    let at = |k: usize| d[i.wrapping_add_signed(offsets[k])];
    // Quick rejection on the compass points (1, 5, 9, 13 in the paper's numbering). Any 9
    // contiguous circle pixels include the top or the bottom one, which rejects most pixels
    // with two reads; they also include two neighbouring compass points, which must agree.
    let (top, bottom) = (at(0), at(8));
    let outside = |v: f32| v > bright || v < dark;
    if !outside(top) && !outside(bottom) {
        return false;
    }
    let compass = [top, at(4), bottom, at(12)];
    let (mut b4, mut d4) = (0u32, 0u32);
    for (j, &v) in compass.iter().enumerate() {
        b4 |= ((v > bright) as u32) << j;
        d4 |= ((v < dark) as u32) << j;
    }
    // Some compass point and its clockwise neighbour both set.
    let pair = |m: u32| m & (m >> 1 | (m & 1) << 3) != 0;
    let (maybe_bright, maybe_dark) = (pair(b4), pair(d4));
    if !maybe_bright && !maybe_dark {
        return false;
    }
    let (mut b, mut k) = (0u32, 0u32);
    for j in 0..16 {
        let v = at(j);
        b |= ((v > bright) as u32) << j;
        k |= ((v < dark) as u32) << j;
    }
    (maybe_bright && has_arc9(b)) || (maybe_dark && has_arc9(k))
}

/// Whether the 16-bit circular mask has 9 contiguous set bits (wrapping around).
#[inline]
fn has_arc9(m: u32) -> bool {
    // Doubled, a wrapping run is an ordinary one; after 8 shifted ANDs bit j survives only
    // when bits j to j + 8 were all set.
    let mut x = m | m << 16;
    for _ in 0..8 {
        x &= x >> 1;
    }
    x != 0
}

/// The Gaussian weights of the Harris window, row-major, 1 at the centre.
fn harris_weights() -> [f32; HARRIS_WINDOW] {
    let n = 2 * HARRIS_HALF + 1;
    std::array::from_fn(|i| {
        let (dx, dy) = (
            (i % n) as f32 - HARRIS_HALF as f32,
            (i / n) as f32 - HARRIS_HALF as f32,
        );
        (-(dx * dx + dy * dy) / (2.0 * HARRIS_SIGMA * HARRIS_SIGMA)).exp()
    })
}

/// Harris response of the weighted structure tensor [Σ gx², Σ gy², Σ gx gy].
fn harris_response([sxx, syy, sxy]: [f32; 3]) -> f32 {
    let trace = sxx + syy;
    sxx * syy - sxy * sxy - HARRIS_K * trace * trace
}

/// Intensity-centroid orientation at (x, y): atan2(m01, m10) over the disc whose row
/// half-widths are `disc`. The disc is symmetric under quarter turns, so a quarter-turned
/// image gives the angle plus a quarter turn.
fn orientation(image: &GrayImage, x: usize, y: usize, disc: &[usize]) -> f32 {
    let w = image.width as usize;
    let r = disc.len() - 1;
    let (mut m10, mut m01) = (0.0f64, 0.0f64);
    for (j, v) in (y - r..=y + r).enumerate() {
        let dy = j as f64 - r as f64;
        let half = disc[j.abs_diff(r)];
        let row = &image.data[v * w + x - half..=v * w + x + half];
        let (mut sum, mut moment) = (0.0f64, 0.0f64);
        for (m, &value) in row.iter().enumerate() {
            sum += value as f64;
            moment += (m as f64 - half as f64) * value as f64;
        }
        m10 += moment;
        m01 += dy * sum;
    }
    m01.atan2(m10) as f32
}

/// Steered BRIEF at (x, y) of the smoothed level image: the pattern rotated by `angle`, each
/// point rounded to the nearest pixel.
fn describe(
    smooth: &GrayImage,
    x: usize,
    y: usize,
    angle: f32,
    pattern: &[[f32; 4]; PAIRS],
) -> [u64; 4] {
    let (sin, cos) = angle.sin_cos();
    let w = smooth.width as isize;
    let centre = (y * smooth.width as usize + x) as isize;
    // The pattern lies in the patch disc, so any rotation stays inside the border.
    let at = |px: f32, py: f32| {
        let u = (cos * px - sin * py).round() as isize;
        let v = (sin * px + cos * py).round() as isize;
        smooth.data[(centre + v * w + u) as usize]
    };
    let mut d = [0u64; 4];
    for (i, &[px, py, qx, qy]) in pattern.iter().enumerate() {
        if at(px, py) < at(qx, qy) {
            d[i / 64] |= 1 << (i % 64);
        }
    }
    d
}

/// The BRIEF pairs: both points of each pair isotropic Gaussian (σ = r / 2.5, Box–Muller)
/// about the keypoint, pulled onto the disc of radius r when outside it (so every rotation of
/// the pattern stays within r), from a fixed seed.
fn sampling_pattern(r: usize) -> [[f32; 4]; PAIRS] {
    let mut rng = SplitMix64(PATTERN_SEED);
    let r = r as f64;
    let sigma = r / 2.5;
    let mut point = || {
        // 1 − u is in (0, 1], so the logarithm is finite.
        let u: f64 = 1.0 - rng.unit();
        let phi = TAU * rng.unit();
        let rho = (-2.0 * u.ln()).sqrt() * sigma;
        let rho = rho.min(r);
        (rho * phi.cos(), rho * phi.sin())
    };
    let mut pattern = [[0.0; 4]; PAIRS];
    for pair in &mut pattern {
        *pair = loop {
            let ((px, py), (qx, qy)) = (point(), point());
            if (px - qx).hypot(py - qy) >= MIN_PAIR_DISTANCE {
                break [px as f32, py as f32, qx as f32, qy as f32];
            }
        };
    }
    pattern
}

/// A fingerprint of the descriptor for a patch radius: FNV-1a of the comparison pattern's
/// bits. A keypoint database records it, so that descriptors of another pattern are refused
/// rather than silently mismatched.
pub fn pattern_fingerprint(patch_radius: usize) -> u64 {
    sampling_pattern(patch_radius)
        .iter()
        .flatten()
        .flat_map(|x| x.to_bits().to_le_bytes())
        .fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
        })
}

/// SplitMix64 (Steele, Lea & Flood 2014): the pattern's generator, written out so that the
/// pattern, and with it every stored descriptor, cannot change with a dependency's version
/// (rand does not promise `SmallRng`'s stream).
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1), 53 bits.
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::SmallRng;
    use rand::{Rng, SeedableRng};
    use std::f32::consts::{FRAC_PI_2, PI};

    const DARK: f32 = 50.0;
    const BRIGHT: f32 = 200.0;

    fn detect(image: &GrayImage, params: OrbParams, region: Option<[u32; 4]>) -> Vec<Keypoint> {
        let mut detector = OrbDetector::new(image.width, image.height, params);
        let mut out = Vec::new();
        detector.detect(image, region, &mut out);
        out
    }

    /// DARK with BRIGHT axis-aligned squares, each (x0, y0, side): pixels x0..x0 + side.
    fn squares(w: u32, h: u32, boxes: &[(u32, u32, u32)]) -> GrayImage {
        let mut g = GrayImage::new(w, h);
        g.data.fill(DARK);
        for &(x0, y0, side) in boxes {
            for v in y0..y0 + side {
                for u in x0..x0 + side {
                    g.data[(v * w + u) as usize] = BRIGHT;
                }
            }
        }
        g
    }

    /// Distance from (x, y) to the outline of the box [x0, x1] × [y0, y1].
    fn outline_distance(x: f32, y: f32, [x0, x1, y0, y1]: [f32; 4]) -> f32 {
        if (x0..=x1).contains(&x) && (y0..=y1).contains(&y) {
            (x - x0).min(x1 - x).min(y - y0).min(y1 - y)
        } else {
            let dx = (x0 - x).max(x - x1).max(0.0);
            let dy = (y0 - y).max(y - y1).max(0.0);
            dx.hypot(dy)
        }
    }

    /// A convex polygon (vertices counter-clockwise on screen, i.e. with increasing angle in
    /// image coordinates) of one grey level.
    struct Shape {
        vertices: Vec<[f64; 2]>,
        value: f64,
    }

    impl Shape {
        fn contains(&self, p: [f64; 2]) -> bool {
            let n = self.vertices.len();
            (0..n).all(|i| {
                let (a, b) = (self.vertices[i], self.vertices[(i + 1) % n]);
                (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]) >= 0.0
            })
        }
    }

    /// A seeded clutter of convex polygons (3 to 6 sides, 5 to 16 px across) with centres in
    /// [lo, hi]², grey levels far from the background and from each other's neighbours.
    fn scene(seed: u64, lo: f64, hi: f64, count: usize) -> Vec<Shape> {
        let mut rng = SmallRng::seed_from_u64(seed);
        (0..count)
            .map(|_| {
                let c = [rng.random_range(lo..hi), rng.random_range(lo..hi)];
                let sides = rng.random_range(3..=6);
                let mut angles: Vec<f64> = (0..sides).map(|_| rng.random_range(0.0..TAU)).collect();
                angles.sort_by(f64::total_cmp);
                // On an ellipse and in angle order: convex, counter-clockwise.
                let (rx, ry) = (rng.random_range(5.0..16.0), rng.random_range(5.0..16.0));
                let (sin, cos) = rng.random_range(0.0..TAU).sin_cos();
                let vertices = angles
                    .iter()
                    .map(|a| {
                        let (ex, ey) = (rx * a.cos(), ry * a.sin());
                        [c[0] + cos * ex - sin * ey, c[1] + sin * ex + cos * ey]
                    })
                    .collect();
                let value = if rng.random::<bool>() {
                    rng.random_range(170.0..240.0)
                } else {
                    rng.random_range(10.0..70.0)
                };
                Shape { vertices, value }
            })
            .collect()
    }

    /// `shapes` over a background of 120, seen at `zoom` (image px per scene px), 4 × 4
    /// supersamples per pixel, plus seeded uniform noise of ±4 grey levels per pixel (so that
    /// flat areas do not make BRIEF's equal comparisons all zeros, as camera noise would not).
    fn render(shapes: &[Shape], w: u32, h: u32, zoom: f64, noise_seed: u64) -> GrayImage {
        let mut noise = SmallRng::seed_from_u64(noise_seed);
        let mut g = GrayImage::new(w, h);
        for v in 0..h {
            for u in 0..w {
                let mut sum = 0.0;
                for j in 0..4 {
                    for i in 0..4 {
                        let p = [
                            (u as f64 + (i as f64 + 0.5) / 4.0) / zoom,
                            (v as f64 + (j as f64 + 0.5) / 4.0) / zoom,
                        ];
                        let hit = shapes.iter().rev().find(|s| s.contains(p));
                        sum += hit.map_or(120.0, |s| s.value);
                    }
                }
                let n: f64 = noise.random_range(-4.0..4.0);
                g.data[(v * w + u) as usize] = (sum / 16.0 + n) as f32;
            }
        }
        g
    }

    /// The image turned a quarter: R(x', y') = I(y', H − 1 − x'), so a point at continuous
    /// (x, y) moves to (H − y, x) and directions turn by +90° in image coordinates.
    fn quarter_turn(g: &GrayImage) -> GrayImage {
        let (w, h) = (g.width, g.height);
        let mut r = GrayImage::new(h, w);
        for y in 0..w {
            for x in 0..h {
                r.data[(y * h + x) as usize] = g.data[((h - 1 - x) * w + y) as usize];
            }
        }
        r
    }

    fn median(v: &mut [u32]) -> u32 {
        v.sort_unstable();
        v[v.len() / 2]
    }

    fn wrap(a: f32) -> f32 {
        (a + PI).rem_euclid(2.0 * PI) - PI
    }

    fn capacities(d: &OrbDetector) -> Vec<usize> {
        let mut c = vec![
            d.levels.capacity(),
            d.disc.capacity(),
            d.corners.capacity(),
            d.scores.capacity(),
            d.candidates.capacity(),
            d.level_start.capacity(),
        ];
        for l in &d.levels {
            c.extend([
                l.image.data.capacity(),
                l.smooth.data.capacity(),
                l.blur_tmp.data.capacity(),
            ]);
        }
        c
    }

    #[test]
    fn hamming_counts_differing_bits() {
        assert_eq!(hamming(&[0; 4], &[0; 4]), 0);
        assert_eq!(hamming(&[0; 4], &[u64::MAX; 4]), 256);
        assert_eq!(hamming(&[1, 0, 0, 0], &[3, 0, 0, 0]), 1);
        assert_eq!(
            hamming(&[0xF0, 0, 1 << 63, 0], &[0x0F, 0, 0, 0xFF00]),
            8 + 1 + 8
        );
        let a = [0x0123_4567_89AB_CDEF, 7, 0, u64::MAX];
        assert_eq!(hamming(&a, &a), 0);
    }

    #[test]
    fn arcs_of_nine_wrap_around() {
        assert!(has_arc9(0x01FF));
        assert!(!has_arc9(0x00FF));
        assert!(!has_arc9(0xF00F), "8 across the wrap");
        assert!(has_arc9(0xF01F), "9 across the wrap");
        assert!(!has_arc9(0xAAAA));
        assert!(has_arc9(0xFFFF));
    }

    #[test]
    fn pattern_is_fixed_and_inside_the_patch() {
        let r = 15.0;
        let a = sampling_pattern(15);
        assert_eq!(a, sampling_pattern(15));
        for &[px, py, qx, qy] in &a {
            assert!(px.hypot(py) <= r + 1e-4 && qx.hypot(qy) <= r + 1e-4);
            assert!((px - qx).hypot(py - qy) >= MIN_PAIR_DISTANCE as f32 - 1e-4);
        }
        // Roughly σ = r / 2.5 per coordinate (the clamp barely matters at 2.5 σ).
        let n = (4 * PAIRS) as f32;
        let var = a.iter().flatten().map(|c| c * c).sum::<f32>() / n;
        assert!((var.sqrt() - 6.0).abs() < 0.6, "σ {}", var.sqrt());
    }

    #[test]
    fn corners_of_a_square() {
        let image = squares(160, 160, &[(60, 60, 40)]);
        let found = detect(&image, OrbParams::default(), None);
        assert!(!found.is_empty());
        for (cx, cy) in [(60.0, 60.0), (100.0, 60.0), (60.0, 100.0), (100.0, 100.0)] {
            let nearest = found
                .iter()
                .map(|k| (k.x - cx).hypot(k.y - cy))
                .fold(f32::INFINITY, f32::min);
            assert!(
                nearest < 2.0,
                "corner ({cx}, {cy}): nearest keypoint {nearest} px away"
            );
        }
        for k in &found {
            let d = outline_distance(k.x, k.y, [60.0, 100.0, 60.0, 100.0]);
            assert!(d <= 4.0, "{k:?} is {d} px from the outline");
            let size = 31.0 * 1.2f32.powi(k.level as i32);
            assert!((k.size - size).abs() < 1e-4 * size, "{k:?}");
        }
    }

    #[test]
    fn flat_image_has_no_keypoints() {
        let mut image = GrayImage::new(200, 150);
        image.data.fill(123.0);
        assert!(detect(&image, OrbParams::default(), None).is_empty());
        // A gentle ramp has no corners either.
        for (i, p) in image.data.iter_mut().enumerate() {
            *p = (i % 200) as f32 * 0.5;
        }
        assert!(detect(&image, OrbParams::default(), None).is_empty());
    }

    #[test]
    fn region_limits_the_keypoints() {
        let image = squares(240, 160, &[(30, 40, 40), (150, 40, 40)]);
        let mut detector = OrbDetector::new(240, 160, OrbParams::default());
        let mut out = Vec::new();
        detector.detect(&image, None, &mut out);
        assert!(out.iter().any(|k| k.x < 110.0) && out.iter().any(|k| k.x > 130.0));

        let inside = |k: &Keypoint, [u0, u1, v0, v1]: [u32; 4]| {
            let (u, v) = (k.x.floor() as u32, k.y.floor() as u32);
            (u0..=u1).contains(&u) && (v0..=v1).contains(&v)
        };
        // The left half; the left square's left edge (its two left corners); the right half,
        // the box running past the image (clamped).
        for region in [[0, 110, 0, 159], [20, 50, 30, 90], [140, 400, 0, 400]] {
            detector.detect(&image, Some(region), &mut out);
            assert!(out.len() >= 2, "{region:?}: {} keypoints", out.len());
            assert!(out.iter().all(|k| inside(k, region)), "{region:?}: {out:?}");
        }
        detector.detect(&image, Some([20, 50, 30, 90]), &mut out);
        // The corners inside the box are still found.
        for (cx, cy) in [(30.0, 40.0), (30.0, 80.0)] {
            assert!(
                out.iter().any(|k| (k.x - cx).hypot(k.y - cy) < 2.0),
                "({cx}, {cy})"
            );
        }
        // A box of background, and an empty box.
        for region in [[90, 130, 0, 159], [50, 40, 0, 159]] {
            detector.detect(&image, Some(region), &mut out);
            assert!(out.is_empty(), "{region:?}: {out:?}");
        }
    }

    #[test]
    fn descriptors_survive_a_quarter_turn() {
        let shapes = scene(11, 30.0, 170.0, 30);
        let image = render(&shapes, 200, 200, 1.0, 1);
        let turned = quarter_turn(&image);
        let params = OrbParams::default();
        let (a, b) = (detect(&image, params, None), detect(&turned, params, None));
        assert!(a.len() > 50, "{} keypoints", a.len());

        let h = image.height as f32;
        let mut same = Vec::new();
        let mut other = Vec::new();
        let mut turns = Vec::new();
        let mut level0 = 0;
        for ka in &a {
            let (x, y) = (h - ka.y, ka.x);
            let tolerance = 0.75 * ka.size / 31.0 + 0.25;
            let nearest = b
                .iter()
                .filter(|kb| kb.level == ka.level)
                .map(|kb| ((kb.x - x).hypot(kb.y - y), kb))
                .min_by(|p, q| p.0.total_cmp(&q.0));
            if let Some((d, kb)) = nearest.filter(|(d, _)| *d < tolerance) {
                same.push(hamming(&ka.descriptor, &kb.descriptor));
                turns.push(wrap(kb.angle - ka.angle - FRAC_PI_2).abs().to_degrees());
                if ka.level == 0 {
                    level0 += 1;
                    assert!(d < 1e-3, "level 0 positions map exactly: {d}");
                }
            }
            for kb in &b {
                if (kb.x - x).hypot(kb.y - y) > 30.0 {
                    other.push(hamming(&ka.descriptor, &kb.descriptor));
                }
            }
        }
        assert!(
            same.len() >= a.len() / 2 && level0 >= 20,
            "{} of {} paired ({level0} at level 0)",
            same.len(),
            a.len()
        );
        let (m_same, m_other) = (median(&mut same), median(&mut other));
        let within = turns.iter().filter(|&&t| t < 10.0).count();
        eprintln!(
            "quarter turn: {} pairs, median Hamming {m_same} vs {m_other}, {within} turned by 90 ± 10°",
            same.len()
        );
        assert!(
            m_same < 40,
            "median Hamming of corresponding keypoints {m_same}"
        );
        assert!(
            (90..=156).contains(&m_other),
            "median Hamming of others {m_other}"
        );
        // Steered BRIEF's bits correlate (the ORB paper's reason for learning rBRIEF), so
        // unrelated keypoints differ in fewer than half the bits: ~110 here.
        assert!(4 * m_same < m_other);
        turns.sort_by(f32::total_cmp);
        assert!(
            turns[turns.len() / 2] < 2.0,
            "median orientation error {}°",
            turns[turns.len() / 2]
        );
        assert!(
            within * 10 >= turns.len() * 9,
            "{within} of {} turned by 90 ± 10°",
            turns.len()
        );
    }

    #[test]
    fn descriptors_match_across_scale() {
        let shapes = scene(23, 40.0, 200.0, 40);
        let params = OrbParams::default();
        let base = detect(&render(&shapes, 240, 240, 1.0, 2), params, None);
        assert!(base.len() > 50, "{} keypoints", base.len());
        for zoom in [1.2f32, 1.44] {
            let n = (240.0 * zoom).round() as u32;
            let zoomed = detect(&render(&shapes, n, n, zoom as f64, 3), params, None);
            let (mut truth, mut correct, mut confident, mut confident_correct) = (0, 0, 0, 0);
            for kz in &zoomed {
                let tolerance = 2.0 + 0.06 * kz.size;
                let near =
                    |kb: &Keypoint| (kb.x * zoom - kz.x).hypot(kb.y * zoom - kz.y) < tolerance;
                if !base.iter().any(near) {
                    continue;
                }
                truth += 1;
                let best = base
                    .iter()
                    .min_by_key(|kb| hamming(&kb.descriptor, &kz.descriptor))
                    .unwrap();
                let ok = near(best);
                correct += ok as usize;
                if hamming(&best.descriptor, &kz.descriptor) < 40 {
                    confident += 1;
                    confident_correct += ok as usize;
                }
            }
            eprintln!(
                "zoom {zoom}: {} keypoints, {truth} with a counterpart, {correct} best-matched to it; {confident_correct} of {confident} under 40 right",
                zoomed.len()
            );
            // A wrong best match is right by chance with odds of a few in 500.
            assert!(
                truth >= 100,
                "zoom {zoom}: {truth} keypoints with a counterpart"
            );
            assert!(
                2 * correct >= truth,
                "zoom {zoom}: {correct} of {truth} best matches right"
            );
            assert!(
                confident >= 100 && 4 * confident_correct >= 3 * confident,
                "zoom {zoom}: {confident_correct} of {confident}"
            );
        }
    }

    #[test]
    fn detection_is_deterministic_and_does_not_grow_buffers() {
        let shapes = scene(5, 20.0, 300.0, 150);
        let image = render(&shapes, 320, 320, 1.0, 4);
        for max_keypoints in [500, 60] {
            let params = OrbParams {
                max_keypoints,
                ..OrbParams::default()
            };
            let mut detector = OrbDetector::new(320, 320, params);
            assert_eq!(detector.params(), &params);
            let before = capacities(&detector);
            let (mut first, mut second) = (Vec::new(), Vec::new());
            detector.detect(&image, None, &mut first);
            let after = capacities(&detector);
            detector.detect(&image, None, &mut second);
            assert_eq!(first, second);
            assert_eq!(before, after, "the first call grew a buffer");
            assert_eq!(
                after,
                capacities(&detector),
                "the second call grew a buffer"
            );
            assert!(
                first.len() <= max_keypoints && first.len() >= max_keypoints / 2,
                "{}",
                first.len()
            );
            assert!(first.windows(2).all(|p| p[0].response >= p[1].response));
            // Several levels contribute.
            assert!(first.iter().any(|k| k.level >= 2), "{first:?}");
            // A region call in between leaves the full-image answer unchanged.
            detector.detect(&image, Some([100, 200, 50, 150]), &mut second);
            detector.detect(&image, None, &mut second);
            assert_eq!(first, second);
        }
    }

    #[test]
    #[should_panic(expected = "detector made for 64×64")]
    fn wrong_size_panics() {
        let mut detector = OrbDetector::new(64, 64, OrbParams::default());
        detector.detect(&GrayImage::new(64, 48), None, &mut Vec::new());
    }
}
