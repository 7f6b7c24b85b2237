//! The AVX2 triangle pass against the scalar path: the same pixels, the same depth bits, the
//! same link indices and the same counts, on robots seen near and far, cut by the near plane
//! and the image border, and on a soup of random triangles of every size drawn double-sided.
//! Skipping the batches that face away against testing each triangle alone: the same frame.

use std::path::Path;

use glam::{DAffine3, DVec3, Vec3};
use glance::model::{RobotModel, TriMesh, embedded_robot, load_urdf};
use glance::render::{PinholeCamera, RasterStats, Rasterizer, RenderScene, RenderTarget};
use rand::{Rng, SeedableRng, rngs::SmallRng};

fn look_at(eye: DVec3, target: DVec3) -> DAffine3 {
    glance::render::look_at(eye, target).expect("eye and target differ")
}

/// Renders with both paths and asserts that they agree bit for bit; returns the counts.
fn assert_paths_agree(
    scene: &RenderScene,
    poses: &[DAffine3],
    view: DAffine3,
    what: &str,
) -> RasterStats {
    let camera = PinholeCamera::kinect_640x480();
    let mut vector = Rasterizer::new(scene);
    let mut scalar = Rasterizer::new(scene);
    scalar.set_vector(false);
    assert!(!scalar.vector());
    let (mut tv, mut ts) = (RenderTarget::new(&camera), RenderTarget::new(&camera));
    // Twice, so that clearing what the last frame drew is checked too.
    for _ in 0..2 {
        vector.render(scene, poses, &view, &camera, &mut tv);
        scalar.render(scene, poses, &view, &camera, &mut ts);
    }
    assert_eq!(vector.stats, scalar.stats, "{what}: counts differ");
    let depth_bits = |t: &RenderTarget| t.inv_depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>();
    let (dv, ds) = (depth_bits(&tv), depth_bits(&ts));
    let differing = dv.iter().zip(&ds).filter(|(a, b)| a != b).count();
    assert_eq!(differing, 0, "{what}: {differing} depths differ");
    assert!(tv.link == ts.link, "{what}: link maps differ");
    assert_eq!(
        tv.drawn_bounds(),
        ts.drawn_bounds(),
        "{what}: drawn bounds differ"
    );
    vector.stats
}

fn robot_views(robot: &RobotModel, q: &[f64], name: &str) {
    let scene = RenderScene::from_robot(robot);
    let poses = robot.forward_kinematics(q);
    let views = [
        (
            "far",
            look_at(DVec3::new(1.8, 0.9, 1.0), DVec3::new(0.0, 0.0, 0.6)),
        ),
        (
            "mid",
            look_at(DVec3::new(0.8, 0.4, 0.6), DVec3::new(0.0, 0.0, 0.45)),
        ),
        (
            "close",
            look_at(DVec3::new(0.35, -0.2, 0.5), DVec3::new(0.0, 0.0, 0.5)),
        ),
        // The camera a few centimetres from the base: the near plane cuts it.
        (
            "inside",
            look_at(DVec3::new(0.12, 0.01, 0.15), DVec3::new(0.0, 0.0, 0.15)),
        ),
        (
            "very far",
            look_at(DVec3::new(6.0, 3.0, 2.0), DVec3::new(0.0, 0.0, 0.5)),
        ),
    ];
    let mut near_clipped = 0;
    for (view_name, view) in views {
        let what = format!("{name}, {view_name}");
        let stats = assert_paths_agree(&scene, &poses, view, &what);
        assert!(stats.fragments > 0, "{what}: nothing drawn");
        near_clipped += stats.near_clipped;
        assert_skipping_changes_nothing(&scene, &poses, view, &what);
    }
    assert!(near_clipped > 0, "{name}: no view cut by the near plane");
}

