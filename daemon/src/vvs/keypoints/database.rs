//! The offline keypoint database of paper C, Section III-C.3: "we enrich our CAD model with
//! pre-detected SURF features … for each feature we record its 3D position within the CAD
//! model, together with information about the viewpoint, the detection size and the feature
//! descriptor". Here: ORB keypoints detected on shaded renders of the model (its URDF
//! material colours, Lambert shading with the light at the camera, the simulated camera's
//! formula) from many viewpoints and joint configurations, each kept with its link, its
//! position and viewing direction in that link's frame, and its metric size.

use std::io::{Read, Write};
use std::ops::ControlFlow;
use std::path::Path;

use glam::{DVec3, Vec3};
use rand::{Rng, SeedableRng, rngs::SmallRng};

use super::{Keypoint, OrbDetector, OrbParams, pattern_fingerprint};
use crate::model::RobotModel;
use crate::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget, lambert_shade, look_at};
use crate::vvs::{GrayImage, luma};

/// One model keypoint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelKeypoint {
    /// The link it lies on.
    pub link: u16,
    /// Its position in the link frame, m.
    pub position: Vec3,
    /// Unit direction from the point towards the camera that saw it, link frame.
    pub view: Vec3,
    /// Its patch diameter in metres at the point (detection size × depth / focal length).
    pub metric_size: f32,
    /// ORB descriptor.
    pub descriptor: [u64; 4],
}

/// How the database is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DatabaseParams {
    /// Views rendered per joint configuration.
    pub views: usize,
    /// Camera distance from the robot's centre, m (uniform in this range).
    pub distance_m: (f64, f64),
    /// Camera elevation above the robot's centre, degrees (uniform in this range).
    pub elevation_deg: (f64, f64),
    /// Grey level of the background of the renders (the camera's scene is unknown).
    pub background: f32,
    /// Colour of links whose URDF names no material (linear RGB, 0–1).
    pub default_colour: [f32; 3],
    /// The detector.
    pub orb: OrbParams,
    /// Random viewpoints' seed.
    pub seed: u64,
}

impl Default for DatabaseParams {
    fn default() -> Self {
        Self {
            views: 48,
            distance_m: (1.2, 2.4),
            elevation_deg: (5.0, 55.0),
            background: 100.0,
            default_colour: [0.6, 0.6, 0.6],
            orb: OrbParams::default(),
            seed: 7,
        }
    }
}

/// Why a database could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum DatabaseError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// The file is not a keypoint database, or a damaged one.
    #[error("{path}: not a glance keypoint database ({message})")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The database's descriptors are not the detector's.
    #[error("keypoint database computed with {built:?}, the detector computes {detector:?}")]
    Descriptor {
        /// The database's.
        built: DescriptorKind,
        /// The detector's.
        detector: DescriptorKind,
    },
    /// The database was built for another robot.
    #[error(
        "{path}: built for robot '{built_for}' ({built_links} links), not '{robot}' ({links} links)"
    )]
    WrongRobot {
        /// The file.
        path: String,
        /// The robot it was built for.
        built_for: String,
        /// Its link count.
        built_links: usize,
        /// The robot it was loaded for.
        robot: String,
        /// Its link count.
        links: usize,
    },
}

/// What a database's descriptors were computed with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescriptorKind {
    /// Patch radius, px.
    pub patch_radius: u32,
    /// Pyramid levels.
    pub levels: u32,
    /// Scale between levels.
    pub scale_factor: f32,
    /// [`pattern_fingerprint`] of the comparison pattern.
    pub fingerprint: u64,
}

impl DescriptorKind {
    /// The descriptor of a detector with `params`.
    pub fn of(params: &OrbParams) -> Self {
        Self {
            patch_radius: params.patch_radius as u32,
            levels: params.levels as u32,
            scale_factor: params.scale_factor,
            fingerprint: pattern_fingerprint(params.patch_radius),
        }
    }
}

/// Model keypoints of one robot.
#[derive(Debug, Clone, PartialEq)]
pub struct KeypointDatabase {
    /// The robot's name.
    pub robot: String,
    /// Its link count (a database only fits the robot it was built for).
    pub links: usize,
    /// The detector's descriptor: patch radius, pyramid levels and scale factor, and the
    /// comparison pattern's [`pattern_fingerprint`]; matching needs the same.
    pub descriptor: DescriptorKind,
    /// The keypoints.
    pub keypoints: Vec<ModelKeypoint>,
}

