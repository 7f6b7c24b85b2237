//! Model features sampled from a rendering at the current estimate: edge points (from the
//! rendered edge map, with their image-plane normal and orientation bin) and surface points,
//! each back-projected through the rendered depth D_s and link index T_s into its link's frame
//! (paper C, Section III-E), so that it can be moved with the pose without re-rendering.

use glam::{DAffine3, Vec2, Vec3};

use super::edges::orientation_bin;
use crate::render::{PinholeCamera, RenderTarget};

/// What a model point is matched against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointKind {
    /// A rendered edge: matched to the nearest image edge of its orientation bin, error along
    /// its normal.
    Edge {
        /// Orientation bin of the rendered edge.
        bin: u8,
        /// Unit normal of the edge in the image, pointing out of the nearer surface.
        normal: Vec2,
        /// From the pixel centre to the outline (half a pixel outwards), px.
        offset: Vec2,
    },
    /// A visible surface point: matched to the nearest observed depth point, the error along
    /// the model's surface normal (point to plane).
    Surface {
        /// Unit surface normal in the link frame.
        normal: Vec3,
    },
}

/// A model point fixed to a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelPoint {
    /// Link index.
    pub link: usize,
    /// Position in the link frame, m.
    pub in_link: Vec3,
    /// Edge or surface point.
    pub kind: PointKind,
}

/// The sampled points of one rendering (buffers kept between frames).
#[derive(Debug, Clone, Default)]
pub struct ModelFeatures {
    /// Points.
    pub points: Vec<ModelPoint>,
    candidates: Vec<u32>,
    /// Link-from-camera transforms of the rendering, inverted once per link.
    link_from_camera: Vec<DAffine3>,
    /// Per link: candidates seen, then their thinning step (balanced sampling).
    per_link: Vec<usize>,
    /// Per link: candidates passed so far in the thinning pass.
    seen: Vec<usize>,
}

/// How the point budget is spread over the rendering.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sampling {
    /// Evenly over the robot's outline and surface: a link gets points in proportion to its
    /// size in the image. Best for the pose, which every point observes.
    #[default]
    Even,
    /// An equal share per visible link (a link with fewer candidates keeps all of its own and
    /// leaves the rest to the others). For joint angles: a joint is seen only through the links
    /// beyond it, and the hand and wrist are a small part of the image, so with even sampling
    /// the distal joints get a few matches each and their corrections are poorly conditioned.
    PerLink,
}

/// Thinning steps for an equal share of `budget` per link (water filling): on entry
/// `counts[l]` holds link l's candidates, on exit the step that keeps about its share.
fn per_link_steps(counts: &mut [usize], budget: usize) {
    let mut left = budget.max(1);
    let mut open = counts.iter().filter(|&&c| c > 0).count();
    // Links that fit an equal share of what is left keep all their candidates (step 1); repeat
    // until every remaining link has more than its share.
    let mut share = usize::MAX;
    while open > 0 {
        share = (left / open).max(1);
        let mut settled = false;
        for c in counts.iter_mut() {
            if *c > 0 && *c <= share {
                left = left.saturating_sub(*c);
                open -= 1;
                *c = usize::MAX; // marks "all kept"
                settled = true;
            }
        }
        if !settled {
            break;
        }
    }
    for c in counts.iter_mut() {
        *c = match *c {
            0 | usize::MAX => 1,
            n => n.div_ceil(share.max(1)),
        };
    }
}

impl ModelFeatures {
    /// Makes room for a rendering of `pixels` pixels, `points` sampled points and `links`
    /// links, so that sampling allocates nothing.
    pub fn reserve(&mut self, pixels: usize, points: usize, links: usize) {
        self.candidates
            .reserve(pixels.saturating_sub(self.candidates.len()));
        self.points
            .reserve(points.saturating_sub(self.points.len()));
        self.per_link
            .reserve(links.saturating_sub(self.per_link.len()));
        self.seen.reserve(links.saturating_sub(self.seen.len()));
        self.link_from_camera
            .reserve(links.saturating_sub(self.link_from_camera.len()));
    }

