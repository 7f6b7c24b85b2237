//! A grey-level image and its gradient.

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
            *g = 0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32;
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
    pub fn blur_into(&self, tmp: &mut GrayImage, out: &mut GrayImage) {
        const K: [f32; 5] = [0.054_488, 0.244_201, 0.402_620, 0.244_201, 0.054_488];
        let (w, h) = (self.width as i64, self.height as i64);
        for v in 0..h {
            for u in 0..w {
                let s: f32 = (0..5).map(|k| K[k] * self.at(u + k as i64 - 2, v)).sum();
                tmp.data[(v * w + u) as usize] = s;
            }
        }
        for v in 0..h {
            for u in 0..w {
                let s: f32 = (0..5).map(|k| K[k] * tmp.at(u, v + k as i64 - 2)).sum();
                out.data[(v * w + u) as usize] = s;
            }
        }
    }

    /// Sobel gradient (gx, gy) at (u, v).
    #[inline]
    pub fn sobel(&self, u: i64, v: i64) -> (f32, f32) {
        let p = |du: i64, dv: i64| self.at(u + du, v + dv);
        let gx = (p(1, -1) + 2.0 * p(1, 0) + p(1, 1)) - (p(-1, -1) + 2.0 * p(-1, 0) + p(-1, 1));
        let gy = (p(-1, 1) + 2.0 * p(0, 1) + p(1, 1)) - (p(-1, -1) + 2.0 * p(0, -1) + p(1, -1));
        (gx, gy)
    }
}