/// Renders with and without skipping the batches that face away and asserts the same frame,
/// with a good share of the back faces skipped whole.
fn assert_skipping_changes_nothing(
    scene: &RenderScene,
    poses: &[DAffine3],
    view: DAffine3,
    what: &str,
) {
    let camera = PinholeCamera::kinect_640x480();
    let mut skipping = Rasterizer::new(scene);
    let mut each = Rasterizer::new(scene);
    each.set_batch_skipping(false);
    let (mut tk, mut te) = (RenderTarget::new(&camera), RenderTarget::new(&camera));
    skipping.render(scene, poses, &view, &camera, &mut tk);
    each.render(scene, poses, &view, &camera, &mut te);
    let differing = tk
        .inv_depth
        .iter()
        .zip(&te.inv_depth)
        .filter(|(a, b)| a.to_bits() != b.to_bits())
        .count();
    assert_eq!(
        differing, 0,
        "{what}: {differing} depths differ with skipping"
    );
    assert!(tk.link == te.link, "{what}: link maps differ with skipping");
    let (sk, se) = (skipping.stats, each.stats);
    assert_eq!(each.stats.back_facing_batches, 0);
    assert_eq!(sk.triangles, se.triangles);
    // Skipped triangles are back faces that the triangle test finds (or would have found
    // outside the image or without a pixel centre first).
    assert!(sk.back_faces >= se.back_faces, "{what}: {sk:?} vs {se:?}");
    assert!(sk.scanned <= se.scanned && sk.fragments <= se.fragments);
    let skipped = 8 * sk.back_facing_batches;
    assert!(
        skipped as f64 > 0.25 * sk.triangles as f64,
        "{what}: {skipped} of {} triangles in skipped batches",
        sk.triangles
    );
}

#[test]
fn the_vector_pass_draws_what_the_scalar_path_draws() {
    if !Rasterizer::new(&RenderScene::default()).vector() {
        eprintln!("no AVX2 on this CPU: both paths are the scalar one; nothing to compare");
        return;
    }
    let embedded = embedded_robot();
    let mut q = embedded.home();
    q[1] = 0.4;
    q[3] = 1.0;
    robot_views(&embedded, &q, "embedded robot");
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/robots");
    if shared.is_dir() {
        let kuka = load_urdf(&shared.join("kuka_iiwa/model.urdf"), &[]).unwrap();
        robot_views(&kuka, &[0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0], "KUKA iiwa");
        let panda = load_urdf(&shared.join("franka_panda/panda.urdf"), &[]).unwrap();
        let q = [0.2, -0.4, 0.1, -2.0, 0.1, 1.6, 0.7, 0.03, 0.03];
        robot_views(&panda, &q, "Franka Panda");
        // The tracking mesh, and the raw meshes, every one drawn double-sided.
        let (tracking, _) = RenderScene::from_robot(&panda).simplified(0.001);
        let raw = RenderScene::from_robot_unrepaired(&panda);
        assert!(raw.cull().iter().all(|c| !c), "double-sided meshes to test");
        let poses = panda.forward_kinematics(&q);
        let view = look_at(DVec3::new(0.8, 0.4, 0.6), DVec3::new(0.0, 0.0, 0.45));
        assert_paths_agree(&raw, &poses, view, "Panda raw meshes, double-sided");
        assert_paths_agree(&tracking, &poses, view, "Panda tracking mesh");
    }
}

#[test]
fn the_vector_pass_agrees_on_random_triangles_of_every_size() {
    let mut rng = SmallRng::seed_from_u64(7);
    let mut mesh = TriMesh::default();
    for _ in 0..20_000 {
        // Sizes from far below a pixel to larger than the image, some crossing the near
        // plane (z = 0.1) and the image border.
        let size = 10f32.powf(rng.random_range(-4.0..0.5));
        let centre = Vec3::new(
            rng.random_range(-1.5..1.5),
            rng.random_range(-1.2..1.2),
            rng.random_range(0.05..3.0),
        );
        let base = mesh.positions.len() as u32;
        for _ in 0..3 {
            let offset = Vec3::new(
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
            );
            mesh.positions.push(centre + offset * size);
        }
        mesh.triangles.push([base, base + 1, base + 2]);
    }
    let scene = RenderScene::from_mesh(mesh);
    assert!(!scene.cull()[0], "an open soup is drawn double-sided");
    let stats = assert_paths_agree(&scene, &[DAffine3::IDENTITY], DAffine3::IDENTITY, "soup");
    assert!(stats.fragments > 100_000, "{stats:?}");
    assert!(stats.near_clipped > 0 && stats.outside > 0, "{stats:?}");
}