const MAGIC: &[u8; 8] = b"GLANCEKP";
const VERSION: u32 = 1;

impl KeypointDatabase {
    /// Builds the database of `robot` drawn as `scene`, seen by `camera`, at each of the
    /// joint vectors `configurations`; `progress(done, total)` after each render.
    pub fn build(
        robot: &RobotModel,
        scene: &RenderScene,
        camera: &PinholeCamera,
        configurations: &[Vec<f64>],
        params: &DatabaseParams,
        mut progress: impl FnMut(usize, usize),
    ) -> Self {
        let keep_going = |done, total| {
            progress(done, total);
            ControlFlow::Continue(())
        };
        Self::build_until(robot, scene, camera, configurations, params, keep_going)
            .expect("a build that is never stopped ends with a database")
    }

    /// [`Self::build`] that stops when `progress(done, total)`, called after each render,
    /// breaks (e.g. the tracker that wanted the database is gone); `None` if it stopped.
    pub fn build_until(
        robot: &RobotModel,
        scene: &RenderScene,
        camera: &PinholeCamera,
        configurations: &[Vec<f64>],
        params: &DatabaseParams,
        mut progress: impl FnMut(usize, usize) -> ControlFlow<()>,
    ) -> Option<Self> {
        let mut rng = SmallRng::seed_from_u64(params.seed);
        let mut raster = Rasterizer::new(scene);
        let mut target = RenderTarget::new(camera);
        let mut image = GrayImage::new(camera.width, camera.height);
        let mut detector = OrbDetector::new(camera.width, camera.height, params.orb);
        let mut found: Vec<Keypoint> = Vec::new();
        let link_luma: Vec<f32> = (0..robot.links.len())
            .map(|l| 255.0 * luma(robot.link_colour(l).unwrap_or(params.default_colour)))
            .collect();
        let mut keypoints = Vec::new();
        let total = configurations.len() * params.views;
        let mut done = 0;
        for q in configurations {
            let poses = robot.forward_kinematics(q);
            let centre = poses.iter().map(|p| p.translation).sum::<DVec3>() / poses.len() as f64;
            for _ in 0..params.views {
                let azimuth = rng.random_range(0.0..std::f64::consts::TAU);
                let elevation = rng
                    .random_range(params.elevation_deg.0..=params.elevation_deg.1)
                    .to_radians();
                let distance = rng.random_range(params.distance_m.0..=params.distance_m.1);
                let jitter = DVec3::new(
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                    rng.random_range(-0.05..0.05),
                );
                let look = centre + jitter;
                let eye = look
                    + distance
                        * DVec3::new(
                            elevation.cos() * azimuth.cos(),
                            elevation.cos() * azimuth.sin(),
                            elevation.sin(),
                        );
                done += 1;
                let Some(camera_from_base) = look_at(eye, look) else {
                    continue;
                };
                raster.render(scene, &poses, &camera_from_base, camera, &mut target);
                shade_into(&target, camera, &link_luma, params.background, &mut image);
                let Some([u0, u1, v0, v1]) = target.drawn_bounds() else {
                    if progress(done, total).is_break() {
                        return None;
                    }
                    continue;
                };
                let m = 8;
                let region = [
                    u0.saturating_sub(m),
                    (u1 + m).min(camera.width - 1),
                    v0.saturating_sub(m),
                    (v1 + m).min(camera.height - 1),
                ];
                detector.detect(&image, Some(region), &mut found);
                for k in &found {
                    let Some((u, v)) = nearest_drawn(&target, k.x, k.y, 2) else {
                        continue; // a corner of the background
                    };
                    let (Some(z), Some(link)) = (target.depth(u, v), target.link_at(u, v)) else {
                        continue;
                    };
                    let p = camera.back_project(u, v, z).as_dvec3();
                    let link_from_camera = (camera_from_base * poses[link]).inverse();
                    let position = link_from_camera.transform_point3(p);
                    let eye_in_link = link_from_camera.transform_point3(DVec3::ZERO);
                    keypoints.push(ModelKeypoint {
                        link: link as u16,
                        position: position.as_vec3(),
                        view: (eye_in_link - position).normalize().as_vec3(),
                        metric_size: k.size * z / camera.fx,
                        descriptor: k.descriptor,
                    });
                }
                if progress(done, total).is_break() {
                    return None;
                }
            }
        }
        Some(Self {
            robot: robot.name.clone(),
            links: robot.links.len(),
            descriptor: DescriptorKind::of(&params.orb),
            keypoints,
        })
    }

