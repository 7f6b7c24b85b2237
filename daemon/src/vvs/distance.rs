//! Eight orientation-binned Euclidean distance transforms of the image edges, each also
//! giving the nearest edge pixel (paper C, Section III-C.1), so that a rendered edge point
//! finds its match by one lookup in the map of its orientation.
//!
//! Exact squared Euclidean distances by Felzenszwalb and Huttenlocher's separable lower
//! envelope of parabolas, with the argument of the minimum kept through both passes. The
//! transforms can stop at a reach (the tracker's search radius): a column's seeds farther
//! than that are left out of the row pass, which then builds its envelope from fewer
//! parabolas, and nothing within the reach changes.

use super::{EdgeMap, ORIENTATION_BINS};

const NONE: u32 = u32::MAX;
// A pixel's seeds are one bit per map in a u8.
const _: () = assert!(ORIENTATION_BINS == 8);
/// A column offset meaning "no seed within the reach in this column".
const FAR: i16 = i16::MAX;
/// The largest reach, px (offsets are i16; images are at most 2¹⁵ pixels a side).
const MAX_REACH: u32 = i16::MAX as u32 - 1;

/// The nearest image edge pixel of each orientation bin, for every pixel.
#[derive(Debug, Clone)]
pub struct OrientedDistance {
    width: u32,
    height: u32,
    /// The region computed: columns and rows, inclusive.
    roi: [u32; 4],
    /// The reach of the last computation, px.
    reach: u32,
    /// `ORIENTATION_BINS` maps of the nearest edge pixel's index (`NONE` when the bin is
    /// empty).
    nearest: Vec<u32>,
    /// Per pixel, the maps it seeds: bit b for map b (a u8 holds the eight bins).
    seeds: Vec<u8>,
    /// Per pixel of the map being built, the row offset of the nearest seed in its column
    /// within the reach (`FAR`: none); i16 rather than a squared distance and a row, so the
    /// column sweeps move a quarter of the bytes and vectorise.
    col_off: Vec<i16>,
    /// Per column, the row of the last seed met by a sweep (far outside the image: none).
    last_row: Vec<i32>,
    env_q: Vec<usize>,
    env_z: Vec<f64>,
    /// The envelope's parabolas' `offset² + q²`, beside `env_q`.
    env_h: Vec<f64>,
    /// `1 / (2d)` for column gaps d (index d), so the envelope's intersections multiply.
    half_inverse: Vec<f64>,
}

