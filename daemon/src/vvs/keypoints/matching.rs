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
    /// The model keypoint's descriptor, copied: read for every image keypoint, and the
    /// database entries it came from are scattered over megabytes.
    descriptor: [u64; 4],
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
                descriptor: k.descriptor,
                model: i,
                pixel: [p.x, p.y],
                size_px: k.metric_size * camera.fx / x.z as f32,
                camera_point: x,
            });
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU has POPCNT (just detected).
            unsafe { self.match_candidates_popcnt(image, params, out) };
            return;
        }
        self.match_candidates(image, params, out);
    }

    /// [`Self::match_candidates`] compiled with the POPCNT instruction: the Hamming distances
    /// are most of the matching, and the x86-64 baseline counts bits in a dozen instructions
    /// per word instead of one.
    ///
    /// # Safety
    /// The CPU must have POPCNT.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "popcnt")]
    unsafe fn match_candidates_popcnt(
        &self,
        image: &[Keypoint],
        params: &MatchParams,
        out: &mut Vec<KeypointMatch>,
    ) {
        self.match_candidates(image, params, out);
    }

    /// Each image keypoint's best candidate, kept when it passes the tests.
    #[inline(always)]
    fn match_candidates(
        &self,
        image: &[Keypoint],
        params: &MatchParams,
        out: &mut Vec<KeypointMatch>,
    ) {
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
                let d = hamming(&kp.descriptor, &c.descriptor);
                // The second best counts only at another place than the best.
                let elsewhere = |bi: usize| {
                    self.candidates[bi]
                        .camera_point
                        .distance_squared(c.camera_point)
                        > same2
                };
                match best {
                    Some((bd, bi)) if d >= bd => {
                        if elsewhere(bi) {
                            second = second.min(d);
                        }
                    }
                    _ => {
                        if let Some((bd, bi)) = best
                            && elsewhere(bi)
                        {
                            second = second.min(bd);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vvs::keypoints::{DescriptorKind, ModelKeypoint, OrbParams};
    use glam::Vec3;

    fn descriptor(seed: u64) -> [u64; 4] {
        let mut x = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
        std::array::from_fn(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        })
    }

    /// One link at the origin seen by a camera 1.5 m down its z axis; model keypoints on its
    /// face towards the camera.
    fn scene() -> (KeypointDatabase, Vec<DAffine3>, PinholeCamera) {
        let camera = PinholeCamera::kinect_640x480();
        let pose = DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.5));
        let keypoints = (0..4)
            .map(|i| ModelKeypoint {
                link: 0,
                position: Vec3::new(0.1 * i as f32 - 0.15, 0.05, 0.0),
                view: Vec3::new(0.0, 0.0, -1.0),
                metric_size: 0.1,
                descriptor: descriptor(i),
            })
            .collect();
        let db = KeypointDatabase {
            robot: "r".into(),
            links: 1,
            descriptor: DescriptorKind::of(&OrbParams::default()),
            keypoints,
        };
        (db, vec![pose], camera)
    }

    fn seen(db: &KeypointDatabase, pose: &DAffine3, camera: &PinholeCamera, i: usize) -> Keypoint {
        let k = &db.keypoints[i];
        let x = pose.transform_point3(k.position.as_dvec3());
        let p = camera.project(x.as_vec3());
        Keypoint {
            x: p.x + 3.0,
            y: p.y - 2.0,
            level: 0,
            size: k.metric_size * camera.fx / x.z as f32,
            angle: 0.0,
            response: 1.0,
            descriptor: k.descriptor,
        }
    }

    #[test]
    fn matches_are_found_by_descriptor_and_refused_by_view_size_position_and_distance() {
        let (db, poses, camera) = scene();
        let params = MatchParams::default();
        let mut m = Matcher::default();
        let mut out = Vec::new();
        // Every keypoint where the model says, with its own descriptor (a few bits flipped).
        let mut image: Vec<Keypoint> = (0..4).map(|i| seen(&db, &poses[0], &camera, i)).collect();
        image[2].descriptor[0] ^= 0b1011;
        m.match_into(&db, &image, &poses, &camera, &params, &mut out);
        let pairs: Vec<(usize, usize)> = out.iter().map(|k| (k.image, k.model)).collect();
        assert_eq!(pairs, vec![(0, 0), (1, 1), (2, 2), (3, 3)]);
        assert_eq!(out[2].distance, 3);
        // Too large, too far from the projection, or a foreign descriptor: no match.
        image[0].size *= 2.0;
        image[1].x += 200.0;
        image[3].descriptor = descriptor(99);
        m.match_into(&db, &image, &poses, &camera, &params, &mut out);
        let pairs: Vec<(usize, usize)> = out.iter().map(|k| (k.image, k.model)).collect();
        assert_eq!(pairs, vec![(2, 2)]);
        // Seen from the side (60° from the stored view): nothing passes the viewpoint test.
        let side = DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.5))
            * DAffine3::from_rotation_y(60f64.to_radians());
        let image: Vec<Keypoint> = (0..4).map(|i| seen(&db, &side, &camera, i)).collect();
        m.match_into(&db, &image, &[side], &camera, &params, &mut out);
        assert!(out.is_empty(), "{out:?}");
    }

    #[test]
    fn the_ratio_test_refuses_a_keypoint_that_fits_two_places() {
        let (mut db, poses, camera) = scene();
        // Keypoint 1 looks like keypoint 0 (another place): ambiguous.
        db.keypoints[1].descriptor = db.keypoints[0].descriptor;
        db.keypoints[1].descriptor[3] ^= 1;
        // An image keypoint 10 bits from the first and 11 from the second.
        let mut image = vec![seen(&db, &poses[0], &camera, 0)];
        image[0].descriptor[2] ^= 0x3ff;
        let mut out = Vec::new();
        let strict = MatchParams {
            ratio: 0.8,
            ..MatchParams::default()
        };
        Matcher::default().match_into(&db, &image, &poses, &camera, &strict, &mut out);
        assert!(out.is_empty(), "{out:?}");
        // The same descriptor stored twice for one place (two views) is not ambiguous.
        db.keypoints[1].position = db.keypoints[0].position;
        Matcher::default().match_into(&db, &image, &poses, &camera, &strict, &mut out);
        assert_eq!(out.len(), 1);
    }
}