    /// Writes the database to `path` (a small binary format: magic, version, robot, then
    /// the keypoints little-endian).
    pub fn save(&self, path: &Path) -> Result<(), DatabaseError> {
        let io = |source| DatabaseError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut out = Vec::with_capacity(64 + self.keypoints.len() * 64);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(self.robot.len() as u32).to_le_bytes());
        out.extend_from_slice(self.robot.as_bytes());
        out.extend_from_slice(&(self.links as u32).to_le_bytes());
        let d = &self.descriptor;
        out.extend_from_slice(&d.patch_radius.to_le_bytes());
        out.extend_from_slice(&d.levels.to_le_bytes());
        out.extend_from_slice(&d.scale_factor.to_le_bytes());
        out.extend_from_slice(&d.fingerprint.to_le_bytes());
        out.extend_from_slice(&(self.keypoints.len() as u64).to_le_bytes());
        for k in &self.keypoints {
            out.extend_from_slice(&k.link.to_le_bytes());
            for x in k.position.to_array().into_iter().chain(k.view.to_array()) {
                out.extend_from_slice(&x.to_le_bytes());
            }
            out.extend_from_slice(&k.metric_size.to_le_bytes());
            for d in k.descriptor {
                out.extend_from_slice(&d.to_le_bytes());
            }
        }
        std::fs::File::create(path)
            .and_then(|mut f| f.write_all(&out))
            .map_err(io)
    }

    /// Reads a database written by [`Self::save`].
    pub fn load(path: &Path) -> Result<Self, DatabaseError> {
        let name = path.display().to_string();
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|source| DatabaseError::Io {
                path: name.clone(),
                source,
            })?;
        let bad = |message: String| DatabaseError::Format {
            path: name.clone(),
            message,
        };
        let mut r = Reader {
            bytes: &bytes,
            at: 0,
        };
        if r.take(8).map(|m| m != MAGIC).unwrap_or(true) {
            return Err(bad("no GLANCEKP header".into()));
        }
        let version = r.u32().ok_or_else(|| bad("truncated header".into()))?;
        if version != VERSION {
            return Err(bad(format!(
                "version {version}, this glance reads {VERSION}"
            )));
        }
        let len = r.u32().ok_or_else(|| bad("truncated header".into()))? as usize;
        let robot = r
            .take(len)
            .and_then(|b| std::str::from_utf8(b).ok())
            .ok_or_else(|| bad("robot name truncated or not UTF-8".into()))?
            .to_string();
        let links = r.u32().ok_or_else(|| bad("truncated header".into()))? as usize;
        let descriptor = (|| {
            Some(DescriptorKind {
                patch_radius: r.u32()?,
                levels: r.u32()?,
                scale_factor: r.f32()?,
                fingerprint: r.u64()?,
            })
        })()
        .ok_or_else(|| bad("truncated header".into()))?;
        let count = r.u64().ok_or_else(|| bad("truncated header".into()))? as usize;
        const RECORD: usize = 2 + 7 * 4 + 32;
        if links > u16::MAX as usize + 1 {
            return Err(bad(format!("{links} links: at most 65536")));
        }
        if count.checked_mul(RECORD) != Some(bytes.len() - r.at) {
            return Err(bad(format!(
                "{count} keypoints of {RECORD} bytes after the header, the file has {}",
                bytes.len() - r.at
            )));
        }
        let mut keypoints = Vec::with_capacity(count);
        for i in 0..count {
            let truncated = || bad(format!("keypoint {i} truncated"));
            let link = r.u16().ok_or_else(truncated)?;
            let mut f = [0f32; 7];
            for x in &mut f {
                *x = r.f32().ok_or_else(truncated)?;
            }
            let mut descriptor = [0u64; 4];
            for d in &mut descriptor {
                *d = r.u64().ok_or_else(truncated)?;
            }
            if link as usize >= links || !f.iter().all(|x| x.is_finite()) {
                return Err(bad(format!(
                    "keypoint {i}: link {link} of {links} or a non-finite value"
                )));
            }
            keypoints.push(ModelKeypoint {
                link,
                position: Vec3::new(f[0], f[1], f[2]),
                view: Vec3::new(f[3], f[4], f[5]),
                metric_size: f[6],
                descriptor,
            });
        }
        Ok(Self {
            robot,
            links,
            descriptor,
            keypoints,
        })
    }

    /// [`Self::load`], checked against the robot it is for.
    pub fn load_for(path: &Path, robot: &RobotModel) -> Result<Self, DatabaseError> {
        let db = Self::load(path)?;
        if db.robot != robot.name || db.links != robot.links.len() {
            return Err(DatabaseError::WrongRobot {
                path: path.display().to_string(),
                built_for: db.robot,
                built_links: db.links,
                robot: robot.name.clone(),
                links: robot.links.len(),
            });
        }
        Ok(db)
    }
}

