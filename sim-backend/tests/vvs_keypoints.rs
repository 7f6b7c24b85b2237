//! Keypoints (paper C, Section III-C.3) on the simulated Kinect: the model database built
//! from renders of the tracking mesh, matched against the simulator's own (finer, noisy)
//! images, brings starts 10 cm and 10° off into the servoing's basin; and `glanced`'s tracker
//! ([`PoseCore`]) starts from them after start-up.

use glam::{DAffine3, DQuat, DVec3};
use glance::model::embedded_robot;
use glance::node::config::PoseSection;
use glance::node::pose_core::PoseCore;
use glance::node::pose_loop::PoseInputs;
use glance::render::{PinholeCamera, RenderScene, look_at};
use glance::vvs::keypoints::{
    DatabaseParams, KeypointDatabase, KeypointParams, sample_configurations,
};
use glance::vvs::{COARSE_SEARCH_FROM_GUESS, ServoParams, Tracker, TrackerInput};
use glance_ipc::{Header, JointState, PoseStatus, RgbdFrame};
use glance_sim::camera_sim::{ArmTrajectory, CameraSim};
use rand::{Rng, SeedableRng, rngs::SmallRng};

const EYE: DVec3 = DVec3::new(1.5, 0.9, 1.1);
const TARGET: DVec3 = DVec3::new(0.1, 0.0, 0.55);

fn database(scene: &RenderScene) -> KeypointDatabase {
    let robot = embedded_robot();
    let params = DatabaseParams::default();
    let q = sample_configurations(&robot, 8, params.seed);
    KeypointDatabase::build(
        &robot,
        scene,
        &PinholeCamera::kinect_640x480(),
        &q,
        &params,
        |_, _| {},
    )
}

/// Camera pose error: position of the base in the camera frame (m) and rotation (°).
fn error(est: &DAffine3, truth: &DAffine3) -> (f64, f64) {
    let d = (est.translation - truth.translation).length();
    let (_, r, _) = (*est * truth.inverse()).to_scale_rotation_translation();
    (d, r.to_axis_angle().1.abs().to_degrees())
}

/// An offset of exactly `metres` and `degrees` in random directions.
fn offset(rng: &mut SmallRng, metres: f64, degrees: f64) -> DAffine3 {
    let mut dir = || {
        DVec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize_or(DVec3::X)
    };
    let axis = dir();
    DAffine3::from_rotation_translation(
        DQuat::from_axis_angle(axis, degrees.to_radians()),
        dir() * metres,
    )
}

/// From 10 cm and 10° (the edge of paper C's convergence region, where edges and depth alone
/// converge in 5–8 of 10 runs), starting from the keypoints' pose converges in nearly every
/// run; the database's viewpoints and joint configurations are random, not the test's.
#[test]
fn keypoints_bring_starts_10_cm_and_10_degrees_off_into_convergence() {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot).simplified(1e-3).0;
    let db = database(&scene);
    assert!(
        db.keypoints.len() > 10_000,
        "{} keypoints",
        db.keypoints.len()
    );
    let camera = PinholeCamera::kinect_640x480();
    let params = ServoParams {
        coarse_search: COARSE_SEARCH_FROM_GUESS,
        ..ServoParams::default()
    };
    let mut with = Tracker::new(robot.clone(), scene.clone(), camera, params);
    with.set_keypoints(db, KeypointParams::default()).unwrap();
    let mut without = Tracker::new(robot.clone(), scene, camera, params);
    let mut cam = CameraSim::with_mount(camera, EYE, TARGET, 3).unwrap();
    let trajectory = ArmTrajectory::for_robot(cam.robot());
    let truth = look_at(EYE, TARGET).unwrap();
    let mut frame = RgbdFrame::boxed_zeroed();
    let mut q = vec![0.0; robot.dof()];
    let mut rng = SmallRng::seed_from_u64(11);
    let (mut ok_with, mut ok_without, mut runs) = (0, 0, 0);
    for t in [1.0, 4.0, 7.0] {
        trajectory.position(t, &mut q);
        cam.render_into(&q, &mut frame);
        let input = TrackerInput {
            rgb: frame.rgb_image(),
            depth: frame.depth_image(),
            depth_scale: frame.depth_scale as f32,
        };
        with.set_image(input).unwrap();
        without.set_image(input).unwrap();
        for _ in 0..4 {
            let start = offset(&mut rng, 0.1, 10.0) * truth;
            let mut e = glance::vvs::Estimate::with_joints(q.len());
            let located = with.estimate_from_guess(start, &q, &mut e).unwrap();
            let (d, r) = error(&e.camera_from_base, &truth);
            ok_with += usize::from(d < 0.02 && r < 2.0);
            let e = without.estimate(start, &q).unwrap();
            let (d0, r0) = error(&e.camera_from_base, &truth);
            ok_without += usize::from(d0 < 0.02 && r0 < 2.0);
            runs += 1;
            eprintln!(
                "t {t}: keypoints {:?} → {:.1} mm {r:.2}°; without {:.1} mm {r0:.2}°",
                located.map(|(k, chosen)| (k.matches, k.inliers, chosen)),
                d * 1e3,
                d0 * 1e3
            );
        }
    }
    eprintln!("converged: {ok_with}/{runs} with keypoints, {ok_without}/{runs} without");
    assert!(ok_with >= runs - 1, "{ok_with} of {runs} with keypoints");
}

