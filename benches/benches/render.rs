//! Frames per second of the CPU renderer (all three maps), one core, on the scenes of the
//! robot-pose issue: the Franka Panda (~103k triangles) and the KUKA iiwa (~15k) filling
//! 15–30 % of a 640×480 image, a close view, 320×240, and the embedded robot.
//!
//! `cargo bench -p glance-benches --bench render`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DAffine3, DMat3, DVec3};
use glance::model::{RobotModel, embedded_robot, load_urdf};
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};

fn look_at(eye: DVec3, target: DVec3) -> DAffine3 {
    let z = (target - eye).normalize();
    let x = z.cross(DVec3::Z).normalize();
    let y = z.cross(x);
    DAffine3::from_mat3_translation(DMat3::from_cols(x, y, z), eye).inverse()
}

struct Case {
    name: String,
    robot: RobotModel,
    q: Vec<f64>,
    view: DAffine3,
    camera: PinholeCamera,
}

fn cases() -> Vec<Case> {
    let mut v = Vec::new();
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/robots");
    let cam = PinholeCamera::kinect_640x480();
    let embedded = embedded_robot();
    let mut q = embedded.home();
    q[1] = 0.4;
    q[3] = 1.0;
    v.push(Case {
        name: "embedded_640x480".into(),
        robot: embedded,
        q,
        view: look_at(DVec3::new(1.8, 0.9, 1.0), DVec3::new(0.0, 0.0, 0.65)),
        camera: cam,
    });
    if shared.is_dir() {
        let panda = load_urdf(&shared.join("franka_panda/panda.urdf"), &[]).unwrap();
        let q = vec![0.2, -0.4, 0.1, -2.0, 0.1, 1.6, 0.7, 0.03, 0.03];
        v.push(Case {
            name: "panda_640x480".into(),
            robot: panda.clone(),
            q: q.clone(),
            view: look_at(DVec3::new(1.3, 0.65, 0.8), DVec3::new(0.0, 0.0, 0.45)),
            camera: cam,
        });
        let kuka = load_urdf(&shared.join("kuka_iiwa/model.urdf"), &[]).unwrap();
        let qk = vec![0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0];
        let far = look_at(DVec3::new(1.7, -0.8, 1.0), DVec3::new(0.0, 0.0, 0.6));
        v.push(Case {
            name: "kuka_640x480".into(),
            robot: kuka.clone(),
            q: qk.clone(),
            view: far,
            camera: cam,
        });
        v.push(Case {
            name: "kuka_close_640x480".into(),
            robot: kuka.clone(),
            q: qk.clone(),
            view: look_at(DVec3::new(0.75, -0.35, 0.75), DVec3::new(0.0, 0.0, 0.6)),
            camera: cam,
        });
        v.push(Case {
            name: "kuka_320x240".into(),
            robot: kuka,
            q: qk,
            view: far,
            camera: cam.scaled(320, 240),
        });
    }
    v
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    for case in cases() {
        let scene = RenderScene::from_robot(&case.robot);
        let poses = case.robot.forward_kinematics(&case.q);
        let mut r = Rasterizer::new(&scene);
        let mut t = RenderTarget::new(&case.camera);
        r.render(&scene, &poses, &case.view, &case.camera, &mut t);
        let fill = t.coverage() as f64 / (case.camera.width * case.camera.height) as f64;
        eprintln!(
            "{}: {} triangles, {:.1} % of the image covered",
            case.name,
            scene.triangle_count(),
            100.0 * fill
        );
        group.bench_function(&case.name, |b| {
            b.iter(|| r.render(&scene, &poses, &case.view, &case.camera, &mut t))
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
