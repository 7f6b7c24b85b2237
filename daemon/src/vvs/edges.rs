//! Canny edges with their orientation (paper C, Section III-C.1: the image edges the rendered
//! model's edges are matched against).

use super::GrayImage;

/// Orientation bins over [0, π): edge directions are compared modulo π, since the contrast
/// of a robot's outline against the background can have either sign.
pub const ORIENTATION_BINS: usize = 8;

/// Canny thresholds on the Sobel gradient magnitude of the blurred image (grey levels 0–255;
/// the Sobel kernel gains 4×, so 40 is a step of about 10 grey levels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CannyParams {
    /// Pixels above this start an edge.
    pub high: f32,
    /// Pixels above this continue one.
    pub low: f32,
}

impl Default for CannyParams {
    fn default() -> Self {
        Self {
            high: 60.0,
            low: 25.0,
        }
    }
}

/// tan(k·π/8) for k = 1, 2, 3: the bin boundaries in the first quadrant.
const TAN_BOUNDS: [f32; 3] = [0.414_213_57, 1.0, 2.414_213_6];

/// The orientation bin (angle modulo π, in π/8 steps) of a gradient (gx, gy), by comparing
/// slopes rather than calling atan2.
#[inline]
pub fn orientation_bin(gx: f32, gy: f32) -> u8 {
    // Fold into the upper half-plane: angle in [0, π].
    let (x, y) = if gy < 0.0 || (gy == 0.0 && gx < 0.0) {
        (-gx, -gy)
    } else {
        (gx, gy)
    };
    let ax = x.abs();
    if ax == 0.0 {
        return if y == 0.0 { 0 } else { 4 };
    }
    // Bins within the quadrant: how many boundaries the slope y/|x| reaches.
    let k = TAN_BOUNDS.iter().filter(|&&t| y >= t * ax).count() as u8;
    // The second quadrant mirrors the first (angle π − α).
    if x > 0.0 { k } else { 7 - k }
}

/// The channels' mean structure tensor (Σgx², Σgy², Σgx·gy)/3 of Sobel gradients at interior
/// pixel `i` of row-major images `w` wide.
#[inline(always)]
fn interior_tensor(channels: &[&[f32]; 3], i: usize, w: usize) -> (f32, f32, f32) {
    let (mut a, mut b, mut c) = (0.0f32, 0.0f32, 0.0f32);
    for d in channels {
        let gx = (d[i + 1 - w] + 2.0 * d[i + 1] + d[i + 1 + w])
            - (d[i - 1 - w] + 2.0 * d[i - 1] + d[i - 1 + w]);
        let gy = (d[i + w - 1] + 2.0 * d[i + w] + d[i + w + 1])
            - (d[i - w - 1] + 2.0 * d[i - w] + d[i - w + 1]);
        a += gx * gx;
        b += gy * gy;
        c += gx * gy;
    }
    (a / 3.0, b / 3.0, c / 3.0)
}

/// [`interior_tensor`] at any pixel, the border clamped.
fn border_tensor(channels: &[GrayImage; 3], u: i64, v: i64) -> (f32, f32, f32) {
    let (mut a, mut b, mut c) = (0.0f32, 0.0f32, 0.0f32);
    for ch in channels {
        let (gx, gy) = ch.sobel(u, v);
        a += gx * gx;
        b += gy * gy;
        c += gx * gy;
    }
    (a / 3.0, b / 3.0, c / 3.0)
}

/// The larger eigenvalue of the symmetric 2×2 tensor [[a, c], [c, b]].
#[inline(always)]
fn largest_eigenvalue((a, b, c): (f32, f32, f32)) -> f32 {
    let half_diff = 0.5 * (a - b);
    0.5 * (a + b) + (half_diff * half_diff + c * c).sqrt()
}

/// Edge pixels with orientation bins, and the scratch buffers of the detector.
#[derive(Debug, Clone)]
pub struct EdgeMap {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Per pixel: 0 for no edge, else the gradient orientation bin + 1.
    pub bins: Vec<u8>,
    /// Per edge pixel: the sub-pixel position of the gradient maximum relative to the pixel
    /// centre (a parabola through the magnitudes across the edge), px.
    pub subpixel: Vec<[f32; 2]>,
    blurred: GrayImage,
    tmp: GrayImage,
    /// The blurred colour channels of [`Self::detect_colour`].
    blurred_rgb: [GrayImage; 3],
    /// One row of the structure tensor's three entries.
    tensor_rows: [Vec<f32>; 3],
    magnitude: Vec<f32>,
    direction: Vec<u8>,
    stack: Vec<u32>,
}

