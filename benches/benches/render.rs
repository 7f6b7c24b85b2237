//! Frames per second of the CPU renderer (all three maps), one core, on the scenes of the
//! robot-pose issue: the Franka Panda (~103k triangles) and the KUKA iiwa (~15k) filling
//! 15–30 % of a 640×480 image, a close view, 320×240, and the embedded robot. Each scene is
//! timed four ways in the same run: glance (its AVX2 pass where the CPU has it), glance
//! without skipping the batches that face away (each triangle tested alone), glance's scalar
//! path, and a naive scalar rasteriser.
//!
//! `cargo bench -p glance-benches --bench render`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DAffine3, DVec3};
use glance::model::{DEFAULT_VISIBILITY_DIRECTIONS, RobotModel, embedded_robot, load_urdf};
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};

fn look_at(eye: DVec3, target: DVec3) -> DAffine3 {
    glance::render::look_at(eye, target).expect("eye and target differ")
}

struct Case {
    name: String,
    robot: RobotModel,
    q: Vec<f64>,
    view: DAffine3,
    camera: PinholeCamera,
    /// Render the tracking mesh simplified to within this many metres instead.
    simplify: Option<f32>,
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
        simplify: None,
    });
    if shared.is_dir() {
        let panda = load_urdf(&shared.join("franka_panda/panda.urdf"), &[]).unwrap();
        let q = vec![0.2, -0.4, 0.1, -2.0, 0.1, 1.6, 0.7, 0.03, 0.03];
        v.push(Case {
            name: "panda_640x480".into(),
            robot: panda.clone(),
            q: q.clone(),
            view: look_at(DVec3::new(0.8, 0.4, 0.6), DVec3::new(0.0, 0.0, 0.45)),
            camera: cam,
            simplify: None,
        });
        v.push(Case {
            name: "panda_tracking_1mm_640x480".into(),
            robot: panda.clone(),
            q: q.clone(),
            view: look_at(DVec3::new(0.8, 0.4, 0.6), DVec3::new(0.0, 0.0, 0.45)),
            camera: cam,
            simplify: Some(0.001),
        });
        let kuka = load_urdf(&shared.join("kuka_iiwa/model.urdf"), &[]).unwrap();
        v.push(Case {
            name: "kuka_tracking_1mm_640x480".into(),
            robot: kuka.clone(),
            q: vec![0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0],
            view: look_at(DVec3::new(0.75, -0.35, 0.75), DVec3::new(0.0, 0.0, 0.6)),
            camera: cam,
            simplify: Some(0.001),
        });
        let qk = vec![0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0];
        let far = look_at(DVec3::new(0.75, -0.35, 0.75), DVec3::new(0.0, 0.0, 0.6));
        v.push(Case {
            name: "kuka_640x480".into(),
            robot: kuka.clone(),
            q: qk.clone(),
            view: far,
            camera: cam,
            simplify: None,
        });
        v.push(Case {
            name: "kuka_close_640x480".into(),
            robot: kuka.clone(),
            q: qk.clone(),
            view: look_at(DVec3::new(0.22, -0.12, 0.4), DVec3::new(0.1, 0.0, 0.45)),
            camera: cam,
            simplify: None,
        });
        v.push(Case {
            name: "kuka_320x240".into(),
            robot: kuka,
            q: qk,
            view: far,
            camera: cam.scaled(320, 240),
            simplify: None,
        });
    }
    v
}

