//! The pose tracker on the simulated Kinect's frames of the moving arm (the stream
//! `glance-sim --camera` publishes): the image edges agree with the model's outline at the
//! true pose, and `glanced`'s tracker ([`PoseCore`], the code the live loop and
//! `glanced --offline --pose` run) stays on the true camera pose while the arm moves.

use glam::{DAffine3, DQuat, DVec3};
use glance::model::embedded_robot;
use glance::node::config::PoseSection;
use glance::node::pose_core::PoseCore;
use glance::node::pose_loop::PoseInputs;
use glance::render::{PinholeCamera, RenderScene, look_at};
use glance::vvs::{DepthMatch, ServoParams, Tracker, TrackerInput};
use glance_ipc::{Header, JointState, PoseStatus, RgbdFrame};
use glance_sim::camera_sim::{ArmTrajectory, CameraSim, Shading};

const EYE: DVec3 = DVec3::new(1.5, 0.9, 1.1);
const TARGET: DVec3 = DVec3::new(0.1, 0.0, 0.55);

fn camera() -> CameraSim {
    CameraSim::with_mount(PinholeCamera::kinect_640x480(), EYE, TARGET, 7).unwrap()
}

/// Edge residuals at the true pose are centred on zero: the image edge detector finds the
/// robot's outline where the model draws it. With a luma detector the shaded links' limbs
/// (dark orange against grey, about the same luma) put the image edges 3–4 px inside the
/// outline on whole links: a mean of +2.1 px that pulled the estimate 2–5 cm off.
#[test]
fn edges_at_the_true_pose_are_unbiased_on_the_simulated_kinect() {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot).simplified(1e-3).0;
    let mut tracker = Tracker::new(
        robot,
        scene,
        PinholeCamera::kinect_640x480(),
        ServoParams::default(),
    );
    let truth = look_at(EYE, TARGET).unwrap();
    let frames = edge_residuals_at_truth(&mut camera(), &mut tracker, truth);
    for (t, mut edges) in frames {
        let mean = edges.iter().sum::<f64>() / edges.len() as f64;
        edges.iter_mut().for_each(|e| *e = e.abs());
        edges.sort_by(f64::total_cmp);
        let median = edges[edges.len() / 2];
        // Measured: means 0.1–0.3 px, medians 0.2–0.3 px.
        assert!(mean.abs() < 0.6, "t = {t}: mean edge residual {mean:.2} px");
        assert!(
            median < 0.6,
            "t = {t}: median |edge residual| {median:.2} px"
        );
    }
}

/// Every edge residual at the true pose, px, of `tracker`'s model against the frames of `cam`
/// at five points of the arm's trajectory (time, residuals).
fn edge_residuals_at_truth(
    cam: &mut CameraSim,
    tracker: &mut Tracker,
    truth: DAffine3,
) -> Vec<(f64, Vec<f64>)> {
    let trajectory = ArmTrajectory::for_robot(tracker.robot());
    let mut q = vec![0.0; tracker.robot().dof()];
    let mut frame = RgbdFrame::boxed_zeroed();
    [0.5, 2.0, 3.5, 6.0, 10.0]
        .into_iter()
        .map(|t| {
            trajectory.position(t, &mut q);
            cam.render_into(&q, &mut frame);
            tracker
                .set_image(TrackerInput {
                    rgb: frame.rgb_image(),
                    depth: frame.depth_image(),
                    depth_scale: frame.depth_scale as f32,
                })
                .unwrap();
            let e: Vec<f64> = tracker
                .residuals_at(truth, &q)
                .into_iter()
                .filter(|m| m.edge)
                .map(|m| m.residual_px)
                .collect();
            assert!(e.len() > 200, "t = {t}: {} edge matches", e.len());
            (t, e)
        })
        .collect()
}

/// Mean edge residual within the Huber core (3 px) at the true pose per frame of
/// [`edge_residuals_at_truth`], px.
fn edge_bias_at_truth(cam: &mut CameraSim, tracker: &mut Tracker, truth: DAffine3) -> Vec<f64> {
    edge_residuals_at_truth(cam, tracker, truth)
        .into_iter()
        .map(|(_, e)| {
            let core: Vec<f64> = e.into_iter().filter(|r| r.abs() < 3.0).collect();
            core.iter().sum::<f64>() / core.len().max(1) as f64
        })
        .collect()
}

