//! Virtual visual servoing, one core, 640×480 (paper C): the real image's features (Canny +
//! eight distance transforms), one servoing iteration, and a whole frame from a 2 cm / 1°
//! offset, on the embedded robot (synthetic frame from its fine model).
//!
//! `cargo bench -p glance-benches --bench vvs`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DAffine3, DQuat, DVec3};
use glance::model::{embedded_robot, embedded_robot_fine};
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget, look_at};
use glance::vvs::{ServoParams, Tracker, TrackerInput};

/// Shaded grey RGB and depth (mm) of the fine robot: the "real" frame.
fn frame(q: &[f64], cam: DAffine3, camera: &PinholeCamera) -> (Vec<u8>, Vec<u16>) {
    let robot = embedded_robot_fine();
    let scene = RenderScene::from_robot(&robot);
    let mut t = RenderTarget::new(camera);
    Rasterizer::new(&scene).render(&scene, &robot.forward_kinematics(q), &cam, camera, &mut t);
    let n = (camera.width * camera.height) as usize;
    let mut rgb = vec![0u8; 3 * n];
    let mut depth = vec![0u16; n];
    for i in 0..n {
        let g = if t.link[i] == 0 {
            80
        } else {
            depth[i] = (1000.0 / t.inv_depth[i]).round() as u16;
            150 + (t.link[i] as u8 % 5) * 20
        };
        rgb[3 * i..3 * i + 3].fill(g);
    }
    (rgb, depth)
}

fn bench(c: &mut Criterion) {
    let camera = PinholeCamera::kinect_640x480();
    let cam = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55)).unwrap();
    let robot = embedded_robot();
    let mut q = robot.home();
    q[0] = 0.3;
    q[1] = 0.4;
    q[3] = 1.1;
    let (rgb, depth) = frame(&q, cam, &camera);
    let input = TrackerInput {
        rgb: &rgb,
        depth: &depth,
        depth_scale: 0.001,
    };
    let scene = RenderScene::from_robot(&robot);
    let mut tracker = Tracker::new(robot.clone(), scene, camera, ServoParams::default());
    let mut group = c.benchmark_group("vvs");
    group.bench_function("image_features_640x480", |b| {
        b.iter(|| tracker.set_image(input).unwrap())
    });
    let start = DAffine3::from_rotation_translation(
        DQuat::from_scaled_axis(DVec3::new(0.01, -0.01, 0.005)),
        DVec3::new(0.015, -0.01, 0.01),
    ) * cam;
    let one = ServoParams {
        max_iterations: 1,
        ..ServoParams::default()
    };
    tracker.set_params(one);
    group.bench_function("one_iteration_embedded", |b| {
        b.iter(|| tracker.estimate(start, &q).unwrap())
    });
    tracker.set_params(ServoParams::default());
    let est = tracker.estimate(start, &q).unwrap();
    eprintln!(
        "whole frame: {} iterations, converged {}, residual {:.2} px",
        est.iterations, est.converged, est.residual_px
    );
    group.bench_function("whole_frame_embedded", |b| {
        b.iter(|| {
            tracker.set_image(input).unwrap();
            tracker.estimate(start, &q).unwrap()
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