/// `glanced`'s tracker with a keypoint database file, its guess 10 cm and 10° off the true
/// camera: the first frames start from the keypoints, and it publishes a converged estimate
/// near the truth within a few frames.
#[test]
fn glanced_starts_from_keypoints_when_its_guess_is_far_off() {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot).simplified(1e-3).0;
    let dir = std::env::temp_dir().join(format!("glance-kp-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("embedded.glkp");
    database(&scene).save(&file).unwrap();
    let truth = look_at(EYE, TARGET).unwrap();
    let mut rng = SmallRng::seed_from_u64(5);
    let guess = (offset(&mut rng, 0.1, 10.0) * truth).inverse();
    let eye = guess.transform_point3(DVec3::ZERO);
    let config = PoseSection {
        camera_eye: eye.to_array(),
        camera_target: guess.transform_point3(DVec3::Z).to_array(),
        keypoint_database: Some(file),
        ..PoseSection::default()
    };
    let mut core = PoseCore::new(&config, None, PoseInputs::default()).unwrap();
    let mut cam = CameraSim::with_mount(PinholeCamera::kinect_640x480(), EYE, TARGET, 9).unwrap();
    let trajectory = ArmTrajectory::for_robot(cam.robot());
    let dof = core.robot().dof();
    let mut frame = RgbdFrame::boxed_zeroed();
    let mut joints = JointState {
        n: dof as u32,
        ..Default::default()
    };
    let mut first = None;
    for k in 0..6u64 {
        let stamp = k * 33_000_000;
        trajectory.position(stamp as f64 * 1e-9, &mut joints.position[..dof]);
        joints.header = Header::new(k, stamp, stamp);
        assert!(core.offer_joints(&joints));
        cam.render_into(&joints.position[..dof], &mut frame);
        frame.header = Header::new(k, stamp, stamp);
        let mut now = stamp;
        let e = core.process_frame(&frame, &mut || {
            now += 1;
            now
        });
        if e.status & PoseStatus::CONVERGED != 0 {
            let p = DAffine3::from_rotation_translation(
                DQuat::from_array(e.camera_in_base.orientation),
                DVec3::from_array(e.camera_in_base.position),
            );
            first = Some((k, error(&p.inverse(), &truth)));
            break;
        }
    }
    std::fs::remove_dir_all(&dir).ok();
    let (k, (d, r)) = first.expect("no converged estimate in 6 frames");
    eprintln!("converged at frame {k}: {:.1} mm {r:.2}°", d * 1e3);
    assert!(d < 0.02 && r < 2.0, "{d} m, {r}°");
}