/// A known answer for the edge localisation: in flat colours (a clean colour step at the
/// outline, no shading) the image edges lie on the model's outline to within a tenth of a
/// pixel on average (the half-pixel outline offset, the colour Canny's subpixel peak and the
/// projection agree), and Lambert shading is what moves them inward: a curved link darkens
/// toward its outline and the gradient peak moves into the link. Measured: flat −0.08 to
/// +0.01 px, Lambert +0.16 to +0.22 px (the KUKA iiwa's round links: +0.4 to +0.7 px).
#[test]
fn edges_lie_on_the_outline_in_flat_colours_and_shading_moves_them_inward() {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot).simplified(1e-3).0;
    let params = ServoParams {
        edge_points: 4000,
        ..ServoParams::default()
    };
    let mut tracker = Tracker::new(robot, scene, PinholeCamera::kinect_640x480(), params);
    let truth = look_at(EYE, TARGET).unwrap();
    let mut cam = camera();
    cam.set_shading(Shading::Flat);
    let flat = edge_bias_at_truth(&mut cam, &mut tracker, truth);
    let mut cam = camera();
    let lambert = edge_bias_at_truth(&mut cam, &mut tracker, truth);
    for (k, (f, l)) in flat.iter().zip(&lambert).enumerate() {
        assert!(
            f.abs() < 0.15,
            "frame {k}: flat colours, mean edge residual {f:+.3} px"
        );
        assert!(
            *l > f + 0.08,
            "frame {k}: Lambert {l:+.3} px against flat {f:+.3} px: shading should move the \
             image edges inward"
        );
    }
}

/// The refinement (`ServoParams::refine_edge_weight`) with the edges weighted to zero and
/// depth matched to the nearest point: the estimate is the depth points' alone after the
/// edges brought it into their basin. It
/// converges, moves from the unrefined result, and stays within the accuracy of paper C's
/// 2-D + 3-D tracking (Table I: 9.8 mm / 9.2 mm / 0.63°) from a 2 cm / 1° start. (Which
/// weight is best is the experiment's question, `glance experiment vvs --refine-edge-weight`;
/// across three seeds 0.2 was better on average than none, not in every configuration.)
#[test]
fn with_edges_weighted_to_zero_the_refinement_converges_on_depth_near_the_truth() {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot).simplified(1e-3).0;
    let intrinsics = PinholeCamera::kinect_640x480();
    let tracker = |refine_edge_weight: f64, depth_match| {
        Tracker::new(
            robot.clone(),
            scene.clone(),
            intrinsics,
            ServoParams {
                refine_edge_weight,
                depth_match,
                ..ServoParams::default()
            },
        )
    };
    // Depth to the nearest point throughout (the refinement's depth on the model points' own
    // pixels, the default, is the experiment's question: with the edges at zero it has no
    // basin left on some of these frames); unrefined: edges at full weight too.
    let (mut refined, mut unrefined) = (
        tracker(0.0, DepthMatch::Nearest),
        tracker(1.0, DepthMatch::Nearest),
    );
    // The default (edges at 0.2, depth on the points' own pixels in the refinement).
    let mut default = tracker(
        ServoParams::default().refine_edge_weight,
        ServoParams::default().depth_match,
    );
    let truth = look_at(EYE, TARGET).unwrap();
    let start = DAffine3::from_rotation_translation(
        DQuat::from_scaled_axis(DVec3::new(0.01, -0.01, 0.005)),
        DVec3::new(0.015, -0.01, 0.01),
    ) * truth;
    let mut cam = camera();
    let trajectory = ArmTrajectory::for_robot(&robot);
    let mut q = vec![0.0; robot.dof()];
    let mut frame = RgbdFrame::boxed_zeroed();
    let apart = |a: &DAffine3, b: &DAffine3| {
        let (_, r, t) = (*a * b.inverse()).to_scale_rotation_translation();
        (t.length(), r.to_axis_angle().1.abs().to_degrees())
    };
    for t in [0.5, 2.0, 3.5] {
        trajectory.position(t, &mut q);
        cam.render_into(&q, &mut frame);
        let input = TrackerInput {
            rgb: frame.rgb_image(),
            depth: frame.depth_image(),
            depth_scale: frame.depth_scale as f32,
        };
        for tr in [&mut refined, &mut unrefined, &mut default] {
            tr.set_image(input).unwrap();
        }
        let r = refined.estimate(start, &q).unwrap();
        let u = unrefined.estimate(start, &q).unwrap();
        let d = default.estimate(start, &q).unwrap();
        // Single frames from a 2 cm / 1° start: the default converges, and does not wander
        // off (these frames leave 2–19 mm along weakly seen directions, whichever refinement).
        let (dt, dr) = apart(&d.camera_from_base, &truth);
        assert!(
            d.converged && dt < 0.025 && dr < 1.0,
            "t = {t}: default: converged {} in {} iterations, {:.2} mm and {dr:.3}° from the truth",
            d.converged,
            d.iterations,
            dt * 1e3
        );
        assert!(
            r.converged && u.converged,
            "t = {t}: converged: refined {} ({} iterations, {:.2} px), unrefined {}",
            r.converged,
            r.iterations,
            r.residual_px,
            u.converged
        );
        let (ut, ur) = apart(&u.camera_from_base, &r.camera_from_base);
        let (et, er) = apart(&r.camera_from_base, &truth);
        eprintln!(
            "t = {t}: refined {:.2} mm and {ur:.3}° from unrefined, {:.2} mm and {er:.3}° from the truth",
            ut * 1e3,
            et * 1e3
        );
        assert!(
            ut > 2e-4 || ur > 0.01,
            "t = {t}: the refinement changed nothing ({:.3} mm, {ur:.4}°)",
            ut * 1e3
        );
        assert!(
            et < 0.01 && er < 0.63,
            "t = {t}: refined estimate {:.2} mm and {er:.3}° from the truth",
            et * 1e3
        );
    }
}

