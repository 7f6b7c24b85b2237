//! Virtual visual servoing on synthetic frames: the real image is the fine-tessellated robot
//! rendered at a known pose and shaded; the tracker uses the coarse model and starts from an
//! offset pose.

use glam::{DAffine3, DQuat, DVec3};
use glance::model::{embedded_robot, embedded_robot_fine};
use glance::render::{PinholeCamera, RenderScene, look_at};
use glance::vvs::{DepthMatch, Sampling, ServoParams, Tracker, TrackerInput};
use rand::{SeedableRng, rngs::SmallRng};
use rand_distr::{Distribution, Normal};

#[path = "support/synthetic_frame.rs"]
mod synthetic_frame;
use synthetic_frame::synthetic_frame;

/// Position error of the robot base in the camera frame (m) and rotation error (degrees).
fn pose_error(a: DAffine3, b: DAffine3) -> (f64, f64) {
    let (_, r, _) = (a * b.inverse()).to_scale_rotation_translation();
    (
        (a.translation - b.translation).length(),
        r.to_axis_angle().1.abs().to_degrees(),
    )
}

/// A tracker of the coarse embedded robot on a synthetic frame (depth in mm).
fn tracker_on(params: ServoParams, rgb: &[u8], depth: &[u16]) -> Tracker {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot);
    let mut tracker = Tracker::new(robot, scene, PinholeCamera::kinect_640x480(), params);
    tracker
        .set_image(TrackerInput {
            rgb,
            depth,
            depth_scale: 0.001,
        })
        .unwrap();
    tracker
}

fn truth() -> (DAffine3, Vec<f64>) {
    let cam = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55)).unwrap();
    let robot = embedded_robot();
    let mut q = robot.home();
    q[0] = 0.3;
    q[1] = 0.4;
    q[3] = 1.1;
    (cam, q)
}

#[test]
fn from_a_small_offset_the_pose_converges_to_the_truth() {
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    // 2-D + 3-D from about 4 cm and 2°; 2-D only (depth along the optical axis is weakly
    // seen by edges, as in the paper's Table I) from a quarter of that, with a looser bound.
    for (params, scale, max_t) in [
        (ServoParams::default(), 1.0, 0.005),
        (
            ServoParams {
                surface_points: 0,
                ..ServoParams::default()
            },
            0.25,
            0.015,
        ),
    ] {
        let mut tracker = tracker_on(params, &rgb, &depth);
        let offset = DAffine3::from_rotation_translation(
            DQuat::from_scaled_axis(DVec3::new(0.02, -0.03, 0.015) * scale),
            DVec3::new(0.02, -0.015, 0.03) * scale,
        );
        let start = offset * cam;
        let (t0, r0) = pose_error(start, cam);
        let est = tracker.estimate(start, &q).unwrap();
        let (t1, r1) = pose_error(est.camera_from_base, cam);
        let msg = format!(
            "depth points {}: from {:.1} mm {:.2}° to {:.1} mm {:.2}° in {} iterations ({:?})",
            params.surface_points,
            t0 * 1e3,
            r0,
            t1 * 1e3,
            r1,
            est.iterations,
            est.matches
        );
        assert!(t1 < max_t && r1 < 0.5 && t1 < t0 && r1 < r0, "{msg}");
        assert!(
            est.inlier_ratio > 0.6,
            "{msg}: inliers {}",
            est.inlier_ratio
        );
        if params.surface_points > 0 {
            assert!(est.converged, "{msg}");
        }
    }
}