impl EdgeMap {
    /// Buffers for `width`×`height` images, allocated once.
    pub fn new(width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        Self {
            width,
            height,
            bins: vec![0; n],
            subpixel: vec![[0.0; 2]; n],
            blurred: GrayImage::new(width, height),
            tmp: GrayImage::new(width, height),
            blurred_rgb: std::array::from_fn(|_| GrayImage::new(width, height)),
            tensor_rows: std::array::from_fn(|_| vec![0.0; width as usize]),
            magnitude: vec![0.0; n],
            direction: vec![0; n],
            stack: Vec::with_capacity(n),
        }
    }

    /// Number of edge pixels.
    pub fn count(&self) -> usize {
        self.bins.iter().filter(|&&b| b != 0).count()
    }

    /// Canny: blur, Sobel, non-maximum suppression across the edge, hysteresis.
    pub fn detect(&mut self, image: &GrayImage, params: CannyParams) {
        assert_eq!((image.width, image.height), (self.width, self.height));
        image.blur_into(&mut self.tmp, &mut self.blurred);
        let (w, h) = (self.width as i64, self.height as i64);
        for v in 0..h {
            for u in 0..w {
                let (gx, gy) = self.blurred.sobel(u, v);
                let i = (v * w + u) as usize;
                let m = (gx * gx + gy * gy).sqrt();
                self.magnitude[i] = m;
                // Orientation only where an edge can be (flat pixels are most of a frame).
                if m >= params.low {
                    self.direction[i] = orientation_bin(gx, gy);
                }
            }
        }
        let full = [0, self.width as usize - 1, 0, self.height as usize - 1];
        self.suppress_and_link(params, full);
    }

    /// Canny on a colour image (the three channels, same size): the gradient is the
    /// strongest direction of the channels' structure tensor (Di Zenzo, 1986), scaled so that
    /// a grey image gives the same magnitudes as [`Self::detect`] on it.
    ///
    /// Why colour: a shaded cylinder's limb can have the luma of the background behind it
    /// (a dark orange link against grey), and a luma detector then puts the edge on the
    /// shading ramp pixels inside the outline, a bias every edge of the link shares. The
    /// chroma step at the outline stays strong.
    pub fn detect_colour(&mut self, channels: [&GrayImage; 3], params: CannyParams) {
        let full = [0, self.width - 1, 0, self.height - 1];
        self.detect_colour_in(channels, params, full);
    }