/// `n` joint configurations for a database: the robot's home, then each movable joint
/// uniform in the middle half of its range (a full turn where it has no limits), seeded.
pub fn sample_configurations(robot: &RobotModel, n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SmallRng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let mut q = robot.home();
            if i > 0 {
                for (x, j) in q.iter_mut().zip(robot.movable_joints()) {
                    let (lo, hi) = j
                        .limits
                        .unwrap_or((-std::f64::consts::PI, std::f64::consts::PI));
                    let (c, h) = (0.5 * (lo + hi), 0.25 * (hi - lo));
                    *x = c + rng.random_range(-h..=h);
                }
            }
            q
        })
        .collect()
}

/// Grey levels of a rendering as the camera would see it: each link's luma times its Lambert
/// shade, `background` elsewhere.
pub fn shade_into(
    target: &RenderTarget,
    camera: &PinholeCamera,
    link_luma: &[f32],
    background: f32,
    out: &mut GrayImage,
) {
    let w = camera.width;
    for v in 0..camera.height {
        for u in 0..w {
            let i = (v * w + u) as usize;
            out.data[i] = match target.link_at(u, v) {
                Some(l) => {
                    link_luma.get(l).copied().unwrap_or(150.0) * lambert_shade(target, camera, u, v)
                }
                None => background,
            };
        }
    }
}

/// The drawn pixel nearest to continuous position (x, y) within `radius` pixels.
fn nearest_drawn(target: &RenderTarget, x: f32, y: f32, radius: i64) -> Option<(u32, u32)> {
    let (cu, cv) = (x.floor() as i64, y.floor() as i64);
    let mut best: Option<(i64, (u32, u32))> = None;
    for dv in -radius..=radius {
        for du in -radius..=radius {
            let (u, v) = (cu + du, cv + dv);
            if u < 0 || v < 0 || u >= target.width as i64 || v >= target.height as i64 {
                continue;
            }
            let d = du * du + dv * dv;
            if target.silhouette(u as u32, v as u32) && best.is_none_or(|b| d < b.0) {
                best = Some((d, (u as u32, v as u32)));
            }
        }
    }
    best.map(|b| b.1)
}