/// A 10° start (the image of the robot moved by up to 90 px, beyond the 40 px edge search)
/// in several directions: the coarse-to-fine search converges from more of them than the
/// fixed radius does, and to the truth.
#[test]
fn the_coarse_to_fine_search_converges_from_farther() {
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    let axes = [
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, 1.0, 0.0),
        DVec3::new(0.0, 0.0, 1.0),
        DVec3::new(1.0, 1.0, 0.0),
        DVec3::new(-1.0, 0.5, 1.0),
        DVec3::new(0.5, -1.0, -0.5),
    ];
    let mut converged = Vec::new();
    for coarse in [1.0, glance::vvs::COARSE_SEARCH_FROM_GUESS] {
        let mut tracker = tracker_on(
            ServoParams {
                coarse_search: coarse,
                ..ServoParams::default()
            },
            &rgb,
            &depth,
        );
        let ok = axes
            .iter()
            .filter(|a| {
                let start = DAffine3::from_quat(DQuat::from_scaled_axis(
                    a.normalize() * 10f64.to_radians(),
                )) * cam;
                let est = tracker.estimate(start, &q).unwrap();
                let (t, r) = pose_error(est.camera_from_base, cam);
                t < 0.01 && r < 0.5
            })
            .count();
        converged.push(ok);
    }
    eprintln!(
        "from 10°: {} of 6 fixed, {} of 6 coarse to fine",
        converged[0], converged[1]
    );
    assert!(
        converged[1] > converged[0] && converged[1] >= 4,
        "{converged:?}"
    );
}

#[test]
fn bad_frames_are_errors_or_flagged_estimates() {
    let camera = PinholeCamera::kinect_640x480();
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot);
    let mut tracker = Tracker::new(robot.clone(), scene, camera, ServoParams::default());
    // Wrong size.
    let small = vec![0u8; 320 * 240 * 3];
    let small_depth = vec![0u16; 320 * 240];
    assert!(
        tracker
            .set_image(TrackerInput {
                rgb: &small,
                depth: &small_depth,
                depth_scale: 0.001
            })
            .is_err()
    );
    // A blank frame (no edges, no depth): flagged, not converged, no panic.
    let rgb = vec![0u8; 640 * 480 * 3];
    let depth = vec![0u16; 640 * 480];
    tracker
        .set_image(TrackerInput {
            rgb: &rgb,
            depth: &depth,
            depth_scale: 0.001,
        })
        .unwrap();
    let (cam, q) = truth();
    let est = tracker.estimate(cam, &q).unwrap();
    assert!(!est.converged);
    // A pose that puts the robot behind the camera.
    let behind = DAffine3::from_translation(DVec3::new(0.0, 0.0, -5.0)) * cam;
    let est = tracker.estimate(behind, &q).unwrap();
    assert!(!est.converged);
    // Wrong joint count.
    assert!(tracker.estimate(cam, &q[..3]).is_err());
}

#[test]
fn the_jacobian_agrees_with_central_differences_of_the_full_error() {
    // The Jacobian holds the matches fixed (paper C, III-E); the full error re-renders and
    // re-matches. Near the optimum, for steps that leave the matches mostly alone, the
    // gradient of the cost must point the same way in both.
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    let mut tracker = tracker_on(ServoParams::default(), &rgb, &depth);
    let at = DAffine3::from_rotation_translation(
        DQuat::from_scaled_axis(DVec3::new(0.004, -0.003, 0.002)),
        DVec3::new(0.006, -0.004, 0.005),
    ) * cam;
    let (_, grad) = tracker.cost_gradient(at, &q).unwrap();
    let h = 1.5e-3;
    let fd: Vec<f64> = (0..6)
        .map(|k| {
            let step = |s: f64| {
                let mut v = [0.0; 6];
                v[k] = s;
                DAffine3::from_rotation_translation(
                    DQuat::from_scaled_axis(DVec3::new(v[0], v[1], v[2])),
                    DVec3::new(v[3], v[4], v[5]),
                ) * at
            };
            let plus = tracker.cost_at(step(h), &q).unwrap();
            let minus = tracker.cost_at(step(-h), &q).unwrap();
            (plus - minus) / (2.0 * h)
        })
        .collect();
    let dot: f64 = grad.iter().zip(&fd).map(|(a, b)| a * b).sum();
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let cosine = dot / (norm(&grad) * norm(&fd));
    let ratio = norm(&grad) / norm(&fd);
    eprintln!("cosine {cosine:.3}, ratio {ratio:.2}");
    assert!(
        cosine > 0.9 && (0.5..2.0).contains(&ratio),
        "cosine {cosine:.3}, ratio {ratio:.2}: fixed-match gradient {grad:.3?} vs full {fd:.3?}"
    );
}

