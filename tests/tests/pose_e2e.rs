//! The robot pose service end to end: `glance-sim --camera` streams the Kinect and the joint
//! encoders, `glanced --pose` tracks the moving arm from a guess a few centimetres off and
//! publishes estimates, checked against the simulator's ground-truth service.

mod common;

use std::time::{Duration, Instant};

use common::{Proc, unique_prefix};
use glam::{DAffine3, DQuat, DVec3};
use glance_client::Glance;
use glance_ipc::{CameraPoseTruth, Pose, PoseEstimate, PoseStatus};

fn base_in_camera(p: &Pose) -> DAffine3 {
    let o = p.orientation;
    DAffine3::from_rotation_translation(
        DQuat::from_xyzw(o[0], o[1], o[2], o[3]),
        DVec3::from_array(p.position),
    )
    .inverse()
}

#[test]
fn glanced_tracks_the_simulated_arm_against_ground_truth() {
    let _serial = common::serial();
    let prefix = unique_prefix("pose");
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("glanced.toml");
    // The simulator's camera is at (1.5, 0.9, 1.1) looking at (0.1, 0, 0.55).
    std::fs::write(
        &config,
        "[pose]\nenabled = true\ncamera_eye = [1.53, 0.88, 1.12]\ncamera_target = [0.12, 0.01, 0.54]\n",
    )
    .unwrap();
    let _sim = Proc::spawn(
        "glance-sim",
        &[
            "--prefix",
            &prefix,
            "--scenario",
            "hold",
            "--camera",
            "--duration",
            "25",
        ],
    );
    let _glanced = Proc::spawn(
        "glanced",
        &[
            "--prefix",
            &prefix,
            "--no-rt",
            "--config",
            config.to_str().unwrap(),
            "--duration",
            "25",
        ],
    );
    let glance = Glance::attach(&prefix).unwrap();
    let mut poses = glance
        .subscribe::<PoseEstimate>(glance.names().pose())
        .unwrap();
    let mut truth = glance
        .subscribe::<CameraPoseTruth>(glance.names().camera_truth())
        .unwrap();
    let first = common::wait_for(Duration::from_secs(20), || {
        poses.next(Duration::from_millis(100)).unwrap()
    })
    .expect("a first pose estimate");
    assert_eq!(first.n_joints, 13);
    // Collect 6 s of estimates and the truth of every frame.
    let mut truths = std::collections::HashMap::new();
    let mut got = Vec::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(6) {
        while let Some(t) = truth.next(Duration::ZERO).unwrap() {
            truths.insert(t.header.seq, t.camera_in_base);
        }
        if let Some(p) = poses.next(Duration::from_millis(20)).unwrap() {
            got.push(p);
        }
    }
    while let Some(t) = truth.next(Duration::ZERO).unwrap() {
        truths.insert(t.header.seq, t.camera_in_base);
    }
    let rate = got.len() as f64 / 6.0;
    assert!(rate >= 5.0, "{rate:.1} estimates/s");
    // Stamps: each estimate carries its frame's source stamp; frames are never queued.
    assert!(got.windows(2).all(|w| w[1].frame_seq > w[0].frame_seq));
    let converged: Vec<&PoseEstimate> = got
        .iter()
        .filter(|p| p.status & PoseStatus::CONVERGED != 0)
        .collect();
    assert!(
        converged.len() * 10 >= got.len() * 8,
        "{} of {} converged",
        converged.len(),
        got.len()
    );
    let (mut dts, mut drs) = (Vec::new(), Vec::new());
    for p in &converged {
        let Some(t) = truths.get(&p.frame_seq) else {
            continue;
        };
        let (est, tru) = (base_in_camera(&p.camera_in_base), base_in_camera(t));
        let dt = (est.translation - tru.translation).length();
        let (_, dr, _) = (est * tru.inverse()).to_scale_rotation_translation();
        if std::env::var_os("GLANCE_POSE_DEBUG").is_some() {
            let (axis, angle) = dr.to_axis_angle();
            let d = est.translation - tru.translation;
            eprintln!(
                "frame {}: dt {:?} mm, rot {:.2}° about {:?}",
                p.frame_seq,
                (d * 1e3).to_array().map(|v| v.round()),
                angle.to_degrees(),
                axis.to_array().map(|v| (v * 100.0).round() / 100.0)
            );
        }
        let dr = dr.to_axis_angle().1.abs().to_degrees();
        dts.push(dt);
        drs.push(dr);
    }
    assert!(
        dts.len() * 10 >= converged.len() * 9,
        "truth for most frames"
    );
    dts.sort_by(f64::total_cmp);
    drs.sort_by(f64::total_cmp);
    let q = |v: &[f64], f: f64| v[((v.len() - 1) as f64 * f).round() as usize];
    eprintln!(
        "{} estimates ({rate:.1}/s), {} converged, {} frames skipped; robot base error median \
         {:.1} mm {:.2}°, p90 {:.1} mm {:.2}°, max {:.1} mm {:.2}°",
        got.len(),
        converged.len(),
        got.last().map_or(0, |p| p.frames_skipped),
        q(&dts, 0.5) * 1e3,
        q(&drs, 0.5),
        q(&dts, 0.9) * 1e3,
        q(&drs, 0.9),
        q(&dts, 1.0) * 1e3,
        q(&drs, 1.0),
    );
    // The accuracy targets (5 mm, 0.5°) on the median; measured 2.0 mm 0.18°, p90
    // 3.2 mm 0.54° (colour edges and the fusion of the fixed camera's frames; before them
    // about 5 mm and 1–1.5°, the rotation mostly about the vertical).
    assert!(
        q(&dts, 0.5) < 0.005 && q(&drs, 0.5) < 0.5,
        "median error {:.1} mm {:.2}°",
        q(&dts, 0.5) * 1e3,
        q(&drs, 0.5)
    );
    assert!(q(&dts, 0.9) < 0.01 && q(&drs, 0.9) < 1.5, "p90 error");
}