    /// [`Self::detect_colour`] within `region` only (`[u0, u1, v0, v1]`, inclusive, clamped to
    /// the image); no edges outside it. The tracker looks for edges only round the rendered
    /// robot (where its distance transforms are), a fraction of the frame.
    pub fn detect_colour_in(
        &mut self,
        channels: [&GrayImage; 3],
        params: CannyParams,
        region: [u32; 4],
    ) {
        for c in channels {
            assert_eq!((c.width, c.height), (self.width, self.height));
        }
        let (w, h) = (self.width as usize, self.height as usize);
        let [u0, u1, v0, v1] = [
            (region[0] as usize).min(w - 1),
            (region[1] as usize).min(w - 1),
            (region[2] as usize).min(h - 1),
            (region[3] as usize).min(h - 1),
        ];
        if u0 > u1 || v0 > v1 {
            self.bins.fill(0);
            return;
        }
        // Non-maximum suppression reads the magnitudes one pixel round the region, their
        // Sobel gradients the blurred image one more.
        let grow =
            |a: usize, b: usize, k: usize, n: usize| (a.saturating_sub(k), (b + k).min(n - 1));
        let (mu0, mu1) = grow(u0, u1, 1, w);
        let (mv0, mv1) = grow(v0, v1, 1, h);
        let (bu0, bu1) = grow(u0, u1, 2, w);
        let (bv0, bv1) = grow(v0, v1, 2, h);
        for (c, out) in channels.iter().zip(self.blurred_rgb.iter_mut()) {
            c.blur_region_into(&mut self.tmp, out, [bu0, bu1, bv0, bv1]);
        }
        let [r, g, b] = &self.blurred_rgb;
        let data = [r.data.as_slice(), g.data.as_slice(), b.data.as_slice()];
        // Magnitudes first, a row at a time through the three-pixel windows of the rows above,
        // at and below (bounds-check free, so the compiler vectorises it: most of the time is
        // here); orientations after, for the few pixels that can be edges.
        let (iu0, iu1) = (mu0.max(1), mu1.min(w.saturating_sub(2)));
        let rows = &mut self.tensor_rows;
        for v in mv0.max(1)..=mv1.min(h.saturating_sub(2)) {
            if iu0 > iu1 {
                break;
            }
            for row in rows.iter_mut() {
                row[iu0..=iu1].fill(0.0);
            }
            let [ra, rb, rc] = rows;
            for d in data {
                let span = iu0 - 1..iu1 + 2;
                let (up, mid, down) = (
                    &d[(v - 1) * w..v * w][span.clone()],
                    &d[v * w..(v + 1) * w][span.clone()],
                    &d[(v + 1) * w..(v + 2) * w][span],
                );
                let windows = up.windows(3).zip(mid.windows(3)).zip(down.windows(3));
                let outs = ra[iu0..=iu1]
                    .iter_mut()
                    .zip(rb[iu0..=iu1].iter_mut())
                    .zip(rc[iu0..=iu1].iter_mut());
                for (((t, m), b), ((a, bb), c)) in windows.zip(outs) {
                    let gx = (t[2] + 2.0 * m[2] + b[2]) - (t[0] + 2.0 * m[0] + b[0]);
                    let gy = (b[0] + 2.0 * b[1] + b[2]) - (t[0] + 2.0 * t[1] + t[2]);
                    *a += gx * gx;
                    *bb += gy * gy;
                    *c += gx * gy;
                }
            }
            let out = &mut self.magnitude[v * w + iu0..=v * w + iu1];
            for (((o, a), b), c) in out
                .iter_mut()
                .zip(&ra[iu0..=iu1])
                .zip(&rb[iu0..=iu1])
                .zip(&rc[iu0..=iu1])
            {
                *o = largest_eigenvalue((a / 3.0, b / 3.0, c / 3.0))
                    .max(0.0)
                    .sqrt();
            }
        }
        // The image's border pixels in the region, clamped.
        for v in mv0..=mv1 {
            for u in mu0..=mu1 {
                if v == 0 || v + 1 == h || u == 0 || u + 1 == w {
                    let t = border_tensor(&self.blurred_rgb, u as i64, v as i64);
                    self.magnitude[v * w + u] = largest_eigenvalue(t).max(0.0).sqrt();
                }
            }
        }
        let low = params.low;
        for v in mv0..=mv1 {
            for u in mu0..=mu1 {
                let i = v * w + u;
                if self.magnitude[i] < low {
                    continue;
                }
                let t = if v == 0 || v + 1 == h || u == 0 || u + 1 == w {
                    border_tensor(&self.blurred_rgb, u as i64, v as i64)
                } else {
                    interior_tensor(&data, i, w)
                };
                let (a, b, c) = t;
                let lambda = largest_eigenvalue(t);
                // The eigenvector of λ, from the better conditioned of its two forms.
                let (ex, ey) = if a >= b {
                    (lambda - b, c)
                } else {
                    (c, lambda - a)
                };
                self.direction[i] = orientation_bin(ex, ey);
            }
        }
        self.suppress_and_link(params, [u0, u1, v0, v1]);
    }