/// Joint estimation with the camera pose known, on the joints this view fixes.
fn joint_params(points: usize, sampling: Sampling) -> ServoParams {
    ServoParams {
        estimate_joints: true,
        estimated_joints: Some(7),
        estimate_pose: false,
        edge_points: points,
        surface_points: points,
        sampling,
        joint_prior_deg: 90.0,
        ..ServoParams::default()
    }
}

/// The Cramér–Rao bounds behave as bounds of a least-squares fit must: four times the matches
/// halve them, and an equal share of points per link fixes the wrist joints better than points
/// spread evenly over an image the upper arm dominates (in this view by about 12 %; in the
/// experiment's views the per-link share took the embedded robot from 10 to 15 successes in 20).
#[test]
fn joint_bounds_shrink_with_the_matches_and_per_link_sampling_sees_the_wrist() {
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    let bounds = |points, sampling| {
        tracker_on(joint_params(points, sampling), &rgb, &depth)
            .joint_bounds(cam, &q)
            .unwrap()
    };
    let (few, many) = (bounds(100, Sampling::Even), bounds(400, Sampling::Even));
    for (j, (a, b)) in few.iter().zip(&many).enumerate().take(4) {
        let ratio = a / b;
        assert!(
            (1.5..2.7).contains(&ratio),
            "joint {j}: {a} / {b} = {ratio}"
        );
    }
    let per_link = bounds(400, Sampling::PerLink);
    let wrist = |b: &[f64]| b[4..7].iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!(
        wrist(&per_link) < 0.95 * wrist(&many),
        "wrist bounds per link {per_link:?}, even {many:?}"
    );
    // Pose fixed: every bound is finite and positive (the view fixes each joint to a degree).
    assert!(
        per_link.iter().all(|b| b.is_finite() && *b > 0.0),
        "{per_link:?}"
    );
}

/// From the truth with every arm joint 3° off, the joints the view fixes (bound within 0.5° at
/// one pixel) end within 0.5° of the truth.
#[test]
fn with_the_camera_pose_known_the_observable_joints_converge() {
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    let mut tracker = tracker_on(joint_params(4000, Sampling::PerLink), &rgb, &depth);
    let bounds = tracker.joint_bounds(cam, &q).unwrap();
    let mut start = q.clone();
    for (j, s) in start.iter_mut().take(7).enumerate() {
        *s += if j % 2 == 0 { 3f64 } else { -3.0 }.to_radians();
    }
    let est = tracker.estimate(cam, &start).unwrap();
    let mut observable = 0;
    for j in 0..7 {
        let err = (est.joints[j] - q[j]).to_degrees();
        let bound = bounds[j].to_degrees();
        if bound <= 0.5 {
            observable += 1;
            assert!(
                err.abs() < 0.5,
                "joint {j}: {err:.2}° (bound {bound:.2}°), all {:?}",
                est.joints
            );
        }
    }
    assert!(observable >= 4, "bounds {bounds:?}");
}

