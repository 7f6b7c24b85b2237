//! The camera pose from keypoints alone: detect in the camera image, match against the
//! model database at a rough estimate, and solve RANSAC PnP on the matches. What the
//! servoing starts from when it is far from the truth (a guess, a lost track).

use glam::{DAffine3, DVec3};

use super::{
    DatabaseError, DescriptorKind, Keypoint, KeypointDatabase, KeypointMatch, MatchParams, Matcher,
    OrbDetector, OrbParams, PnpParams, solve_pnp_ransac,
};
use crate::render::PinholeCamera;
use crate::vvs::GrayImage;

/// Settings of keypoint localisation and of the keypoint residuals in the servoing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeypointParams {
    /// The detector: its pyramid and patch (levels, scale factor, patch radius) must be the
    /// database's; its threshold and count may differ.
    pub orb: OrbParams,
    /// The matcher.
    pub matching: MatchParams,
    /// The robust pose solver.
    pub pnp: PnpParams,
    /// Weight w of a keypoint's pixel residual against an edge's in the servoing's first
    /// iteration; it halves each iteration (paper C's conclusion: keypoints matter far from
    /// convergence, edges close to it), and keypoints drop out below 0.1. The residual is
    /// scaled by √w before the robust (Huber) weighting: within the Huber threshold a
    /// keypoint counts w times an edge, beyond it √w times.
    pub weight: f64,
}

impl Default for KeypointParams {
    fn default() -> Self {
        Self {
            // A lower threshold and more keypoints than the database's renders: the camera's
            // noise and the tracking mesh's coarser shading weaken the corners (in the
            // convergence study, 20 → 10 took 10° starts on the KUKA iiwa from 5–6 to 10 of
            // 10 converged).
            orb: OrbParams {
                fast_threshold: 10.0,
                max_keypoints: 1500,
                ..OrbParams::default()
            },
            matching: MatchParams::default(),
            pnp: PnpParams::default(),
            weight: 8.0,
        }
    }
}

/// A pose from keypoints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeypointPose {
    /// Camera-from-robot-base transform.
    pub camera_from_base: DAffine3,
    /// Keypoints detected in the image.
    pub detected: usize,
    /// Matches that passed the descriptor, viewpoint and size tests.
    pub matches: usize,
    /// Matches consistent with the pose.
    pub inliers: usize,
    /// RMS reprojection error of the inliers, px.
    pub rms_px: f64,
}

/// One keypoint correspondence: a model point on a link and where the image shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correspondence {
    /// The link.
    pub link: usize,
    /// The point in the link frame, m.
    pub in_link: DVec3,
    /// Its image position, px (continuous, pixel centres at +0.5).
    pub pixel: [f64; 2],
}

/// Database, detector and buffers.
#[derive(Debug)]
pub struct KeypointLocaliser {
    db: KeypointDatabase,
    size: (u32, u32),
    params: KeypointParams,
    detector: OrbDetector,
    found: Vec<Keypoint>,
    matcher: Matcher,
    matches: Vec<KeypointMatch>,
    camera_from_link: Vec<DAffine3>,
    points: Vec<DVec3>,
    pixels: Vec<[f64; 2]>,
    inliers: Vec<Correspondence>,
}

impl Clone for KeypointLocaliser {
    /// A localiser with the same database and settings (and fresh buffers).
    fn clone(&self) -> Self {
        Self {
            detector: OrbDetector::new(self.size.0, self.size.1, self.params.orb),
            size: self.size,
            db: self.db.clone(),
            params: self.params,
            found: Vec::new(),
            matcher: Matcher::default(),
            matches: Vec::new(),
            camera_from_link: self.camera_from_link.clone(),
            points: Vec::new(),
            pixels: Vec::new(),
            inliers: self.inliers.clone(),
        }
    }
}

impl KeypointLocaliser {
    /// A localiser with `db` for images of `camera`'s size; an error when the database's
    /// descriptors are not the detector's.
    pub fn new(
        db: KeypointDatabase,
        camera: &PinholeCamera,
        params: KeypointParams,
    ) -> Result<Self, DatabaseError> {
        let detector = DescriptorKind::of(&params.orb);
        if db.descriptor != detector {
            return Err(DatabaseError::Descriptor {
                built: db.descriptor,
                detector,
            });
        }
        Ok(Self {
            detector: OrbDetector::new(camera.width, camera.height, params.orb),
            size: (camera.width, camera.height),
            camera_from_link: vec![DAffine3::IDENTITY; db.links],
            db,
            params,
            found: Vec::new(),
            matcher: Matcher::default(),
            matches: Vec::new(),
            points: Vec::new(),
            pixels: Vec::new(),
            inliers: Vec::new(),
        })
    }

    /// The settings.
    pub fn params(&self) -> &KeypointParams {
        &self.params
    }

    /// The database.
    pub fn database(&self) -> &KeypointDatabase {
        &self.db
    }

    /// The inlier correspondences of the last [`Self::locate`] (empty if it failed).
    pub fn correspondences(&self) -> &[Correspondence] {
        &self.inliers
    }

    /// Forgets the last correspondences (a new image).
    pub fn clear(&mut self) {
        self.inliers.clear();
    }

    /// The camera pose from keypoints of `image` (grey levels) within `region` (level-0 box
    /// `[u0, u1, v0, v1]`, `None`: whole image), matched at the rough estimate
    /// `camera_from_base` with the links at `base_from_link`; `None` when too few matches
    /// agree on a pose.
    pub fn locate(
        &mut self,
        image: &GrayImage,
        region: Option<[u32; 4]>,
        base_from_link: &[DAffine3],
        camera_from_base: DAffine3,
        camera: &PinholeCamera,
    ) -> Option<KeypointPose> {
        self.inliers.clear();
        self.detector.detect(image, region, &mut self.found);
        self.camera_from_link.clear();
        self.camera_from_link
            .extend(base_from_link.iter().map(|p| camera_from_base * *p));
        self.matcher.match_into(
            &self.db,
            &self.found,
            &self.camera_from_link,
            camera,
            &self.params.matching,
            &mut self.matches,
        );
        self.points.clear();
        self.pixels.clear();
        for m in &self.matches {
            let k = &self.db.keypoints[m.model];
            let p = base_from_link.get(k.link as usize)?;
            self.points.push(p.transform_point3(k.position.as_dvec3()));
            let f = &self.found[m.image];
            self.pixels.push([f.x as f64, f.y as f64]);
        }
        tracing::debug!(
            detected = self.found.len(),
            matches = self.matches.len(),
            "keypoint matches"
        );
        let r = solve_pnp_ransac(&self.points, &self.pixels, camera, &self.params.pnp)?;
        for &i in &r.inliers {
            let k = &self.db.keypoints[self.matches[i].model];
            self.inliers.push(Correspondence {
                link: k.link as usize,
                in_link: k.position.as_dvec3(),
                pixel: self.pixels[i],
            });
        }
        Some(KeypointPose {
            camera_from_base: r.camera_from_world,
            detected: self.found.len(),
            matches: self.matches.len(),
            inliers: r.inliers.len(),
            rms_px: r.rms_px,
        })
    }
}
