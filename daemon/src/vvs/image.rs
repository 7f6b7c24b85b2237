//! A grey-level image and its gradient.

/// Luma (Rec. 601) of an RGB colour, in the colour's units.
#[inline]
pub fn luma(rgb: [f32; 3]) -> f32 {
    0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2]
}

/// A grey-level image, row-major, values 0–255 as f32.
#[derive(Debug, Clone, PartialEq)]
pub struct GrayImage {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Pixels.
    pub data: Vec<f32>,
}

impl GrayImage {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Self {
        Self {
            width,
            height,
            data: vec![0.0; (width * height) as usize],
        }
    }

    /// Luma (Rec. 601) of interleaved RGB bytes, into this image (same size). Allocation-free.
    pub fn set_from_rgb(&mut self, rgb: &[u8]) {
        for (g, p) in self.data.iter_mut().zip(rgb.chunks_exact(3)) {
            *g = luma([p[0] as f32, p[1] as f32, p[2] as f32]);
        }
    }

    /// Channel `c` (0 red, 1 green, 2 blue) of interleaved RGB bytes, into this image (same
    /// size). Allocation-free.
    pub fn set_channel_from_rgb(&mut self, rgb: &[u8], c: usize) {
        for (g, p) in self.data.iter_mut().zip(rgb.chunks_exact(3)) {
            *g = p[c] as f32;
        }
    }

    /// Luma of three channel images of this size, into this image. Allocation-free.
    pub fn set_luma_from_channels(&mut self, [r, g, b]: [&GrayImage; 3]) {
        for (((y, r), g), b) in self.data.iter_mut().zip(&r.data).zip(&g.data).zip(&b.data) {
            *y = luma([*r, *g, *b]);
        }
    }

    /// Luma of interleaved RGB bytes.
    pub fn from_rgb(width: u32, height: u32, rgb: &[u8]) -> Self {
        let mut g = Self::new(width, height);
        g.set_from_rgb(rgb);
        g
    }

    /// Pixel (u, v), clamped to the border.
    #[inline]
    pub fn at(&self, u: i64, v: i64) -> f32 {
        let u = u.clamp(0, self.width as i64 - 1) as usize;
        let v = v.clamp(0, self.height as i64 - 1) as usize;
        self.data[v * self.width as usize + u]
    }

    /// Separable Gaussian blur with σ = 1 px (5 taps), into `out` using `tmp` as scratch.
    /// Borders are clamped; the interior is indexed directly.
    pub fn blur_into(&self, tmp: &mut GrayImage, out: &mut GrayImage) {
        let full = [0, self.width as usize - 1, 0, self.height as usize - 1];
        self.blur_region_into(tmp, out, full);
    }

    /// [`Self::blur_into`] for the pixels of `region` only (`[u0, u1, v0, v1]`, inclusive,
    /// within the image); `out` elsewhere is left as it was.
    pub fn blur_region_into(&self, tmp: &mut GrayImage, out: &mut GrayImage, region: [usize; 4]) {
        const K: [f32; 5] = [0.054_488, 0.244_201, 0.402_620, 0.244_201, 0.054_488];
        let (w, h) = (self.width as usize, self.height as usize);
        let [u0, u1, v0, v1] = region;
        // Rows two beyond the region for the vertical pass.
        for v in v0.saturating_sub(2)..=(v1 + 2).min(h - 1) {
            let row = &self.data[v * w..(v + 1) * w];
            let dst = &mut tmp.data[v * w..(v + 1) * w];
            for u in u0..=u1 {
                dst[u] = if u >= 2 && u + 2 < w {
                    K[0] * row[u - 2]
                        + K[1] * row[u - 1]
                        + K[2] * row[u]
                        + K[3] * row[u + 1]
                        + K[4] * row[u + 2]
                } else {
                    (0..5)
                        .map(|k| K[k] * row[(u + k).saturating_sub(2).min(w - 1)])
                        .sum()
                };
            }
        }
        for v in v0..=v1 {
            let r = |k: usize| (v + k).saturating_sub(2).min(h - 1) * w;
            let rows = [r(0), r(1), r(2), r(3), r(4)];
            for u in u0..=u1 {
                out.data[v * w + u] = K[0] * tmp.data[rows[0] + u]
                    + K[1] * tmp.data[rows[1] + u]
                    + K[2] * tmp.data[rows[2] + u]
                    + K[3] * tmp.data[rows[3] + u]
                    + K[4] * tmp.data[rows[4] + u];
            }
        }
    }

    /// Sobel gradient (gx, gy) at (u, v), clamped at the border.
    #[inline]
    pub fn sobel(&self, u: i64, v: i64) -> (f32, f32) {
        let (w, h) = (self.width as i64, self.height as i64);
        if u >= 1 && v >= 1 && u + 1 < w && v + 1 < h {
            let i = (v * w + u) as usize;
            let w = w as usize;
            let d = &self.data;
            let gx = (d[i + 1 - w] + 2.0 * d[i + 1] + d[i + 1 + w])
                - (d[i - 1 - w] + 2.0 * d[i - 1] + d[i - 1 + w]);
            let gy = (d[i + w - 1] + 2.0 * d[i + w] + d[i + w + 1])
                - (d[i - w - 1] + 2.0 * d[i - w] + d[i - w + 1]);
            return (gx, gy);
        }
        let p = |du: i64, dv: i64| self.at(u + du, v + dv);
        let gx = (p(1, -1) + 2.0 * p(1, 0) + p(1, 1)) - (p(-1, -1) + 2.0 * p(-1, 0) + p(-1, 1));
        let gy = (p(-1, 1) + 2.0 * p(0, 1) + p(1, 1)) - (p(-1, -1) + 2.0 * p(0, -1) + p(1, -1));
        (gx, gy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_keeps_a_constant_image_and_sobel_measures_a_ramp() {
        let mut g = GrayImage::new(9, 7);
        g.data.fill(100.0);
        let (mut t, mut o) = (GrayImage::new(9, 7), GrayImage::new(9, 7));
        g.blur_into(&mut t, &mut o);
        assert!(o.data.iter().all(|&x| (x - 100.0).abs() < 1e-3));
        for v in 0..7u32 {
            for u in 0..9u32 {
                g.data[(v * 9 + u) as usize] = 3.0 * u as f32;
            }
        }
        // Sobel gains 8 over a unit step per pixel: 2 px × 3 × (1 + 2 + 1).
        assert_eq!(g.sobel(4, 3), (24.0, 0.0));
        assert_eq!(g.sobel(0, 0).1, 0.0);
    }
}