/// Position (m) and rotation (°) error of an estimated camera pose in the base frame.
fn error(estimate: &glance_ipc::Pose, truth: DAffine3) -> (f64, f64) {
    let t = truth.inverse();
    let (_, r, p) = t.to_scale_rotation_translation();
    let q = DQuat::from_array(estimate.orientation);
    (
        (DVec3::from_array(estimate.position) - p).length(),
        (q.inverse() * r).to_axis_angle().1.abs().to_degrees(),
    )
}

/// Tracks `seconds` of the moving arm at `rate` (Hz) from the start of its trajectory with the
/// joint states the simulator publishes; the error of every published estimate.
fn track(config: &PoseSection, rate: f64, seconds: f64) -> Vec<(f64, f64)> {
    let mut cam = camera();
    let trajectory = ArmTrajectory::for_robot(cam.robot());
    let truth = look_at(EYE, TARGET).unwrap();
    let mut core = PoseCore::new(config, None, PoseInputs::default()).unwrap();
    let dof = core.robot().dof();
    let mut frame = RgbdFrame::boxed_zeroed();
    let mut joints = JointState {
        n: dof as u32,
        ..Default::default()
    };
    let mut errors = Vec::new();
    let frames = (seconds * rate) as u64;
    for k in 0..frames {
        let t = k as f64 / rate;
        let stamp = (t * 1e9) as u64;
        trajectory.position(t, &mut joints.position[..dof]);
        joints.header = Header::new(k, stamp, stamp);
        assert!(core.offer_joints(&joints));
        cam.render_into(&joints.position[..dof], &mut frame);
        frame.header = Header::new(k, stamp, stamp);
        let mut now = stamp;
        let e = core.process_frame(&frame, &mut || {
            now += 1;
            now
        });
        assert_eq!(e.status & PoseStatus::BAD_FRAME, 0);
        errors.push(error(&e.camera_in_base, truth));
    }
    errors
}

fn percentile(v: &[(f64, f64)], p: f64, pick: impl Fn(&(f64, f64)) -> f64) -> f64 {
    let mut x: Vec<f64> = v.iter().map(pick).collect();
    x.sort_by(f64::total_cmp);
    x[((x.len() - 1) as f64 * p) as usize]
}

/// From the true pose, through 11 s of the arm's trajectory (which from about 9 s passes
/// configurations where single frames constrain the camera least: an orbit of a few degrees
/// about the robot barely changes the image), the published estimates stay close; fusing the
/// frames of the fixed camera keeps them closer than every frame's own estimate. 15 Hz, half
/// the camera's rate, to keep the test short.
#[test]
fn the_tracker_stays_on_the_true_pose_while_the_arm_moves() {
    // From the true pose: no keypoints (whose database, built in the background, would
    // make the first frames depend on how fast it is built).
    let base = PoseSection {
        keypoints: false,
        ..PoseSection::default()
    };
    let fused = track(&base, 15.0, 11.0);
    let single = track(
        &PoseSection {
            fusion_time_s: 0.0,
            ..base.clone()
        },
        15.0,
        11.0,
    );
    let (fm, fr) = (
        percentile(&fused, 0.5, |e| e.0),
        percentile(&fused, 0.5, |e| e.1),
    );
    let (f90, s90) = (
        percentile(&fused, 0.9, |e| e.0),
        percentile(&single, 0.9, |e| e.0),
    );
    eprintln!(
        "fused: median {:.1} mm {fr:.2}°, p90 {:.1} mm; single frames: median {:.1} mm, p90 {:.1} mm",
        fm * 1e3,
        f90 * 1e3,
        percentile(&single, 0.5, |e| e.0) * 1e3,
        s90 * 1e3
    );
    assert!(fm < 0.006 && fr < 0.3, "fused median {fm} m, {fr}°");
    assert!(f90 < 0.015, "fused p90 {f90} m");
    assert!(f90 < s90, "fusion p90 {f90} m, single frames {s90} m");
}
