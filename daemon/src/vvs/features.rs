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
}

impl ModelFeatures {
    /// Makes room for a rendering of `pixels` pixels, `points` sampled points and `links`
    /// links, so that sampling allocates nothing.
    pub fn reserve(&mut self, pixels: usize, points: usize, links: usize) {
        self.candidates
            .reserve(pixels.saturating_sub(self.candidates.len()));
        self.points
            .reserve(points.saturating_sub(self.points.len()));
        self.link_from_camera
            .reserve(links.saturating_sub(self.link_from_camera.len()));
    }

    /// Samples up to `max_edges` edge points and `max_surface` surface points from `target`
    /// (rendered with links at `camera_from_link`).
    pub fn sample(
        &mut self,
        target: &RenderTarget,
        camera: &PinholeCamera,
        camera_from_link: &[DAffine3],
        max_edges: usize,
        max_surface: usize,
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
        let step = self.candidates.len().div_ceil(max_edges.max(1)).max(1);
        for k in (0..self.candidates.len()).step_by(step) {
            let i = self.candidates[k] as usize;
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
        // Surface pixels on a grid fine enough for the budget.
        let covered: usize = (v0..=v1)
            .map(|v| {
                target.link[v * w + u0..=v * w + u1]
                    .iter()
                    .filter(|&&l| l != 0)
                    .count()
            })
            .sum();
        let stride = ((covered as f64 / max_surface.max(1) as f64).sqrt().ceil() as usize).max(1);
        for v in (v0.max(1)..=v1.min(h.saturating_sub(2))).step_by(stride) {
            for u in (u0.max(1)..=u1.min(w.saturating_sub(2))).step_by(stride) {
                let i = v * w + u;
                if target.link[i] == 0 {
                    continue;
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
