use super::PinholeCamera;

/// The three maps of paper C (silhouette I_s, depth D_s, link index T_s) and an edge map.
#[derive(Debug, Clone)]
pub struct RenderTarget {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// Reciprocal camera-frame depth 1/z per pixel, row-major; 0 where nothing was drawn.
    /// (1/z interpolates linearly in screen space; metric depth is `1 / inv_depth`.)
    pub inv_depth: Vec<f32>,
    /// Link index + 1 per pixel; 0 is background.
    pub link: Vec<u16>,
    /// Edge pixels (1) from depth and link-index discontinuities, after [`Self::compute_edges`].
    pub edges: Vec<u8>,
    /// Per row, the columns drawn since the last clear (`[first, last]`, empty when first >
    /// last), so that clearing costs the drawn area, not the image.
    dirty: Vec<[u16; 2]>,
}

const CLEAN: [u16; 2] = [u16::MAX, 0];

impl RenderTarget {
    /// Buffers for `camera`'s image size, allocated once.
    pub fn new(camera: &PinholeCamera) -> Self {
        let n = (camera.width * camera.height) as usize;
        Self {
            width: camera.width,
            height: camera.height,
            inv_depth: vec![0.0; n],
            link: vec![0; n],
            edges: vec![0; n],
            dirty: vec![CLEAN; camera.height as usize],
        }
    }

    /// Clears to background (only the parts drawn since the last clear).
    pub fn clear(&mut self) {
        let w = self.width as usize;
        for (v, d) in self.dirty.iter_mut().enumerate() {
            let [a, b] = *d;
            if a <= b {
                let row = v * w;
                self.inv_depth[row + a as usize..=row + b as usize].fill(0.0);
                self.link[row + a as usize..=row + b as usize].fill(0);
                *d = CLEAN;
            }
        }
    }

    /// A bounding box `[first column, last column, first row, last row]` of everything drawn
    /// since the last clear (conservative: triangle boxes), or `None` when nothing was.
    pub fn drawn_bounds(&self) -> Option<[u32; 4]> {
        let mut out: Option<[u32; 4]> = None;
        for (v, &[a, b]) in self.dirty.iter().enumerate() {
            if a <= b {
                let v = v as u32;
                out = Some(match out {
                    None => [a as u32, b as u32, v, v],
                    Some([u0, u1, v0, _]) => [u0.min(a as u32), u1.max(b as u32), v0, v],
                });
            }
        }
        out
    }

    /// Records that columns `first..=last` of rows `top..=bottom` may have been drawn.
    #[inline]
    pub(crate) fn mark_dirty(&mut self, first: u16, last: u16, top: usize, bottom: usize) {
        for d in &mut self.dirty[top..=bottom] {
            d[0] = d[0].min(first);
            d[1] = d[1].max(last);
        }
    }

    fn at(&self, u: u32, v: u32) -> usize {
        (v * self.width + u) as usize
    }

    /// Silhouette I_s: whether any link covers pixel (u, v).
    pub fn silhouette(&self, u: u32, v: u32) -> bool {
        self.link[self.at(u, v)] != 0
    }

    /// Metric depth D_s at pixel (u, v), m; `None` for background.
    pub fn depth(&self, u: u32, v: u32) -> Option<f32> {
        let d = self.inv_depth[self.at(u, v)];
        (d > 0.0).then(|| 1.0 / d)
    }

    /// Link index T_s at pixel (u, v); `None` for background.
    pub fn link_at(&self, u: u32, v: u32) -> Option<usize> {
        let l = self.link[self.at(u, v)];
        (l != 0).then(|| l as usize - 1)
    }

    /// Number of covered pixels.
    pub fn coverage(&self) -> usize {
        self.link.iter().filter(|&&l| l != 0).count()
    }

    /// Marks pixels where the link index changes to a 4-neighbour, or the depth jumps by more
    /// than `depth_step` metres (occluding contours inside the silhouette), as edges.
    pub fn compute_edges(&mut self, depth_step: f32) {
        let (w, h) = (self.width as usize, self.height as usize);
        self.edges.fill(0);
        for v in 0..h {
            for u in 0..w {
                let i = v * w + u;
                let (l, d) = (self.link[i], self.inv_depth[i]);
                if l == 0 {
                    continue;
                }
                let mut edge = false;
                for (du, dv) in [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)] {
                    let (nu, nv) = (u as i32 + du, v as i32 + dv);
                    if nu < 0 || nv < 0 || nu >= w as i32 || nv >= h as i32 {
                        edge = true;
                        break;
                    }
                    let j = nv as usize * w + nu as usize;
                    if self.link[j] != l {
                        edge = true;
                        break;
                    }
                    // Compare metric depths only where both are set.
                    if (1.0 / d - 1.0 / self.inv_depth[j]).abs() > depth_step {
                        edge = true;
                        break;
                    }
                }
                self.edges[i] = edge as u8;
            }
        }
    }
}