#[test]
fn a_frame_leaves_nothing_of_the_one_before() {
    // Clearing touches only what the last frame marked drawn: a robot drawn from one side and
    // then from another must give the second picture exactly, in both paths.
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot);
    let mut q = robot.home();
    q[1] = 0.5;
    q[3] = 1.1;
    let poses = robot.forward_kinematics(&q);
    let camera = PinholeCamera::kinect_640x480();
    let first = look_at(DVec3::new(1.2, 0.6, 0.9), DVec3::new(0.0, 0.0, 0.6));
    let second = look_at(DVec3::new(-0.9, -1.0, 1.3), DVec3::new(0.1, 0.0, 0.5));
    for vector in [true, false] {
        let mut r = Rasterizer::new(&scene);
        r.set_vector(vector);
        let mut reused = RenderTarget::new(&camera);
        r.render(&scene, &poses, &first, &camera, &mut reused);
        let first_coverage = reused.coverage();
        r.render(&scene, &poses, &second, &camera, &mut reused);
        let mut fresh = RenderTarget::new(&camera);
        r.render(&scene, &poses, &second, &camera, &mut fresh);
        assert!(first_coverage > 5_000 && fresh.coverage() > 5_000);
        assert!(
            reused.link == fresh.link,
            "vector {vector}: stale link indices"
        );
        assert!(
            reused.inv_depth == fresh.inv_depth,
            "vector {vector}: stale depths"
        );
    }
}

#[test]
fn wide_boxes_with_level_edges_agree_up_to_the_image_corner() {
    // Wide boxes go to their own kernel in the vector pass: rectangles (two triangles, each
    // with an edge level in the image, whose rows are wholly in or out) and slanted strips,
    // some reaching past the image's last row and column, where a row's last chunk of eight
    // would pass the buffers' end.
    let camera = PinholeCamera::kinect_640x480();
    // The camera-frame point seen at pixel position (u, v) at depth z (the renderer adds half
    // a pixel: a whole v lies on the centres of row v).
    let at = |u: f32, v: f32, z: f32| {
        Vec3::new(
            (u - camera.cx) * z / camera.fx,
            (v - camera.cy) * z / camera.fy,
            z,
        )
    };
    let mut rng = SmallRng::seed_from_u64(11);
    let mut mesh = TriMesh::default();
    for k in 0..600 {
        // Rows of the top and bottom edges (fractional: between pixel centres; whole: on a
        // row of centres, where the fill rule decides), some past the image's last row.
        let (mut top, mut bottom) = if k % 5 == 0 {
            (
                rng.random_range(300.0..470.0),
                rng.random_range(470.0..520.0),
            )
        } else {
            let top: f32 = rng.random_range(-40.0..470.0);
            (top, top + rng.random_range(1.0..200.0))
        };
        if k % 2 == 0 {
            (top, bottom) = (top.round(), bottom.round());
        }
        let (left, width): (f32, f32) = if k % 5 == 0 {
            (
                rng.random_range(450.0..630.0),
                rng.random_range(20.0..200.0),
            )
        } else {
            (rng.random_range(-40.0..620.0), rng.random_range(9.0..300.0))
        };
        let slant = if k % 3 == 0 {
            rng.random_range(-60.0..60.0)
        } else {
            0.0
        };
        let (z_top, z_bottom) = (rng.random_range(0.8..2.5), rng.random_range(0.8..2.5));
        let base = mesh.positions.len() as u32;
        mesh.positions.extend([
            at(left, top, z_top),
            at(left + width, top, z_top),
            at(left + width + slant, bottom, z_bottom),
            at(left + slant, bottom, z_bottom),
        ]);
        mesh.triangles
            .extend([[base, base + 1, base + 2], [base, base + 2, base + 3]]);
    }
    let scene = RenderScene::from_mesh(mesh);
    let stats = assert_paths_agree(&scene, &[DAffine3::IDENTITY], DAffine3::IDENTITY, "strips");
    assert!(stats.fragments > 200_000, "{stats:?}");
    // One strip alone in the image's corner, for each length of its last row's span modulo
    // eight (over many, the corner's nearest strip may by chance end on a whole chunk).
    for columns in 9..=17 {
        let left = 640.0 - columns as f32;
        let mut mesh = TriMesh::default();
        mesh.positions.extend([
            at(left, 460.0, 1.0),
            at(650.0, 460.0, 1.2),
            at(650.0, 490.0, 1.3),
            at(left, 490.0, 1.1),
        ]);
        mesh.triangles.extend([[0, 1, 2], [0, 2, 3]]);
        let scene = RenderScene::from_mesh(mesh);
        let what = format!("{columns} columns in the corner");
        assert_paths_agree(&scene, &[DAffine3::IDENTITY], DAffine3::IDENTITY, &what);
        let mut r = Rasterizer::new(&scene);
        let mut t = RenderTarget::new(&camera);
        let identity = [DAffine3::IDENTITY];
        r.render(&scene, &identity, &DAffine3::IDENTITY, &camera, &mut t);
        assert!(
            t.link[t.link.len() - 1] != 0,
            "{what}: the last pixel is covered"
        );
    }
}
