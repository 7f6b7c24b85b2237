//! Virtual visual servoing, one core, 640×480 (paper C): the real image's features (taking
//! the frame; colour Canny round the robot and over the frame; luma Canny over the frame as
//! the baseline in the same run; the eight distance transforms round the robot, over the whole
//! region and within the search radius),
//! one servoing iteration (render, match, numeric Jacobian, step; the first of a frame also
//! builds the distance transforms and the point grid), and a whole frame from a 2 cm / 1°
//! offset (and, as the baseline, without the refinement with edges weighted down), on frames of the simulated Kinect (noise, missing depth, table, object): the
//! embedded robot and, when `../shared` is present, the KUKA iiwa (tracking mesh, 1 mm);
//! keypoints: ORB detection on the frame, localisation from a 10 cm / 10° guess, and a whole
//! start from that guess.
//!
//! `cargo bench -p glance-benches --bench vvs`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DAffine3, DQuat, DVec3};
use glance::model::{RobotModel, embedded_robot, embedded_robot_fine, load_urdf};
use glance::render::{RenderScene, look_at};
use glance::vvs::keypoints::{
    DatabaseParams, KeypointDatabase, KeypointParams, OrbDetector, sample_configurations,
};
use glance::vvs::{
    COARSE_SEARCH_FROM_GUESS, CannyParams, DepthMatch, EdgeMap, Estimate, GrayImage,
    OrientedDistance, ServoParams, Tracker, TrackerInput,
};
use glance_ipc::RgbdFrame;
use glance_sim::camera_sim::CameraSim;

struct Case {
    name: &'static str,
    sim_robot: RobotModel,
    model: RobotModel,
    simplify: Option<f32>,
}