/// The baseline the issue asks for: a naive scalar rasteriser (bounding box + floating-point
/// edge functions, every vertex projected per triangle, every pixel of the box tested, no
/// fill rule) producing the same depth and link maps.
fn naive_render(
    scene: &RenderScene,
    poses: &[DAffine3],
    view: &DAffine3,
    cam: &PinholeCamera,
    depth: &mut [f32],
    link: &mut [u16],
) {
    depth.fill(f32::INFINITY);
    link.fill(0);
    let (w, h) = (cam.width as i32, cam.height as i32);
    for part in &scene.parts {
        let mesh = &scene.meshes()[part.mesh];
        let m = glam::Affine3A::from((*view * poses[part.link]).as_affine3()) * part.origin;
        for t in &mesh.triangles {
            let p = t.map(|i| m.transform_point3(mesh.positions[i as usize]));
            if p.iter().any(|v| v.z < cam.near) {
                continue;
            }
            let s = p.map(|v| cam.project(v));
            let mut area =
                (s[1].x - s[0].x) * (s[2].y - s[0].y) - (s[2].x - s[0].x) * (s[1].y - s[0].y);
            let (mut s, mut p) = (s, p);
            if area >= 0.0 {
                // A back face (the camera frame has y down): culled for closed meshes, drawn
                // double-sided otherwise, as glance does, so both produce the same maps.
                if scene.cull()[part.mesh] || area == 0.0 {
                    continue;
                }
                s.swap(1, 2);
                p.swap(1, 2);
                area = -area;
            }
            let x0 = (s[0].x.min(s[1].x).min(s[2].x).floor() as i32).max(0);
            let x1 = (s[0].x.max(s[1].x).max(s[2].x).ceil() as i32).min(w - 1);
            let y0 = (s[0].y.min(s[1].y).min(s[2].y).floor() as i32).max(0);
            let y1 = (s[0].y.max(s[1].y).max(s[2].y).ceil() as i32).min(h - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let (px, py) = (x as f32 + 0.5, y as f32 + 0.5);
                    let e = |a: glam::Vec2, b: glam::Vec2| {
                        (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x)
                    };
                    let (w0, w1, w2) = (e(s[1], s[2]), e(s[2], s[0]), e(s[0], s[1]));
                    if w0 <= 0.0 && w1 <= 0.0 && w2 <= 0.0 {
                        let (b0, b1, b2) = (w0 / area, w1 / area, w2 / area);
                        let z = 1.0 / (b0 / p[0].z + b1 / p[1].z + b2 / p[2].z);
                        let i = (y * w + x) as usize;
                        if z < depth[i] && z <= cam.far {
                            depth[i] = z;
                            link[i] = part.link as u16 + 1;
                        }
                    }
                }
            }
        }
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("render");
    for case in cases() {
        let mut scene = RenderScene::from_robot(&case.robot);
        if let Some(e) = case.simplify {
            scene = scene.simplified(e).0;
        }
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
        eprintln!(
            "{}: {} batches of eight facing away skipped whole (~{:.0} % of the triangles); \
             back faces in all {:.0} %",
            case.name,
            r.stats.back_facing_batches,
            100.0 * (8 * r.stats.back_facing_batches) as f64 / r.stats.triangles as f64,
            100.0 * r.stats.back_faces as f64 / r.stats.triangles as f64,
        );
        group.bench_function(format!("glance/{}", case.name), |b| {
            b.iter(|| r.render(&scene, &poses, &case.view, &case.camera, &mut t))
        });
        if case.simplify.is_none() {
            // The same scene with the triangles no outside camera sees dropped (the same
            // maps, fewer triangles to set up and scan).
            let (pruned, dropped) = scene.without_hidden(DEFAULT_VISIBILITY_DIRECTIONS);
            eprintln!(
                "{}: {dropped} hidden triangles dropped, {} drawn",
                case.name,
                pruned.triangle_count()
            );
            let mut rp = Rasterizer::new(&pruned);
            let mut tp = RenderTarget::new(&case.camera);
            group.bench_function(format!("glance_hidden_dropped/{}", case.name), |b| {
                b.iter(|| rp.render(&pruned, &poses, &case.view, &case.camera, &mut tp))
            });
        }
        let mut unskipped = Rasterizer::new(&scene);
        unskipped.set_batch_skipping(false);
        let mut tu = RenderTarget::new(&case.camera);
        group.bench_function(format!("glance_no_batch_skip/{}", case.name), |b| {
            b.iter(|| unskipped.render(&scene, &poses, &case.view, &case.camera, &mut tu))
        });
        // The same renderer with its AVX2 pass turned off: what a CPU without AVX2 gets.
        let mut scalar = Rasterizer::new(&scene);
        scalar.set_vector(false);
        let mut ts = RenderTarget::new(&case.camera);
        if r.vector() {
            group.bench_function(format!("glance_scalar/{}", case.name), |b| {
                b.iter(|| scalar.render(&scene, &poses, &case.view, &case.camera, &mut ts))
            });
        }
        let n = (case.camera.width * case.camera.height) as usize;
        let (mut depth, mut link) = (vec![0.0f32; n], vec![0u16; n]);
        naive_render(
            &scene,
            &poses,
            &case.view,
            &case.camera,
            &mut depth,
            &mut link,
        );
        let same = link.iter().zip(&t.link).filter(|(a, b)| a == b).count();
        eprintln!(
            "{}: naive and glance agree on {:.2} % of the link map",
            case.name,
            100.0 * same as f64 / n as f64
        );
        group.bench_function(format!("naive/{}", case.name), |b| {
            b.iter(|| {
                naive_render(
                    &scene,
                    &poses,
                    &case.view,
                    &case.camera,
                    &mut depth,
                    &mut link,
                )
            })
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