/// Little-endian reads from a byte slice.
struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let b = self.bytes.get(self.at..self.at.checked_add(n)?)?;
        self.at += n;
        Some(b)
    }
    fn u16(&mut self) -> Option<u16> {
        Some(u16::from_le_bytes(self.take(2)?.try_into().ok()?))
    }
    fn u32(&mut self) -> Option<u32> {
        Some(u32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
    fn u64(&mut self) -> Option<u64> {
        Some(u64::from_le_bytes(self.take(8)?.try_into().ok()?))
    }
    fn f32(&mut self) -> Option<f32> {
        Some(f32::from_le_bytes(self.take(4)?.try_into().ok()?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::embedded_robot;

    /// The embedded robot, its scene, and a small build's settings: 2 configurations × 3
    /// views.
    fn small_setup() -> (RobotModel, RenderScene, DatabaseParams, Vec<Vec<f64>>) {
        let robot = embedded_robot();
        let scene = RenderScene::from_robot(&robot);
        let params = DatabaseParams {
            views: 3,
            ..DatabaseParams::default()
        };
        let q = sample_configurations(&robot, 2, 1);
        (robot, scene, params, q)
    }

    fn small() -> (RobotModel, KeypointDatabase) {
        let (robot, scene, params, q) = small_setup();
        let camera = PinholeCamera::kinect_640x480();
        let db = KeypointDatabase::build(&robot, &scene, &camera, &q, &params, |_, _| {});
        (robot, db)
    }

    fn temp(name: &str) -> std::path::PathBuf {
        std::env::temp_dir().join(format!("glance-db-{}-{name}", std::process::id()))
    }

    #[test]
    fn a_build_stops_when_its_progress_breaks() {
        let (robot, scene, params, q) = small_setup();
        let camera = PinholeCamera::kinect_640x480();
        let mut calls = Vec::new();
        let stopped =
            KeypointDatabase::build_until(&robot, &scene, &camera, &q, &params, |done, total| {
                calls.push((done, total));
                if done == 2 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
        assert!(stopped.is_none());
        // Stopped after the second of six renders, not at the end.
        assert_eq!(calls, [(1, 6), (2, 6)]);
    }

    #[test]
    fn keypoints_lie_on_their_links_and_face_their_camera() {
        let (robot, db) = small();
        assert!(db.keypoints.len() > 100, "{} keypoints", db.keypoints.len());
        assert_eq!(
            (db.robot.as_str(), db.links),
            (robot.name.as_str(), robot.links.len())
        );
        for k in &db.keypoints {
            // On the link's geometry: within its mesh bounds (grown by a millimetre).
            let l = &robot.links[k.link as usize];
            let inside = l.visuals.iter().any(|v| {
                let local = v
                    .origin
                    .inverse()
                    .transform_point3(k.position.as_dvec3())
                    .as_vec3();
                robot.meshes[v.mesh].bounds().is_some_and(|(a, b)| {
                    local.cmpge(a - Vec3::splat(1e-3)).all()
                        && local.cmple(b + Vec3::splat(1e-3)).all()
                })
            });
            assert!(inside, "keypoint {k:?} off link {}", l.name);
            assert!((k.view.length() - 1.0).abs() < 1e-4);
            // A 31-px patch 1.2–2.4 m away at fx 525 is 7–14 cm, larger at coarse levels.
            assert!(
                k.metric_size > 0.03 && k.metric_size < 0.6,
                "{}",
                k.metric_size
            );
        }
    }

    #[test]
    fn a_database_survives_a_round_trip_and_is_checked_against_its_robot() {
        let (robot, db) = small();
        let p = temp("trip.glkp");
        db.save(&p).unwrap();
        assert_eq!(KeypointDatabase::load_for(&p, &robot).unwrap(), db);
        let mut other = robot.clone();
        other.name = "another".into();
        let e = KeypointDatabase::load_for(&p, &other).unwrap_err();
        assert!(matches!(e, DatabaseError::WrongRobot { .. }), "{e}");
        assert!(e.to_string().contains("another"), "{e}");
        std::fs::remove_file(&p).ok();
    }

    #[test]
    fn a_damaged_or_foreign_file_is_refused_with_its_name() {
        let (_, db) = small();
        let p = temp("bad.glkp");
        db.save(&p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() - 5]).unwrap();
        let e = KeypointDatabase::load(&p).unwrap_err();
        assert!(matches!(e, DatabaseError::Format { .. }), "{e}");
        assert!(e.to_string().contains("bad.glkp"), "{e}");
        std::fs::write(&p, b"solid cube\nendsolid\n").unwrap();
        let e = KeypointDatabase::load(&p).unwrap_err();
        assert!(
            e.to_string().contains("not a glance keypoint database"),
            "{e}"
        );
        std::fs::remove_file(&p).ok();
        let e = KeypointDatabase::load(&p).unwrap_err();
        assert!(matches!(e, DatabaseError::Io { .. }), "{e}");
    }

    #[test]
    fn a_detector_with_another_descriptor_refuses_the_database() {
        let (_, db) = small();
        let params = crate::vvs::keypoints::KeypointParams {
            orb: OrbParams {
                patch_radius: 12,
                ..OrbParams::default()
            },
            ..Default::default()
        };
        let e = crate::vvs::keypoints::KeypointLocaliser::new(
            db,
            &PinholeCamera::kinect_640x480(),
            params,
        )
        .unwrap_err();
        assert!(matches!(e, DatabaseError::Descriptor { .. }), "{e}");
    }
}