    /// Samples up to `max_edges` edge points and `max_surface` surface points from `target`
    /// (rendered with links at `camera_from_link`), spread as `sampling` says.
    pub fn sample(
        &mut self,
        target: &RenderTarget,
        camera: &PinholeCamera,
        camera_from_link: &[DAffine3],
        max_edges: usize,
        max_surface: usize,
        sampling: Sampling,
    ) {
        self.points.clear();
        let w = target.width as usize;
        let h = target.height as usize;
        let Some([u0, u1, v0, v1]) = target.drawn_bounds() else {
            return;
        };
        let (u0, u1, v0, v1) = (u0 as usize, u1 as usize, v0 as usize, v1 as usize);
        self.link_from_camera.clear();
        self.link_from_camera
            .extend(camera_from_link.iter().map(|l| l.inverse()));
        let link_from_camera = &self.link_from_camera;
        let back = |i: usize| -> Option<(usize, Vec3)> {
            let link = target.link[i].checked_sub(1)? as usize;
            let z = 1.0 / target.inv_depth[i];
            let (u, v) = ((i % w) as u32, (i / w) as u32);
            let p = camera.back_project(u, v, z).as_dvec3();
            let l = link_from_camera.get(link)?;
            Some((link, l.transform_point3(p).as_vec3()))
        };
        // Occluding contours: pixels of a surface whose 4-neighbour is background or farther
        // by more than `CONTOUR_STEP`, away from the image border, evenly thinned to the
        // budget. (Boundaries between touching links are not used: they need not show.)
        const CONTOUR_STEP: f32 = 0.02;
        self.candidates.clear();
        for v in v0.max(2)..=v1.min(h.saturating_sub(3)) {
            for u in u0.max(2)..=u1.min(w.saturating_sub(3)) {
                let i = v * w + u;
                let d = target.inv_depth[i];
                if target.link[i] == 0 {
                    continue;
                }
                // 1/dj − 1/d > step, without the divisions (both reciprocal depths > 0).
                let contour = [i - 1, i + 1, i - w, i + w].into_iter().any(|j| {
                    let dj = target.inv_depth[j];
                    target.link[j] == 0 || d - dj > CONTOUR_STEP * d * dj
                });
                if contour {
                    self.candidates.push(i as u32);
                }
            }
        }
        let links = camera_from_link.len();
        let step = self.candidates.len().div_ceil(max_edges.max(1)).max(1);
        if sampling == Sampling::PerLink {
            self.per_link.clear();
            self.per_link.resize(links, 0);
            for &i in &self.candidates {
                self.per_link[target.link[i as usize] as usize - 1] += 1;
            }
            per_link_steps(&mut self.per_link, max_edges);
            self.seen.clear();
            self.seen.resize(links, 0);
        }
        for k in 0..self.candidates.len() {
            let i = self.candidates[k] as usize;
            let keep = match sampling {
                Sampling::Even => k % step == 0,
                Sampling::PerLink => {
                    let l = target.link[i] as usize - 1;
                    self.seen[l] += 1;
                    (self.seen[l] - 1).is_multiple_of(self.per_link[l])
                }
            };
            if !keep {
                continue;
            }
            // Normal from the gradient of reciprocal depth (background is 0), which points
            // into the nearer surface; the outline is half a pixel the other way.
            let d = |du: isize, dv: isize| {
                target.inv_depth[(i as isize + dv * w as isize + du) as usize]
            };
            let gx = (d(1, -1) + 2.0 * d(1, 0) + d(1, 1)) - (d(-1, -1) + 2.0 * d(-1, 0) + d(-1, 1));
            let gy = (d(-1, 1) + 2.0 * d(0, 1) + d(1, 1)) - (d(-1, -1) + 2.0 * d(0, -1) + d(1, -1));
            let g = Vec2::new(gx, gy);
            if g.length_squared() < 1e-12 {
                continue;
            }
            let outward = -g.normalize();
            if let Some((link, in_link)) = back(i) {
                self.points.push(ModelPoint {
                    link,
                    in_link,
                    kind: PointKind::Edge {
                        bin: orientation_bin(gx, gy),
                        normal: outward,
                        offset: 0.5 * outward,
                    },
                });
            }
        }
        // Surface pixels on a grid fine enough for the budget: one pitch for the whole robot,
        // or with `PerLink` one per link (a grid of pitch s keeps one pixel in s²).
        let (vr, ur) = (
            v0.max(1)..=v1.min(h.saturating_sub(2)),
            u0.max(1)..=u1.min(w.saturating_sub(2)),
        );
        let mut stride = 1;
        match sampling {
            Sampling::Even => {
                let covered: usize = (v0..=v1)
                    .map(|v| {
                        target.link[v * w + u0..=v * w + u1]
                            .iter()
                            .filter(|&&l| l != 0)
                            .count()
                    })
                    .sum();
                stride =
                    ((covered as f64 / max_surface.max(1) as f64).sqrt().ceil() as usize).max(1);
            }
            Sampling::PerLink => {
                self.per_link.clear();
                self.per_link.resize(links, 0);
                for v in vr.clone() {
                    for &l in &target.link[v * w + *ur.start()..=v * w + *ur.end()] {
                        if l != 0 {
                            self.per_link[l as usize - 1] += 1;
                        }
                    }
                }
                per_link_steps(&mut self.per_link, max_surface);
                for s in &mut self.per_link {
                    *s = ((*s as f64).sqrt().ceil() as usize).max(1);
                }
            }
        }
        for v in vr.step_by(stride) {
            for u in ur.clone().step_by(stride) {
                let i = v * w + u;
                if target.link[i] == 0 {
                    continue;
                }
                if sampling == Sampling::PerLink {
                    let s = self.per_link[target.link[i] as usize - 1];
                    if u % s != 0 || v % s != 0 {
                        continue;
                    }
                }
                // Normal from the neighbours' back-projections (all of the same link and
                // depth within a few centimetres: one surface).
                let p = |j: usize| {
                    let z = 1.0 / target.inv_depth[j];
                    camera.back_project((j % w) as u32, (j / w) as u32, z)
                };
                let z = 1.0 / target.inv_depth[i];
                if [i - 1, i + 1, i - w, i + w].iter().any(|&j| {
                    target.link[j] != target.link[i] || (1.0 / target.inv_depth[j] - z).abs() > 0.02
                }) {
                    continue;
                }
                let n = (p(i + 1) - p(i - 1)).cross(p(i + w) - p(i - w));
                if n.length_squared() < 1e-16 {
                    continue;
                }
                // Grazing surfaces are left out: a depth sensor loses them first (missing and
                // noisy depth at silhouettes), so their nearest observed points lie inwards
                // and would bias the fit.
                let ray = p(i).normalize();
                if n.normalize().dot(ray).abs() < 0.5 {
                    continue;
                }
                if let Some((link, in_link)) = back(i) {
                    let l = link_from_camera[link];
                    let normal = l.transform_vector3(n.normalize().as_dvec3()).as_vec3();
                    self.points.push(ModelPoint {
                        link,
                        in_link,
                        kind: PointKind::Surface { normal },
                    });
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::per_link_steps;

    /// Candidates kept by thinning `counts` with `steps` (every step-th of each link).
    fn kept(counts: &[usize], steps: &[usize]) -> Vec<usize> {
        counts
            .iter()
            .zip(steps)
            .map(|(c, s)| c.div_ceil(*s))
            .collect()
    }

    #[test]
    fn per_link_shares_keep_small_links_whole_and_split_the_rest_evenly() {
        let counts = [0, 10, 1000, 50, 3000];
        let mut steps = counts;
        per_link_steps(&mut steps, 400);
        let k = kept(&counts, &steps);
        // The small links keep everything; the two large ones share what is left (340) about
        // equally, and the total stays within the budget.
        assert_eq!((k[0], k[1], k[3]), (0, 10, 50), "{k:?}");
        assert!(
            (150..=170).contains(&k[2]) && (150..=170).contains(&k[4]),
            "{k:?}"
        );
        assert!(k.iter().sum::<usize>() <= 400, "{k:?}");
        // A budget larger than everything keeps everything.
        let mut steps = counts;
        per_link_steps(&mut steps, 10_000);
        assert_eq!(kept(&counts, &steps), counts.to_vec());
        // No candidates at all: nothing to divide, no panic.
        let mut none = [0usize; 3];
        per_link_steps(&mut none, 100);
        assert_eq!(none, [1, 1, 1]);
    }
}