/// The joint prior's allowance starts small and doubles each iteration
/// (`ServoParams::joint_prior_start_deg`): the first step, taken on the matches of a start 5°
/// off, is held back, and the end from the truth is where the full allowance puts it.
#[test]
fn the_annealed_joint_prior_holds_back_the_first_step_and_leaves_the_minimum() {
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    let params = |start_deg: f64, iterations: u32| ServoParams {
        joint_prior_start_deg: start_deg,
        max_iterations: iterations,
        ..joint_params(4000, Sampling::PerLink)
    };
    let mut start = q.clone();
    for (j, s) in start.iter_mut().take(7).enumerate() {
        *s += if j % 2 == 0 { 5f64 } else { -5.0 }.to_radians();
    }
    let norm = |v: &[f64]| v.iter().map(|c| c * c).sum::<f64>().sqrt().to_degrees();
    let first_step = |start_deg: f64| {
        let mut t = tracker_on(params(start_deg, 1), &rgb, &depth);
        norm(&t.estimate(cam, &start).unwrap().joint_corrections)
    };
    let (annealed, full) = (first_step(3.0), first_step(f64::INFINITY));
    eprintln!("first step {annealed:.2}° annealed, {full:.2}° with the full allowance");
    assert!(
        annealed < 0.8 * full,
        "first step {annealed:.2}° annealed against {full:.2}° with the full allowance"
    );
    let end = |start_deg: f64| {
        tracker_on(params(start_deg, 30), &rgb, &depth)
            .estimate(cam, &q)
            .unwrap()
            .joints
    };
    let (annealed, full) = (end(3.0), end(f64::INFINITY));
    // Apart by less than each joint's Cramér–Rao bound at one pixel: the two stop on steps
    // below the tolerance at points the data cannot tell apart.
    let bounds = tracker_on(params(3.0, 30), &rgb, &depth)
        .joint_bounds(cam, &q)
        .unwrap();
    for j in 0..7 {
        let (d, bound) = ((annealed[j] - full[j]).to_degrees(), bounds[j].to_degrees());
        assert!(
            d.abs() < bound,
            "joint {j}: the ends differ by {d:.3}°, bound {bound:.3}°"
        );
    }
}

/// Why the refinement matches surface points on their own pixel: under a Kinect's axial noise
/// at 2 m (σ ≈ 6 mm, twice the spacing of its points) the nearest observed point is the one
/// whose noise brings it closest, so a depth offset of the model shows as a much smaller
/// residual than it is; the point on the model point's own pixel shows it in full. Measured as
/// the gain d(mean residual)/d(offset) by ±8 mm along the optical axis, against the noise-free
/// image's.
#[test]
fn nearest_depth_matches_shrink_an_offset_under_sensor_noise_and_same_pixel_matches_do_not() {
    let camera = PinholeCamera::kinect_640x480();
    let (cam, q) = truth();
    let (rgb, depth) = synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    let noise = Normal::new(0.0, 6.0).unwrap();
    let mut rng = SmallRng::seed_from_u64(7);
    let noisy: Vec<u16> = depth
        .iter()
        .map(|&d| {
            if d == 0 {
                0
            } else {
                (d as f64 + noise.sample(&mut rng)).round() as u16
            }
        })
        .collect();
    let gain = |depth: &[u16], depth_match| {
        let params = ServoParams {
            edge_points: 0,
            surface_points: 4000,
            depth_match,
            ..ServoParams::default()
        };
        let mut tracker = tracker_on(params, &rgb, depth);
        let mut mean = |dz: f64| {
            let shifted = DAffine3::from_translation(DVec3::new(0.0, 0.0, dz)) * cam;
            let r: Vec<f64> = tracker
                .residuals_at(shifted, &q)
                .iter()
                .filter(|m| !m.edge)
                .map(|m| m.residual_px)
                .collect();
            assert!(r.len() > 1000, "{} depth matches", r.len());
            r.iter().sum::<f64>() / r.len() as f64
        };
        (mean(0.008) - mean(-0.008)) / 0.016
    };
    let exact = gain(&depth, DepthMatch::Nearest);
    let nearest = gain(&noisy, DepthMatch::Nearest);
    let same_pixel = gain(&noisy, DepthMatch::SamePixel);
    let msg = format!(
        "gain px/m: noise-free {exact:.0}, noisy nearest {nearest:.0}, noisy same pixel {same_pixel:.0}"
    );
    assert!(exact.abs() > 100.0, "{msg}");
    assert!((same_pixel / exact - 1.0).abs() < 0.1, "{msg}");
    assert!(nearest / exact < 0.5, "{msg}");
    eprintln!("{msg}");
}
