//! The pose tracker allocates nothing per frame after start-up: a counting global allocator
//! watches `Tracker::set_image` + `Tracker::estimate_into` over frames from several starting
//! offsets, with and without joint estimation.

use glam::{DAffine3, DQuat, DVec3};
use glance::model::{embedded_robot, embedded_robot_fine};
use glance::render::{PinholeCamera, RenderScene, look_at};
use glance::vvs::{Estimate, Sampling, ServoParams, Tracker, TrackerInput};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;
#[path = "support/synthetic_frame.rs"]
mod synthetic_frame;

#[test]
fn tracking_a_frame_allocates_nothing_after_start_up() {
    let camera = PinholeCamera::kinect_640x480();
    let cam = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55)).unwrap();
    let robot = embedded_robot();
    let mut q = robot.home();
    q[0] = 0.3;
    q[1] = 0.4;
    q[3] = 1.1;
    let (rgb, depth) = synthetic_frame::synthetic_frame(&embedded_robot_fine(), &q, cam, &camera);
    for (estimate_joints, sampling) in [
        (false, Sampling::Even),
        (true, Sampling::Even),
        (true, Sampling::PerLink),
    ] {
        let params = ServoParams {
            estimate_joints,
            sampling,
            ..ServoParams::default()
        };
        let scene = RenderScene::from_robot(&robot);
        // Everything the tracker needs is allocated here, before the first frame.
        let mut tracker = Tracker::new(robot.clone(), scene, camera, params);
        let mut out = Estimate::with_joints(robot.dof());
        counting_alloc::reset();
        let mut converged = 0;
        for k in 0..6 {
            let a = k as f64;
            let offset = DAffine3::from_rotation_translation(
                DQuat::from_rotation_y(0.01 * (a - 2.5)),
                DVec3::new(0.01 * (a - 2.5), -0.008 * a, 0.02 * (a % 2.0)),
            );
            counting_alloc::counted(|| {
                tracker
                    .set_image(TrackerInput {
                        rgb: &rgb,
                        depth: &depth,
                        depth_scale: 0.001,
                    })
                    .unwrap();
                tracker.estimate_into(offset * cam, &q, &mut out).unwrap();
            });
            converged += out.converged as usize;
        }
        assert!(
            converged >= 4,
            "{converged} of 6 converged: the frames were tracked"
        );
        assert_eq!(
            counting_alloc::allocations(),
            0,
            "estimate_joints = {estimate_joints}, {sampling:?}"
        );
    }
}
