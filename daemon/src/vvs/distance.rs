//! Eight orientation-binned Euclidean distance transforms of the image edges, each also
//! giving the nearest edge pixel (paper C, Section III-C.1), so that a rendered edge point
//! finds its match by one lookup in the map of its orientation.
//!
//! Exact squared Euclidean distances by Felzenszwalb and Huttenlocher's separable lower
//! envelope of parabolas, with the argument of the minimum kept through both passes.

use super::{EdgeMap, ORIENTATION_BINS};

const NONE: u32 = u32::MAX;
// A pixel's seeds are one bit per map in a u8.
const _: () = assert!(ORIENTATION_BINS == 8);
/// Larger than any squared distance in an image (at most 2¹⁵ pixels a side).
const FAR: i32 = 1 << 30;

/// The nearest image edge pixel of each orientation bin, for every pixel.
#[derive(Debug, Clone)]
pub struct OrientedDistance {
    width: u32,
    height: u32,
    /// The region computed: columns and rows, inclusive.
    roi: [u32; 4],
    /// `ORIENTATION_BINS` maps of the nearest edge pixel's index (`NONE` when the bin is
    /// empty).
    nearest: Vec<u32>,
    /// Per pixel, the maps it seeds: bit b for map b (a u8 holds the eight bins).
    seeds: Vec<u8>,
    col_d: Vec<i32>,
    col_arg: Vec<u32>,
    env_q: Vec<usize>,
    last_seed: Vec<u32>,
    env_z: Vec<f64>,
    /// The envelope's parabolas' `col_d(q) + q²`, beside `env_q`.
    env_h: Vec<f64>,
    /// `1 / (2d)` for column gaps d (index d), so the envelope's intersections multiply.
    half_inverse: Vec<f64>,
}

impl OrientedDistance {
    /// Buffers for `width`×`height` images, allocated once.
    pub fn new(width: u32, height: u32) -> Self {
        let n = (width * height) as usize;
        let m = width.max(height) as usize + 1;
        Self {
            width,
            height,
            roi: [1, 0, 1, 0],
            nearest: vec![NONE; n * ORIENTATION_BINS],
            seeds: vec![0; n],
            col_d: vec![0; n],
            col_arg: vec![0; n],
            env_q: vec![0; m],
            last_seed: vec![NONE; width as usize],
            env_z: vec![0.0; m + 1],
            env_h: vec![0.0; m],
            half_inverse: (0..=width as usize)
                .map(|d| if d == 0 { 0.0 } else { 0.5 / d as f64 })
                .collect(),
        }
    }

    /// Builds the maps from `edges`. An edge of bin b seeds maps b − 1, b and b + 1, so a
    /// model edge matches image edges within about ±30° of its orientation.
    pub fn compute(&mut self, edges: &EdgeMap) {
        self.compute_in(edges, [0, self.width - 1, 0, self.height - 1]);
    }

    /// The region last computed (first and last column, first and last row).
    pub fn region(&self) -> [u32; 4] {
        self.roi
    }

    /// As [`Self::compute`], over the region `[u0, u1, v0, v1]` (inclusive) only — the robot's
    /// neighbourhood — with only the edges inside it; lookups outside find nothing.
    pub fn compute_in(&mut self, edges: &EdgeMap, roi: [u32; 4]) {
        assert_eq!((edges.width, edges.height), (self.width, self.height));
        let roi = [
            roi[0].min(self.width - 1),
            roi[1].min(self.width - 1),
            roi[2].min(self.height - 1),
            roi[3].min(self.height - 1),
        ];
        self.roi = roi;
        if roi[0] > roi[1] || roi[2] > roi[3] {
            return;
        }
        let n = (self.width * self.height) as usize;
        // Which maps each pixel seeds, once for all eight.
        let w = self.width as usize;
        for v in roi[2] as usize..=roi[3] as usize {
            for u in roi[0] as usize..=roi[1] as usize {
                let i = v * w + u;
                self.seeds[i] = match edges.bins[i] {
                    0 => 0,
                    // Bin e − 1 and its neighbours, wrapping round the eight.
                    e => 0b111u8.rotate_left(u32::from(e - 1)).rotate_right(1),
                };
            }
        }
        for b in 0..ORIENTATION_BINS {
            self.transform(b, b * n);
        }
    }