fn bench(c: &mut Criterion) {
    let cam = look_at(DVec3::new(1.5, 0.9, 1.1), DVec3::new(0.1, 0.0, 0.55)).unwrap();
    let mut cases = vec![Case {
        name: "embedded",
        sim_robot: embedded_robot_fine(),
        model: embedded_robot(),
        simplify: None,
    }];
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/robots");
    if shared.is_dir() {
        let kuka = load_urdf(&shared.join("kuka_iiwa/model.urdf"), &[]).unwrap();
        cases.push(Case {
            name: "kuka",
            sim_robot: kuka.clone(),
            model: kuka,
            simplify: Some(0.001),
        });
    }
    let mut group = c.benchmark_group("vvs");
    for case in cases {
        let mut sim = CameraSim::with_robot(case.sim_robot.clone(), cam, 3);
        let mut q = case.model.home();
        q[0] = 0.3;
        q[1] = 0.4;
        q[3] = if case.name == "kuka" { -1.1 } else { 1.1 };
        let mut frame = RgbdFrame::boxed_zeroed();
        sim.render_into(&q, &mut frame);
        let camera = *sim.camera();
        let input = TrackerInput {
            rgb: frame.rgb_image(),
            depth: frame.depth_image(),
            depth_scale: frame.depth_scale as f32,
        };
        let mut scene = RenderScene::from_robot(&case.model);
        if let Some(e) = case.simplify {
            scene = scene.simplified(e).0;
        }
        let mut tracker = Tracker::new(case.model.clone(), scene, camera, ServoParams::default());
        group.bench_function(format!("set_image_640x480/{}", case.name), |b| {
            b.iter(|| tracker.set_image(input).unwrap())
        });
        // The image, also when a filter skipped the bench above.
        tracker.set_image(input).unwrap();
        // The edges: colour Canny over the region round the rendered robot that the
        // tracker's first iteration computes them in (its drawn box grown by the search
        // radius and a margin, 58 px), and over the whole frame; the baseline in the same run
        // is Canny on the luma image of the whole frame, what the tracker did before it took
        // the colour gradient and looked only round the robot.
        tracker.estimate(cam, &q).unwrap();
        let [u0, u1, v0, v1] = tracker.rendering().drawn_bounds().unwrap();
        let region = [
            u0.saturating_sub(58),
            u1 + 58,
            v0.saturating_sub(58),
            v1 + 58,
        ];
        let mut channels = [0, 1, 2].map(|_| GrayImage::new(camera.width, camera.height));
        for (c, image) in channels.iter_mut().enumerate() {
            image.set_channel_from_rgb(input.rgb, c);
        }
        let mut edges = EdgeMap::new(camera.width, camera.height);
        let [r, g, b] = &channels;
        group.bench_function(format!("colour_canny_robot_region/{}", case.name), |bn| {
            bn.iter(|| edges.detect_colour_in([r, g, b], CannyParams::default(), region))
        });
        // The eight orientation-binned distance transforms over that region, of those edges.
        edges.detect_colour_in([r, g, b], CannyParams::default(), region);
        let mut distance = OrientedDistance::new(camera.width, camera.height);
        group.bench_function(
            format!("oriented_distance_robot_region/{}", case.name),
            |bn| bn.iter(|| distance.compute_in(&edges, region)),
        );
        // What the tracker computes: exact within its search radius (40 px, and 2 of slack).
        let reach = ServoParams::default().edge_search_px.ceil() as u32 + 2;
        group.bench_function(
            format!("oriented_distance_within_search/{}", case.name),
            |bn| bn.iter(|| distance.compute_near(&edges, region, reach)),
        );
        group.bench_function(format!("colour_canny_640x480/{}", case.name), |bn| {
            bn.iter(|| edges.detect_colour([r, g, b], CannyParams::default()))
        });
        let mut gray = GrayImage::new(camera.width, camera.height);
        group.bench_function(format!("luma_canny_640x480/{}", case.name), |bn| {
            bn.iter(|| {
                gray.set_from_rgb(input.rgb);
                edges.detect(&gray, CannyParams::default());
            })
        });
        let start = DAffine3::from_rotation_translation(
            DQuat::from_scaled_axis(DVec3::new(0.01, -0.01, 0.005)),
            DVec3::new(0.015, -0.01, 0.01),
        ) * cam;
        // One iteration of a frame already under way: run the frame's first iteration
        // (distance transforms, point grid) outside the timing, then time a second one.
        let one = ServoParams {
            max_iterations: 1,
            ..ServoParams::default()
        };
        tracker.set_params(one);
        tracker.estimate(start, &q).unwrap();
        group.bench_function(format!("first_iteration/{}", case.name), |b| {
            b.iter(|| {
                tracker.set_image(input).unwrap();
                tracker.estimate(start, &q).unwrap()
            })
        });
        group.bench_function(format!("one_iteration/{}", case.name), |b| {
            b.iter(|| tracker.estimate(start, &q).unwrap())
        });
        tracker.set_params(ServoParams::default());
        let est = tracker.estimate(start, &q).unwrap();
        eprintln!(
            "{}: whole frame: {} iterations, converged {}, residual {:.2} px",
            case.name, est.iterations, est.converged, est.residual_px
        );
        group.bench_function(format!("whole_frame/{}", case.name), |b| {
            b.iter(|| {
                tracker.set_image(input).unwrap();
                tracker.estimate(start, &q).unwrap()
            })
        });
        // The baselines in the same run: the refinement matching depth to the nearest point
        // (as the paper's 3-D feature does) rather than on the model point's pixel, and no
        // refinement at all.
        let default_weight = ServoParams::default().refine_edge_weight;
        for (label, refine_edge_weight) in
            [("nearest_depth", default_weight), ("no_refinement", 1.0)]
        {
            tracker.set_params(ServoParams {
                refine_edge_weight,
                depth_match: DepthMatch::Nearest,
                ..ServoParams::default()
            });
            let est = tracker.estimate(start, &q).unwrap();
            eprintln!(
                "{}: whole frame, {label}: {} iterations, converged {}",
                case.name, est.iterations, est.converged
            );
            group.bench_function(format!("whole_frame_{label}/{}", case.name), |b| {
                b.iter(|| {
                    tracker.set_image(input).unwrap();
                    tracker.estimate(start, &q).unwrap()
                })
            });
        }
        tracker.set_params(ServoParams::default());
        // Keypoints (paper C, III-C.3), for starts far from the truth: the database is built
        // outside the timing (random views and configurations), then detection on the frame,
        // localisation (detection, matching, RANSAC PnP), and a whole start from a 10 cm /
        // 10° guess (servoing from the guess and from the keypoints' pose, the better kept).
        let t0 = std::time::Instant::now();
        let mut scene = RenderScene::from_robot(&case.model);
        if let Some(e) = case.simplify {
            scene = scene.simplified(e).0;
        }
        let db_params = DatabaseParams::default();
        let configs = sample_configurations(&case.model, 8, db_params.seed);
        let db = KeypointDatabase::build(
            &case.model,
            &scene,
            &camera,
            &configs,
            &db_params,
            |_, _| {},
        );
        eprintln!(
            "{}: keypoint database of {} keypoints from {} renders in {:.1} s",
            case.name,
            db.keypoints.len(),
            configs.len() * db_params.views,
            t0.elapsed().as_secs_f64()
        );
        let kp = KeypointParams::default();
        let mut detector = OrbDetector::new(camera.width, camera.height, kp.orb);
        let mut found = Vec::new();
        gray.set_from_rgb(input.rgb);
        group.bench_function(format!("keypoints_detect_640x480/{}", case.name), |b| {
            b.iter(|| detector.detect(&gray, None, &mut found))
        });
        tracker.set_keypoints(db, kp).unwrap();
        tracker.set_params(ServoParams {
            coarse_search: COARSE_SEARCH_FROM_GUESS,
            ..ServoParams::default()
        });
        tracker.set_image(input).unwrap();
        let far = DAffine3::from_rotation_translation(
            DQuat::from_axis_angle(DVec3::new(0.3, -0.8, 0.5).normalize(), 10f64.to_radians()),
            DVec3::new(0.06, 0.05, -0.06),
        ) * cam;
        group.bench_function(format!("keypoints_locate/{}", case.name), |b| {
            b.iter(|| tracker.locate_from_keypoints(far, &q))
        });
        let mut e = Estimate::with_joints(q.len());
        group.bench_function(format!("from_guess_10cm_10deg/{}", case.name), |b| {
            b.iter(|| {
                tracker.set_image(input).unwrap();
                tracker.estimate_from_guess(far, &q, &mut e).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