    /// Non-maximum suppression across the edge and hysteresis, from `magnitude` and
    /// `direction`, into `bins` and `subpixel`.
    fn suppress_and_link(&mut self, params: CannyParams, region: [usize; 4]) {
        let (w, h) = (self.width as i64, self.height as i64);
        let [u0, u1, v0, v1] = region.map(|x| x as i64);
        self.bins.fill(0);
        // Non-maximum suppression along the gradient, quantised to 4 directions; candidates
        // are marked 255 (weak) or 254 (strong) before hysteresis.
        const WEAK: u8 = 255;
        const STRONG: u8 = 254;
        self.stack.clear();
        for v in v0.max(1)..=v1.min(h - 2) {
            for u in u0.max(1)..=u1.min(w - 2) {
                let i = (v * w + u) as usize;
                let m = self.magnitude[i];
                if m < params.low {
                    continue;
                }
                // Bins 0–7 over [0, π): 0 ≈ horizontal gradient, 4 ≈ vertical.
                let (du, dv) = match self.direction[i] {
                    7 | 0 => (1, 0),
                    1 | 2 => (1, 1),
                    3 | 4 => (0, 1),
                    _ => (-1, 1),
                };
                let a = self.magnitude[((v + dv) * w + u + du) as usize];
                let b = self.magnitude[((v - dv) * w + u - du) as usize];
                if m >= a && m > b {
                    // Peak of the parabola through (−1, b), (0, m), (+1, a), in [−½, ½].
                    let den = a - 2.0 * m + b;
                    let t = if den < 0.0 {
                        (0.5 * (b - a) / den).clamp(-0.5, 0.5)
                    } else {
                        0.0
                    };
                    self.subpixel[i] = [t * du as f32, t * dv as f32];
                    if m >= params.high {
                        self.bins[i] = STRONG;
                        self.stack.push(i as u32);
                    } else {
                        self.bins[i] = WEAK;
                    }
                }
            }
        }
        // Hysteresis: weak pixels connected (8-neighbourhood) to strong ones are kept.
        while let Some(i) = self.stack.pop() {
            let (u, v) = ((i as i64) % w, (i as i64) / w);
            self.bins[i as usize] = self.direction[i as usize] + 1;
            for dv in -1..=1 {
                for du in -1..=1 {
                    let (nu, nv) = (u + du, v + dv);
                    if nu < 0 || nv < 0 || nu >= w || nv >= h {
                        continue;
                    }
                    let j = (nv * w + nu) as usize;
                    if self.bins[j] == WEAK {
                        self.bins[j] = STRONG;
                        self.stack.push(j as u32);
                    }
                }
            }
        }
        for b in &mut self.bins {
            if *b == WEAK {
                *b = 0;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vvs::luma;

    fn step_image(w: u32, h: u32, x0: f32) -> GrayImage {
        let mut g = GrayImage::new(w, h);
        for v in 0..h {
            for u in 0..w {
                g.data[(v * w + u) as usize] = if (u as f32) < x0 { 40.0 } else { 200.0 };
            }
        }
        g
    }

    #[test]
    fn a_vertical_step_gives_one_thin_vertical_edge() {
        let mut e = EdgeMap::new(64, 48);
        e.detect(&step_image(64, 48, 30.0), CannyParams::default());
        for v in 2..46 {
            let row: Vec<u32> = (0..64)
                .filter(|&u| e.bins[(v * 64 + u) as usize] != 0)
                .collect();
            assert_eq!(row.len(), 1, "row {v}: {row:?}");
            assert!((29..=30).contains(&row[0]));
            // Horizontal gradient: bin 0.
            assert_eq!(e.bins[(v * 64 + row[0]) as usize], 1);
        }
    }

    #[test]
    fn the_colour_detector_finds_a_step_of_equal_luma_and_agrees_with_luma_on_grey() {
        // Orange against a grey of the same luma (Rec. 601): no luma edge, a colour one.
        let (w, h) = (64u32, 48u32);
        let (orange, grey) = ([200.0f32, 80.0, 30.0], [0.0f32; 3]);
        let grey = grey.map(|_| luma(orange));
        let mut channels = [0, 1, 2].map(|_| GrayImage::new(w, h));
        for v in 0..h {
            for u in 0..w {
                let c = if u < 30 { orange } else { grey };
                for (ch, x) in channels.iter_mut().zip(c) {
                    ch.data[(v * w + u) as usize] = x;
                }
            }
        }
        let mut lum = GrayImage::new(w, h);
        for (i, l) in lum.data.iter_mut().enumerate() {
            *l = luma([0, 1, 2].map(|c| channels[c].data[i]));
        }
        let mut e = EdgeMap::new(w, h);
        e.detect(&lum, CannyParams::default());
        assert_eq!(e.count(), 0, "luma sees no edge");
        let [r, g, b] = &channels;
        e.detect_colour([r, g, b], CannyParams::default());
        for v in 2..h - 2 {
            let row: Vec<u32> = (0..w)
                .filter(|&u| e.bins[(v * w + u) as usize] != 0)
                .collect();
            assert_eq!(row.len(), 1, "row {v}: {row:?}");
            assert!((29..=30).contains(&row[0]));
            assert_eq!(
                e.bins[(v * w + row[0]) as usize],
                1,
                "a vertical edge: bin 0"
            );
        }
        // Three equal channels: the same edges, positions and bins as luma.
        let grey_step = step_image(w, h, 30.0);
        let mut luma_edges = EdgeMap::new(w, h);
        luma_edges.detect(&grey_step, CannyParams::default());
        e.detect_colour([&grey_step, &grey_step, &grey_step], CannyParams::default());
        assert!(e.bins == luma_edges.bins, "edge pixels or bins differ");
        let at_edges = |m: &EdgeMap| -> Vec<[f32; 2]> {
            (0..m.bins.len())
                .filter(|&i| m.bins[i] != 0)
                .map(|i| m.subpixel[i])
                .collect()
        };
        assert!(
            at_edges(&e) == at_edges(&luma_edges),
            "sub-pixel positions differ"
        );
    }

    #[test]
    fn the_colour_detector_in_a_region_finds_the_same_edges_there_and_none_elsewhere() {
        let (w, h) = (64u32, 48u32);
        let mut img = GrayImage::new(w, h);
        for v in 0..h {
            for u in 0..w {
                // A tilted step and a vertical one: edges in several bins.
                let a = (u as f32) < 20.0 + 0.4 * v as f32;
                let b = u > 50;
                img.data[(v * w + u) as usize] = if a || b { 40.0 } else { 200.0 };
            }
        }
        let mut full = EdgeMap::new(w, h);
        full.detect_colour([&img, &img, &img], CannyParams::default());
        let mut part = EdgeMap::new(w, h);
        part.detect_colour_in([&img, &img, &img], CannyParams::default(), [10, 40, 5, 30]);
        let mut inside = 0;
        for v in 0..h {
            for u in 0..w {
                let i = (v * w + u) as usize;
                if (10..=40).contains(&u) && (5..=30).contains(&v) {
                    assert_eq!(part.bins[i], full.bins[i], "({u}, {v})");
                    if part.bins[i] != 0 {
                        assert_eq!(part.subpixel[i], full.subpixel[i]);
                        inside += 1;
                    }
                } else {
                    assert_eq!(part.bins[i], 0, "({u}, {v}) is outside the region");
                }
            }
        }
        assert!(inside > 20, "{inside} edge pixels in the region");
        // The whole image as the region is the same as the full detector.
        part.detect_colour_in([&img, &img, &img], CannyParams::default(), [0, 999, 0, 999]);
        assert!(part.bins == full.bins);
    }

    #[test]
    fn a_flat_image_has_no_edges() {
        let mut e = EdgeMap::new(32, 32);
        e.detect(&step_image(32, 32, -1.0), CannyParams::default());
        assert_eq!(e.count(), 0);
    }

    #[test]
    fn orientation_bins_match_atan2() {
        for k in 0..720 {
            let a = (k as f32 + 0.37) * std::f32::consts::PI / 360.0;
            let (gx, gy) = (a.cos(), a.sin());
            let mut m = gy.atan2(gx);
            if m < 0.0 {
                m += std::f32::consts::PI;
            }
            let want = ((m / std::f32::consts::PI * 8.0) as usize % 8) as u8;
            assert_eq!(orientation_bin(gx, gy), want, "angle {a}");
        }
    }

    #[test]
    fn orientation_bins_are_modulo_pi() {
        assert_eq!(orientation_bin(1.0, 0.0), orientation_bin(-1.0, 0.0));
        assert_eq!(orientation_bin(0.0, 1.0), 4);
        assert_eq!(orientation_bin(1.0, 1.0), 2);
    }
}