impl OrientedDistance {
    /// Buffers for `width`×`height` images, allocated once.
    pub fn new(width: u32, height: u32) -> Self {
        assert!(width <= MAX_REACH && height <= MAX_REACH, "image too large");
        let n = (width * height) as usize;
        let m = width.max(height) as usize + 1;
        Self {
            width,
            height,
            roi: [1, 0, 1, 0],
            reach: 0,
            nearest: vec![NONE; n * ORIENTATION_BINS],
            seeds: vec![0; n],
            col_off: vec![FAR; n],
            last_row: vec![0; width as usize],
            env_q: vec![0; m],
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

    /// The reach of the last computation, px: lookups find the nearest edge pixel wherever
    /// it is within this distance.
    pub fn reach(&self) -> u32 {
        self.reach
    }

    /// As [`Self::compute`], over the region `[u0, u1, v0, v1]` (inclusive) only — the robot's
    /// neighbourhood — with only the edges inside it; lookups outside find nothing.
    pub fn compute_in(&mut self, edges: &EdgeMap, roi: [u32; 4]) {
        self.compute_near(edges, roi, MAX_REACH);
    }

    /// As [`Self::compute_in`], exact within `reach` pixels: a pixel whose nearest edge pixel
    /// is within `reach` finds it (the same one as [`Self::compute_in`]); one whose nearest is
    /// farther finds nothing or an edge pixel farther than `reach`. For a tracker that ignores
    /// matches beyond a search radius, with the radius as the reach (on the simulated Kinect's
    /// frames with the tracker's 42 px, 0.7–0.8× the time of the full reach).
    pub fn compute_near(&mut self, edges: &EdgeMap, roi: [u32; 4], reach: u32) {
        assert_eq!((edges.width, edges.height), (self.width, self.height));
        let roi = [
            roi[0].min(self.width - 1),
            roi[1].min(self.width - 1),
            roi[2].min(self.height - 1),
            roi[3].min(self.height - 1),
        ];
        self.roi = roi;
        self.reach = reach.min(MAX_REACH);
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
        let cols = u1 - u0 + 1;
        let reach = self.reach as i32;
        // Far enough outside the image that no difference with a row reaches `reach`, and
        // small enough that the difference does not overflow.
        let never = 1 << 20;
        // Columns, top to bottom: the nearest seed at or above, row by row with the last
        // seed of every column kept aside, so memory is read in order (branch-free, so the
        // loop vectorises).
        let last = &mut self.last_row[..cols];
        last.fill(-never);
        for v in v0..=v1 {
            let row = v * w + u0;
            let seeds = &self.seeds[row..row + cols];
            let off = &mut self.col_off[row..row + cols];
            let v = v as i32;
            for ((l, &s), o) in last.iter_mut().zip(seeds).zip(off.iter_mut()) {
                // All ones where this pixel seeds the map: a select, not a branch.
                let hit = -i32::from((s >> bin) & 1);
                *l ^= (*l ^ v) & hit;
                let d = v - *l;
                *o = if d <= reach { -d } else { i32::from(FAR) } as i16;
            }
        }
        // Bottom to top: the nearest seed below where it is nearer (a tie keeps the one
        // above); each row is final once this sweep has passed it, so its row pass follows
        // while it is in cache.
        self.last_row[..cols].fill(never);
        for v in (v0..=v1).rev() {
            let row = v * w + u0;
            let last = &mut self.last_row[..cols];
            let seeds = &self.seeds[row..row + cols];
            let off = &mut self.col_off[row..row + cols];
            let vi = v as i32;
            for ((l, &s), o) in last.iter_mut().zip(seeds).zip(off.iter_mut()) {
                let hit = -i32::from((s >> bin) & 1);
                *l ^= (*l ^ vi) & hit;
                let d = *l - vi;
                let above = i32::from(*o);
                *o = if d <= reach && d < above.abs() {
                    d
                } else {
                    above
                } as i16;
            }
            self.row_pass(v, offset);
        }
    }

    /// Rows: the lower envelope of the parabolas (x − q)² + offset(q)² of row `v`, written
    /// as the nearest seed's index at `offset` in `nearest`.
    fn row_pass(&mut self, v: usize, offset: usize) {
        let w = self.width as usize;
        let [u0, u1, _, _] = self.roi.map(|x| x as usize);
        let row = v * w;
        let off = &self.col_off[row + u0..=row + u1];
        let mut k = 0usize;
        let mut found = false;
        for (q, &o) in (u0..).zip(off) {
            if o == FAR {
                continue;
            }
            // The parabola's height at x = 0 less x², offset² + q²: an exact integer in f64.
            let hq = (i64::from(o) * i64::from(o) + (q * q) as i64) as f64;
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
        let out = &mut self.nearest[offset + row + u0..=offset + row + u1];
        if !found {
            out.fill(NONE);
            return;
        }
        // Parabola j holds the columns x with z[j] < x ≤ z[j + 1]: fill each one's run.
        self.env_z[k + 1] = f64::INFINITY;
        let mut x = u0;
        for j in 0..=k {
            let z = self.env_z[j + 1];
            if z < x as f64 {
                continue; // x lies beyond this parabola's columns
            }
            let end = if z >= u1 as f64 {
                u1
            } else {
                z.floor() as usize
            };
            let q = self.env_q[j];
            let seed_row = (v as i64 + i64::from(self.col_off[row + q])) as u32;
            out[x - u0..=end - u0].fill(seed_row * self.width + q as u32);
            x = end + 1;
            if x > u1 {
                break;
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

    /// Within the reach every pixel finds an edge pixel at the brute-force nearest distance
    /// (in its region); beyond it, nothing or one farther than the reach.
    #[test]
    fn a_reach_keeps_every_nearest_within_it() {
        use rand::{Rng, SeedableRng, rngs::SmallRng};
        let mut rng = SmallRng::seed_from_u64(7);
        for trial in 0..30 {
            let (w, h) = (rng.random_range(5..90u32), rng.random_range(5..70u32));
            let density = rng.random_range(0.002..0.1f64);
            let mut seeds: Vec<(u32, u32, u8)> = Vec::new();
            for i in 0..w * h {
                if rng.random_bool(density) {
                    seeds.push((i % w, i / w, rng.random_range(0..8u8)));
                }
            }
            let roi = [
                rng.random_range(0..w / 2),
                rng.random_range(w / 2..w),
                rng.random_range(0..h / 2),
                rng.random_range(h / 2..h),
            ];
            let reach = rng.random_range(1..25u32);
            let mut d = OrientedDistance::new(w, h);
            d.compute_near(&edges_at(w, h, &seeds), roi, reach);
            assert_eq!(d.reach(), reach);
            let inside = |u: u32, v: u32| u >= roi[0] && u <= roi[1] && v >= roi[2] && v <= roi[3];
            let d2 = |(a, b): (u32, u32), (u, v): (u32, u32)| {
                (a as i64 - u as i64).pow(2) + (b as i64 - v as i64).pow(2)
            };
            for map in 0..8u8 {
                let seen = |b: u8| b == map || (b + 1) % 8 == map || (map + 1) % 8 == b;
                for v in roi[2]..=roi[3] {
                    for u in roi[0]..=roi[1] {
                        let best = seeds
                            .iter()
                            .filter(|s| seen(s.2) && inside(s.0, s.1))
                            .map(|s| d2((s.0, s.1), (u, v)))
                            .min();
                        let got = d.nearest(map as usize, u, v).map(|p| d2(p, (u, v)));
                        let within = (reach as i64).pow(2);
                        match best {
                            Some(b) if b <= within => {
                                assert_eq!(got, Some(b), "trial {trial}, map {map}, ({u}, {v})")
                            }
                            _ => assert!(
                                got.is_none_or(|g| g > within),
                                "trial {trial}, map {map}, ({u}, {v}): {got:?}"
                            ),
                        }
                    }
                }
            }
        }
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
