//! Online matching of the camera image's keypoints against the model database (paper C,
//! Section III-C.3): nearest descriptor by Hamming distance with a ratio test, kept only when
//! consistent with the current estimate in viewpoint and detection size ("Matches that are
//! not consistent in terms of viewpoint and detection size are discarded") and, as a loose
//! prior, in image position.

use glam::{DAffine3, DVec3};

use super::{Keypoint, KeypointDatabase, hamming};
use crate::render::PinholeCamera;

/// Thresholds of the matcher.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatchParams {
    /// Lowe's ratio test: the best distance must be below this share of the second best
    /// (among model keypoints at a different place). Loose by default: on a textureless
    /// robot many places look alike, and RANSAC removes what the test lets through.
    pub ratio: f32,
    /// Largest Hamming distance of a match (of 256 bits).
    pub max_distance: u32,
    /// Largest angle between the stored viewing direction and the current one, degrees.
    pub max_view_angle_deg: f32,
    /// Largest ratio between the detected size and the size predicted at the current depth.
    pub scale_tolerance: f32,
    /// Largest distance between the detection and the model point's projection at the
    /// current estimate, px (a 10° error moves a robot 1.7 m away by about 90 px).
    pub max_pixel_distance: f32,
    /// Two model keypoints closer than this are the same place (seen from two views), m.
    pub same_place_m: f32,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self {
            ratio: 0.95,
            max_distance: 80,
            max_view_angle_deg: 40.0,
            scale_tolerance: 1.6,
            max_pixel_distance: 160.0,
            same_place_m: 0.01,
        }
    }
}

/// A match: an image keypoint and a model keypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeypointMatch {
    /// Index into the image's keypoints.
    pub image: usize,
    /// Index into [`KeypointDatabase::keypoints`].
    pub model: usize,
    /// Hamming distance of the descriptors.
    pub distance: u32,
}

/// A model keypoint the current estimate says could be seen: where and how large.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    model: usize,
    pixel: [f32; 2],
    size_px: f32,
    camera_point: DVec3,
}

/// The matcher's buffers, reused from frame to frame.
#[derive(Debug, Clone, Default)]
pub struct Matcher {
    candidates: Vec<Candidate>,
    link_eyes: Vec<DVec3>,
}

impl Matcher {
    /// Matches `image` keypoints against `db` for a robot whose links are at
    /// `camera_from_link` (the current estimate), into `out` (cleared first).
    pub fn match_into(
        &mut self,
        db: &KeypointDatabase,
        image: &[Keypoint],
        camera_from_link: &[DAffine3],
        camera: &PinholeCamera,
        params: &MatchParams,
        out: &mut Vec<KeypointMatch>,
    ) {
        out.clear();
        self.link_eyes.clear();
        self.link_eyes.extend(
            camera_from_link
                .iter()
                .map(|c| c.inverse().transform_point3(DVec3::ZERO)),
        );
        let cos_max = params.max_view_angle_deg.to_radians().cos() as f64;
        self.candidates.clear();
        for (i, k) in db.keypoints.iter().enumerate() {
            let l = k.link as usize;
            let Some(c) = camera_from_link.get(l) else {
                continue;
            };
            let pos = k.position.as_dvec3();
            let view = (self.link_eyes[l] - pos).normalize_or_zero();
            if view.dot(k.view.as_dvec3()) < cos_max {
                continue;
            }
            let x = c.transform_point3(pos);
            if x.z <= camera.near as f64 {
                continue;
            }
            let p = camera.project(x.as_vec3());
            self.candidates.push(Candidate {
                model: i,
                pixel: [p.x, p.y],
                size_px: k.metric_size * camera.fx / x.z as f32,
                camera_point: x,
            });
        }
        let r2 = params.max_pixel_distance * params.max_pixel_distance;
        let same2 = (params.same_place_m as f64).powi(2);
        for (ii, kp) in image.iter().enumerate() {
            let mut best: Option<(u32, usize)> = None;
            let mut second = u32::MAX;
            for (ci, c) in self.candidates.iter().enumerate() {
                let (dx, dy) = (c.pixel[0] - kp.x, c.pixel[1] - kp.y);
                if dx * dx + dy * dy > r2 {
                    continue;
                }
                let s = kp.size / c.size_px;
                if !(s <= params.scale_tolerance && s * params.scale_tolerance >= 1.0) {
                    continue;
                }
                let d = hamming(&kp.descriptor, &db.keypoints[c.model].descriptor);
                match best {
                    Some((bd, bi)) if d >= bd => {
                        let elsewhere = self.candidates[bi]
                            .camera_point
                            .distance_squared(c.camera_point)
                            > same2;
                        if elsewhere {
                            second = second.min(d);
                        }
                    }
                    _ => {
                        if let Some((bd, bi)) = best {
                            let elsewhere = self.candidates[bi]
                                .camera_point
                                .distance_squared(c.camera_point)
                                > same2;
                            if elsewhere {
                                second = second.min(bd);
                            }
                        }
                        best = Some((d, ci));
                    }
                }
            }
            if let Some((d, ci)) = best
                && d <= params.max_distance
                && (second == u32::MAX || (d as f32) < params.ratio * second as f32)
            {
                out.push(KeypointMatch {
                    image: ii,
                    model: self.candidates[ci].model,
                    distance: d,
                });
            }
        }
    }
}