    /// The map of bin `bin`, written at `offset` in `nearest`.
    fn transform(&mut self, bin: usize, offset: usize) {
        let w = self.width as usize;
        let [u0, u1, v0, v1] = self.roi.map(|x| x as usize);
        // Columns: distance to the nearest seed in the same column, two sweeps — row by row,
        // with the last seed of every column kept aside, so memory is read in order.
        let seed = |s: u8| (s >> bin) & 1 != 0;
        let last = &mut self.last_seed[u0..=u1];
        last.fill(NONE);
        for v in v0..=v1 {
            let row = v * w;
            for (k, l) in last.iter_mut().enumerate() {
                let i = row + u0 + k;
                if seed(self.seeds[i]) {
                    *l = v as u32;
                }
                (self.col_d[i], self.col_arg[i]) = if *l == NONE {
                    (FAR, NONE)
                } else {
                    let d = (v - *l as usize) as i32;
                    (d * d, *l)
                };
            }
        }
        last.fill(NONE);
        for v in (v0..=v1).rev() {
            let row = v * w;
            for (k, l) in last.iter_mut().enumerate() {
                let i = row + u0 + k;
                if seed(self.seeds[i]) {
                    *l = v as u32;
                }
                if *l != NONE {
                    let d = (*l as usize - v) as i32;
                    if d * d < self.col_d[i] {
                        self.col_d[i] = d * d;
                        self.col_arg[i] = *l;
                    }
                }
            }
        }
        // Rows: lower envelope of the parabolas (x − q)² + col_d(q).
        for v in v0..=v1 {
            let row = v * w;
            // The parabola's height at x = 0 less x², col_d(q) + q²: an exact integer in f64.
            let height = |q: usize| (self.col_d[row + q] as i64 + (q * q) as i64) as f64;
            let mut k = 0usize;
            let mut found = false;
            for q in u0..=u1 {
                if self.col_d[row + q] >= FAR {
                    continue;
                }
                let hq = height(q);
                if !found {
                    self.env_q[0] = q;
                    self.env_h[0] = hq;
                    self.env_z[0] = f64::NEG_INFINITY;
                    found = true;
                    continue;
                }
                loop {
                    let s = (hq - self.env_h[k]) * self.half_inverse[q - self.env_q[k]];
                    // z[0] = −∞, so k never goes below 0.
                    if s <= self.env_z[k] {
                        k -= 1;
                        continue;
                    }
                    k += 1;
                    self.env_q[k] = q;
                    self.env_h[k] = hq;
                    self.env_z[k] = s;
                    break;
                }
            }
            self.env_z[k + 1] = f64::INFINITY;
            let out = &mut self.nearest[offset + row + u0..=offset + row + u1];
            if !found {
                out.fill(NONE);
                continue;
            }
            let mut j = 0usize;
            for (x, o) in (u0..).zip(out.iter_mut()) {
                while self.env_z[j + 1] < x as f64 {
                    j += 1;
                }
                let q = self.env_q[j];
                *o = self.col_arg[row + q] * self.width + q as u32;
            }
        }
    }

    /// The nearest edge pixel of orientation bin `bin` to pixel (u, v), if the bin has any.
    #[inline]
    pub fn nearest(&self, bin: usize, u: u32, v: u32) -> Option<(u32, u32)> {
        let [u0, u1, v0, v1] = self.roi;
        if u < u0 || u > u1 || v < v0 || v > v1 {
            return None;
        }
        let n = (self.width * self.height) as usize;
        let i = self.nearest[bin * n + (v * self.width + u) as usize];
        (i != NONE).then(|| (i % self.width, i / self.width))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn edges_at(w: u32, h: u32, pixels: &[(u32, u32, u8)]) -> EdgeMap {
        let mut e = EdgeMap::new(w, h);
        for &(u, v, b) in pixels {
            e.bins[(v * w + u) as usize] = b + 1;
        }
        e
    }

    #[test]
    fn nearest_pixels_match_brute_force() {
        let (w, h) = (37u32, 23u32);
        let seeds = [(3, 4, 0), (30, 2, 0), (18, 20, 0), (9, 15, 5), (36, 22, 0)];
        let mut d = OrientedDistance::new(w, h);
        d.compute(&edges_at(w, h, &seeds));
        for v in 0..h {
            for u in 0..w {
                let best = seeds
                    .iter()
                    .filter(|s| s.2 == 0)
                    .map(|s| (s.0 as i64 - u as i64).pow(2) + (s.1 as i64 - v as i64).pow(2))
                    .min()
                    .unwrap();
                let (nu, nv) = d.nearest(0, u, v).unwrap();
                let got = (nu as i64 - u as i64).pow(2) + (nv as i64 - v as i64).pow(2);
                assert_eq!(got, best, "at ({u}, {v})");
            }
        }
        // Bin 5 only sees its own seed (and neighbours 4, 6: none).
        assert_eq!(d.nearest(5, 0, 0), Some((9, 15)));
        assert_eq!(d.nearest(2, 0, 0), None);
    }

    #[test]
    fn an_edge_seeds_its_bin_and_both_neighbours_round_the_circle() {
        let (w, h) = (16u32, 8u32);
        for bin in 0..ORIENTATION_BINS as u8 {
            let mut d = OrientedDistance::new(w, h);
            d.compute(&edges_at(w, h, &[(4, 3, bin)]));
            let n = ORIENTATION_BINS as u8;
            for map in 0..n {
                let seeded = map == bin || map == (bin + 1) % n || (map + 1) % n == bin;
                let got = d.nearest(map as usize, 10, 6);
                assert_eq!(got.is_some(), seeded, "bin {bin}, map {map}");
                if seeded {
                    assert_eq!(got, Some((4, 3)));
                }
            }
        }
    }

    #[test]
    fn a_region_sees_only_its_own_edges() {
        let (w, h) = (40u32, 30u32);
        let mut d = OrientedDistance::new(w, h);
        d.compute_in(&edges_at(w, h, &[(5, 5, 0), (30, 20, 0)]), [20, 39, 10, 29]);
        assert_eq!(d.nearest(0, 25, 15), Some((30, 20)));
        assert_eq!(d.nearest(0, 5, 6), None, "outside the region");
    }

    #[test]
    fn a_shifted_edge_gives_the_shift() {
        // A vertical line of edges at x = 20; from x = 27 the nearest is 7 px to the left.
        let (w, h) = (40u32, 30u32);
        let line: Vec<(u32, u32, u8)> = (0..h).map(|v| (20, v, 0)).collect();
        let mut d = OrientedDistance::new(w, h);
        d.compute(&edges_at(w, h, &line));
        for v in 0..h {
            assert_eq!(d.nearest(0, 27, v), Some((20, v)));
            assert_eq!(
                d.nearest(1, 3, v),
                Some((20, v)),
                "neighbouring bin sees it too"
            );
        }
    }
}
