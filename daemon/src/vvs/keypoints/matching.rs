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

/// A model keypoint the current estimate says could be seen. Where and how large it would
/// be are kept apart, in [`Matcher`]'s columns: the tests on them reject most candidates, and
/// read from columns they run eight at a time.
#[derive(Debug, Clone, Copy)]
struct Candidate {
    /// The model keypoint's descriptor, copied: read for every image keypoint, and the
    /// database entries it came from are scattered over megabytes.
    descriptor: [u64; 4],
    model: usize,
    camera_point: DVec3,
}

/// The matcher's buffers, reused from frame to frame.
#[derive(Debug, Clone, Default)]
pub struct Matcher {
    candidates: Vec<Candidate>,
    /// Predicted pixel column, row and detection size of each candidate, px.
    pixel_x: Vec<f32>,
    pixel_y: Vec<f32>,
    size_px: Vec<f32>,
    link_eyes: Vec<DVec3>,
}

/// The best and second-best candidate of one image keypoint so far.
struct Best {
    best: Option<(u32, usize)>,
    second: u32,
}

impl Best {
    const NONE: Self = Self {
        best: None,
        second: u32::MAX,
    };

    /// Offers candidate `ci` at Hamming distance `d`; the second best counts only at another
    /// place than the best.
    #[inline(always)]
    fn offer(&mut self, d: u32, ci: usize, candidates: &[Candidate], same2: f64) {
        let elsewhere = |bi: usize| {
            candidates[bi]
                .camera_point
                .distance_squared(candidates[ci].camera_point)
                > same2
        };
        match self.best {
            Some((bd, bi)) if d >= bd => {
                if elsewhere(bi) {
                    self.second = self.second.min(d);
                }
            }
            _ => {
                if let Some((bd, bi)) = self.best
                    && elsewhere(bi)
                {
                    self.second = self.second.min(bd);
                }
                self.best = Some((d, ci));
            }
        }
    }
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
        self.pixel_x.clear();
        self.pixel_y.clear();
        self.size_px.clear();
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
                camera_point: x,
            });
            self.pixel_x.push(p.x);
            self.pixel_y.push(p.y);
            self.size_px.push(k.metric_size * camera.fx / x.z as f32);
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU has AVX2 and POPCNT (just detected).
            unsafe { self.match_candidates_avx2(image, params, out) };
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("popcnt") {
            // SAFETY: the CPU has POPCNT (just detected).
            unsafe { self.match_candidates_popcnt(image, params, out) };
            return;
        }
        self.match_candidates(image, params, out);
    }

    /// Offers `kp` each candidate of `range` that passes the position and size tests.
    #[inline(always)]
    fn offer_each(
        &self,
        kp: &Keypoint,
        range: std::ops::Range<usize>,
        params: &MatchParams,
        best: &mut Best,
    ) {
        let r2 = params.max_pixel_distance * params.max_pixel_distance;
        let (tolerance, same2) = (params.scale_tolerance, (params.same_place_m as f64).powi(2));
        for ci in range {
            let (dx, dy) = (self.pixel_x[ci] - kp.x, self.pixel_y[ci] - kp.y);
            if dx * dx + dy * dy > r2 {
                continue;
            }
            let s = kp.size / self.size_px[ci];
            if s <= tolerance && s * tolerance >= 1.0 {
                let d = hamming(&kp.descriptor, &self.candidates[ci].descriptor);
                best.offer(d, ci, &self.candidates, same2);
            }
        }
    }

    /// [`Self::match_candidates`] with the position and size tests run on eight candidates at
    /// once (the same operations in the same order, so the same matches), and POPCNT for the
    /// Hamming distances of those that pass.
    ///
    /// # Safety
    /// The CPU must have AVX2 and POPCNT.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,popcnt")]
    unsafe fn match_candidates_avx2(
        &self,
        image: &[Keypoint],
        params: &MatchParams,
        out: &mut Vec<KeypointMatch>,
    ) {
        use std::arch::x86_64::*;
        let r2 = params.max_pixel_distance * params.max_pixel_distance;
        let same2 = (params.same_place_m as f64).powi(2);
        let n = self.candidates.len();
        let whole = n - n % 8;
        let (vr2, tol, one) = (
            _mm256_set1_ps(r2),
            _mm256_set1_ps(params.scale_tolerance),
            _mm256_set1_ps(1.0),
        );
        for (ii, kp) in image.iter().enumerate() {
            let mut best = Best::NONE;
            let (kx, ky, ks) = (
                _mm256_set1_ps(kp.x),
                _mm256_set1_ps(kp.y),
                _mm256_set1_ps(kp.size),
            );
            for base in (0..whole).step_by(8) {
                // SAFETY: base + 8 <= n, the length of the three columns.
                let (x, y, size) = unsafe {
                    (
                        _mm256_loadu_ps(self.pixel_x.as_ptr().add(base)),
                        _mm256_loadu_ps(self.pixel_y.as_ptr().add(base)),
                        _mm256_loadu_ps(self.size_px.as_ptr().add(base)),
                    )
                };
                let (dx, dy) = (_mm256_sub_ps(x, kx), _mm256_sub_ps(y, ky));
                let d2 = _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy));
                // `!(d2 > r2)`, as the scalar test: unordered (NaN) passes it.
                let near = _mm256_cmp_ps::<_CMP_NGT_UQ>(d2, vr2);
                let s = _mm256_div_ps(ks, size);
                let sized = _mm256_and_ps(
                    _mm256_cmp_ps::<_CMP_LE_OQ>(s, tol),
                    _mm256_cmp_ps::<_CMP_GE_OQ>(_mm256_mul_ps(s, tol), one),
                );
                let mut lanes = _mm256_movemask_ps(_mm256_and_ps(near, sized)) as u32;
                while lanes != 0 {
                    let ci = base + lanes.trailing_zeros() as usize;
                    lanes &= lanes - 1;
                    let d = hamming(&kp.descriptor, &self.candidates[ci].descriptor);
                    best.offer(d, ci, &self.candidates, same2);
                }
            }
            self.offer_each(kp, whole..n, params, &mut best);
            self.keep(ii, best, params, out);
        }
    }

    /// Keeps image keypoint `ii`'s best candidate when it passes the distance and ratio tests.
    #[inline(always)]
    fn keep(&self, ii: usize, best: Best, params: &MatchParams, out: &mut Vec<KeypointMatch>) {
        if let Some((d, ci)) = best.best
            && d <= params.max_distance
            && (best.second == u32::MAX || (d as f32) < params.ratio * best.second as f32)
        {
            out.push(KeypointMatch {
                image: ii,
                model: self.candidates[ci].model,
                distance: d,
            });
        }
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
        for (ii, kp) in image.iter().enumerate() {
            let mut best = Best::NONE;
            self.offer_each(kp, 0..self.candidates.len(), params, &mut best);
            self.keep(ii, best, params, out);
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

    #[test]
    fn the_vector_tests_keep_the_same_matches_as_the_scalar_ones() {
        #[cfg(target_arch = "x86_64")]
        {
            if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("popcnt")) {
                eprintln!("no AVX2 and POPCNT on this CPU: one path only, nothing to compare");
                return;
            }
            // 1003 candidates (not a multiple of eight) over the image, descriptors from 60
            // prototypes so that the ratio test has rivals; image keypoints near some of them.
            let mut rng = 0x2545_f491_4f6c_dd1du64;
            let mut next = move || {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                (rng >> 11) as f32 / (1u64 << 53) as f32
            };
            let mut m = Matcher::default();
            for ci in 0..1003 {
                let mut d = descriptor((next() * 60.0) as u64);
                d[ci % 4] ^= 1 << (ci % 64);
                m.candidates.push(Candidate {
                    descriptor: d,
                    model: ci,
                    camera_point: DVec3::new(next() as f64, next() as f64, 1.0 + next() as f64),
                });
                m.pixel_x.push(640.0 * next());
                m.pixel_y.push(480.0 * next());
                m.size_px.push(8.0 + 40.0 * next());
            }
            let image: Vec<Keypoint> = (0..300)
                .map(|i| {
                    let c = (next() * 1003.0) as usize;
                    let mut descriptor = m.candidates[c].descriptor;
                    descriptor[1] ^= (i as u64) & 0xff;
                    Keypoint {
                        x: m.pixel_x[c] + 300.0 * (next() - 0.5),
                        y: m.pixel_y[c] + 300.0 * (next() - 0.5),
                        level: 0,
                        size: m.size_px[c] * (0.5 + 1.5 * next()),
                        angle: 0.0,
                        response: 1.0,
                        descriptor,
                    }
                })
                .collect();
            let params = MatchParams::default();
            let (mut scalar, mut vector) = (Vec::new(), Vec::new());
            m.match_candidates(&image, &params, &mut scalar);
            // SAFETY: the CPU has AVX2 and POPCNT (checked above).
            unsafe { m.match_candidates_avx2(&image, &params, &mut vector) };
            assert!(
                scalar.len() > 50,
                "{} matches: too few to compare",
                scalar.len()
            );
            assert_eq!(scalar, vector);
        }
    }
}
