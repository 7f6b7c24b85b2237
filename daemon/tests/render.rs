//! Renderer: analytic cases (a cube's outline, a plane's depth), no cracks and no double
//! coverage, and agreement with ray casting (parry3d) on real robot meshes.

use std::path::Path;

use glam::{DAffine3, DQuat, DVec3, Vec3};
use glance::model::{TriMesh, box_mesh, cylinder_mesh, embedded_robot, load_urdf, sphere_mesh};
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};

fn render(
    scene: &RenderScene,
    poses: &[DAffine3],
    cam_from_world: DAffine3,
    camera: &PinholeCamera,
) -> (RenderTarget, u64) {
    let mut r = Rasterizer::new(scene);
    let mut t = RenderTarget::new(camera);
    r.render(scene, poses, &cam_from_world, camera, &mut t);
    (t, r.stats.fragments)
}

#[test]
fn a_cube_covers_the_expected_pixels_at_the_expected_depth() {
    let camera = PinholeCamera::kinect_640x480();
    let scene = RenderScene::from_mesh(box_mesh(Vec3::splat(0.2)));
    let pose = [DAffine3::from_translation(DVec3::new(0.05, -0.03, 1.0))];
    let (t, fragments) = render(&scene, &pose, DAffine3::IDENTITY, &camera);
    // The front face z = 0.9 projects to an axis-aligned square.
    let (x0, x1) = (
        525.0 * (0.05 - 0.1) / 0.9 + 320.0,
        525.0 * (0.05 + 0.1) / 0.9 + 320.0,
    );
    let (y0, y1) = (
        525.0 * (-0.03 - 0.1) / 0.9 + 240.0,
        525.0 * (-0.03 + 0.1) / 0.9 + 240.0,
    );
    let mut mismatches_inside = 0;
    for v in 0..480u32 {
        for u in 0..640u32 {
            let (cx, cy) = (u as f64 + 0.5, v as f64 + 0.5);
            let inside = cx > x0 && cx < x1 && cy > y0 && cy < y1;
            let near_outline = (cx - x0).abs() < 1.0
                || (cx - x1).abs() < 1.0
                || (cy - y0).abs() < 1.0
                || (cy - y1).abs() < 1.0;
            if inside != t.silhouette(u, v) && !near_outline {
                mismatches_inside += 1;
            }
            if inside && !near_outline {
                let d = t.depth(u, v).unwrap();
                assert!((d - 0.9).abs() < 1e-5, "depth {d} at ({u}, {v})");
                assert_eq!(t.link_at(u, v), Some(0));
            }
        }
    }
    assert_eq!(
        mismatches_inside, 0,
        "pixels wrong by more than 1 px from the outline"
    );
    // Only the front faces are drawn, each pixel once.
    assert_eq!(fragments as usize, t.coverage());
}

#[test]
fn depth_of_a_tilted_plane_matches_the_analytic_value() {
    let camera = PinholeCamera::kinect_640x480();
    // A thin, wide box tilted 30° about y, centred 1.5 m ahead: its front face is a plane.
    let scene = RenderScene::from_mesh(box_mesh(Vec3::new(4.0, 4.0, 0.01)));
    let rot = DQuat::from_rotation_y(30f64.to_radians());
    let pose = [DAffine3::from_rotation_translation(
        rot,
        DVec3::new(0.0, 0.0, 1.5),
    )];
    let (t, _) = render(&scene, &pose, DAffine3::IDENTITY, &camera);
    let n = rot * DVec3::Z; // plane normal
    let p0 = DVec3::new(0.0, 0.0, 1.5) - n * 0.005; // front face (towards the camera)
    let mut checked = 0;
    for v in (20..460).step_by(37) {
        for u in (20..620).step_by(41) {
            let ray = DVec3::new((u as f64 - 319.5) / 525.0, (v as f64 - 239.5) / 525.0, 1.0);
            let z = n.dot(p0) / n.dot(ray);
            let d = t.depth(u, v).expect("the plane fills the view") as f64;
            assert!((d - z).abs() < 2e-4 * z, "({u}, {v}): {d} vs {z}");
            checked += 1;
        }
    }
    assert!(checked > 100);
}

fn rows_are_contiguous(t: &RenderTarget) -> bool {
    (0..t.height).all(|v| {
        let covered: Vec<u32> = (0..t.width).filter(|&u| t.silhouette(u, v)).collect();
        covered.windows(2).all(|w| w[1] == w[0] + 1)
    })
}

#[test]
fn closed_convex_meshes_render_without_cracks_or_double_coverage() {
    let camera = PinholeCamera::kinect_640x480();
    for (mesh, name) in [
        (sphere_mesh(0.15, 40), "sphere"),
        (cylinder_mesh(0.1, 0.3, 64), "cylinder"),
    ] {
        for k in 0..5 {
            let rot = DQuat::from_euler(glam::EulerRot::XYZ, 0.3 * k as f64, 0.7 * k as f64, 0.1);
            let pose = [DAffine3::from_rotation_translation(
                rot,
                DVec3::new(0.01 * k as f64, 0.02, 0.8 + 0.1 * k as f64),
            )];
            let scene = RenderScene::from_mesh(mesh.clone());
            let (t, fragments) = render(&scene, &pose, DAffine3::IDENTITY, &camera);
            assert!(t.coverage() > 1000, "{name} visible");
            assert!(
                rows_are_contiguous(&t),
                "{name}: a background pixel inside the silhouette (crack)"
            );
            // A convex closed mesh has one front layer: every covered pixel drawn exactly once.
            assert_eq!(
                fragments as usize,
                t.coverage(),
                "{name}: shared edges covered twice"
            );
        }
    }
}

#[test]
fn a_fan_around_a_pixel_centre_covers_it_once() {
    // Eight triangles meeting at a vertex that projects exactly onto a pixel centre, and
    // spokes through pixel centres: each pixel must be drawn once.
    let camera = PinholeCamera::kinect_640x480();
    let c = Vec3::new(0.0, 0.0, 1.0); // projects to (320.0, 240.0): the centre of pixel (319.5 + 0.5)
    let mut m = TriMesh {
        positions: vec![c],
        triangles: vec![],
    };
    for i in 0..8 {
        let a = std::f32::consts::TAU * i as f32 / 8.0;
        m.positions.push(c + 0.2 * Vec3::new(a.cos(), a.sin(), 0.0));
    }
    for i in 0..8u32 {
        // Counter-clockwise seen from the camera (looking along +z): front faces.
        m.triangles.push([0, 1 + (i + 1) % 8, 1 + i]);
    }
    let scene = RenderScene::from_mesh(m);
    let (t, fragments) = render(&scene, &[DAffine3::IDENTITY], DAffine3::IDENTITY, &camera);
    assert!(t.silhouette(319, 239), "the centre pixel is covered");
    assert_eq!(fragments as usize, t.coverage(), "no pixel drawn twice");
    assert!(rows_are_contiguous(&t));
}

#[test]
fn near_plane_clipping_keeps_the_visible_part() {
    let camera = PinholeCamera::kinect_640x480();
    // A long box reaching behind the camera.
    let scene = RenderScene::from_mesh(box_mesh(Vec3::new(0.1, 0.1, 2.0)));
    let pose = [DAffine3::from_translation(DVec3::new(0.0, 0.1, 0.5))];
    let (t, _) = render(&scene, &pose, DAffine3::IDENTITY, &camera);
    let depths: Vec<f32> = (0..480)
        .flat_map(|v| (0..640).map(move |u| (u, v)))
        .filter_map(|(u, v)| t.depth(u, v))
        .collect();
    assert!(!depths.is_empty());
    assert!(
        depths.iter().all(|&d| d >= camera.near - 1e-4),
        "nothing in front of the near plane"
    );
}

/// `../shared/robots`, when present.
fn shared_robots() -> Option<std::path::PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/robots");
    p.is_dir().then_some(p)
}

/// Depth and link index at sampled pixels against parry3d ray casts of the same meshes,
/// away from silhouette and depth edges.
fn check_against_ray_casting(
    robot: &glance::model::RobotModel,
    q: &[f64],
    cam_from_world: DAffine3,
) {
    use parry3d::math::Vector;
    use parry3d::query::{Ray, RayCast};
    let camera = PinholeCamera::kinect_640x480();
    let scene = RenderScene::from_robot(robot);
    let poses = robot.forward_kinematics(q);
    let (mut t, _) = render(&scene, &poses, cam_from_world, &camera);
    t.compute_edges(0.01);
    let world_from_cam = cam_from_world.inverse();
    let meshes: Vec<(usize, parry3d::shape::TriMesh)> = scene
        .world_mesh(&poses)
        .into_iter()
        .filter(|(_, m)| !m.triangles.is_empty())
        .map(|(l, m)| {
            let v = m
                .positions
                .iter()
                .map(|p| Vector::new(p.x, p.y, p.z))
                .collect();
            (
                l,
                parry3d::shape::TriMesh::new(v, m.triangles.clone()).unwrap(),
            )
        })
        .collect();
    let origin = world_from_cam.translation.as_vec3();
    let mut checked = 0;
    for v in (5..475).step_by(4) {
        for u in (5..635).step_by(4) {
            let Some(link) = t.link_at(u, v) else {
                continue;
            };
            // Away from edges: the pixel and its neighbours are inside one surface.
            let flat = (-2i32..=2).all(|dv| {
                (-2i32..=2).all(|du| t.edges[((v as i32 + dv) * 640 + u as i32 + du) as usize] == 0)
            });
            if !flat {
                continue;
            }
            let dir_cam = camera.back_project(u, v, 1.0).as_dvec3();
            let dir = (world_from_cam.matrix3 * dir_cam).as_vec3();
            let ray = Ray::new(
                Vector::new(origin.x, origin.y, origin.z),
                Vector::new(dir.x, dir.y, dir.z),
            );
            let mut best: Option<(f32, usize)> = None;
            for (l, m) in &meshes {
                if let Some(toi) = m.cast_local_ray(&ray, 100.0, false)
                    && best.is_none_or(|(b, _)| toi < b)
                {
                    best = Some((toi, *l));
                }
            }
            // dir has z = 1 in the camera frame, so the ray parameter is the depth.
            let (depth, hit_link) = best.expect("the ray hits what the renderer drew");
            let d = t.depth(u, v).unwrap();
            assert!(
                (d - depth).abs() < 1e-3,
                "pixel ({u}, {v}): rendered {d} m, ray cast {depth} m"
            );
            assert_eq!(link, hit_link, "pixel ({u}, {v})");
            checked += 1;
        }
    }
    assert!(checked > 200, "only {checked} pixels checked");
}

fn look_at(eye: DVec3, target: DVec3) -> DAffine3 {
    glance::render::look_at(eye, target).expect("eye and target differ")
}

#[test]
fn renders_agree_with_ray_casting() {
    let robot = embedded_robot();
    let mut q = robot.home();
    q[1] = 0.5;
    q[3] = 1.2;
    check_against_ray_casting(
        &robot,
        &q,
        look_at(DVec3::new(1.6, 0.8, 1.0), DVec3::new(0.0, 0.0, 0.7)),
    );
    if let Some(dir) = shared_robots() {
        let panda = load_urdf(&dir.join("franka_panda/panda.urdf"), &[]).unwrap();
        let q = [0.2, -0.4, 0.1, -2.0, 0.1, 1.6, 0.7, 0.03, 0.03];
        check_against_ray_casting(
            &panda,
            &q,
            look_at(DVec3::new(1.2, 0.6, 0.8), DVec3::new(0.0, 0.0, 0.45)),
        );
        let kuka = load_urdf(&dir.join("kuka_iiwa/model.urdf"), &[]).unwrap();
        check_against_ray_casting(
            &kuka,
            &[0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0],
            look_at(DVec3::new(1.5, -0.7, 0.9), DVec3::new(0.0, 0.0, 0.6)),
        );
    }
}

#[test]
fn a_mesh_with_a_flipped_triangle_renders_without_a_hole() {
    // Real meshes have flipped triangles and holes: such a mesh is drawn double-sided, so the
    // flipped front triangle still covers its pixels.
    let camera = PinholeCamera::kinect_640x480();
    let mut mesh = box_mesh(Vec3::splat(0.3));
    let closed = RenderScene::from_mesh(mesh.clone());
    assert!(closed.cull()[0]);
    for t in &mut mesh.triangles {
        t.swap(1, 2); // every triangle flipped: only double-sided drawing shows anything
    }
    let flipped = RenderScene::from_mesh(mesh);
    assert!(!flipped.cull()[0]);
    let pose = [DAffine3::from_translation(DVec3::new(0.0, 0.0, 1.2))];
    let (a, _) = render(&closed, &pose, DAffine3::IDENTITY, &camera);
    let (b, _) = render(&flipped, &pose, DAffine3::IDENTITY, &camera);
    assert_eq!(a.coverage(), b.coverage());
    assert!(
        (a.depth(320, 240).unwrap() - b.depth(320, 240).unwrap()).abs() < 1e-6,
        "the nearest surface wins the depth test"
    );
}

/// Pixels where two renders differ in silhouette, and pixels covered by both whose depths
/// differ by more than `tol` metres.
fn differences(a: &RenderTarget, b: &RenderTarget, tol: f32) -> (usize, usize) {
    let n = a.link.len();
    let silhouette = (0..n)
        .filter(|&i| (a.link[i] != 0) != (b.link[i] != 0))
        .count();
    let depth = (0..n)
        .filter(|&i| a.link[i] != 0 && b.link[i] != 0)
        .filter(|&i| (1.0 / a.inv_depth[i] - 1.0 / b.inv_depth[i]).abs() > tol)
        .count();
    (silhouette, depth)
}

#[test]
fn capping_holes_and_culling_renders_what_double_sided_drawing_renders() {
    // Repair is only worth its speed if the picture stays the same: the real robots' open
    // meshes, capped and culled, against the raw meshes drawn double-sided.
    let Some(dir) = shared_robots() else { return };
    let camera = PinholeCamera::kinect_640x480();
    for (urdf, q, eye) in [
        (
            "franka_panda/panda.urdf",
            vec![0.2, -0.4, 0.1, -2.0, 0.1, 1.6, 0.7, 0.03, 0.03],
            DVec3::new(0.8, 0.4, 0.6),
        ),
        (
            "kuka_iiwa/model.urdf",
            vec![0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0],
            DVec3::new(0.75, -0.35, 0.75),
        ),
    ] {
        let robot = load_urdf(&dir.join(urdf), &[]).unwrap();
        let repaired = RenderScene::from_robot(&robot);
        let capped = repaired
            .repairs()
            .iter()
            .filter(|r| r.holes_capped > 0)
            .count();
        assert!(capped > 0, "{urdf}: the real meshes have holes");
        if urdf.starts_with("franka") {
            // The hand too: its holes run along other parts (edges with three triangles).
            assert!(
                repaired.cull().iter().all(|&c| c),
                "{urdf}: every mesh becomes closed"
            );
        }
        assert!(
            repaired.cull().iter().filter(|&&c| c).count() * 10 >= repaired.cull().len() * 8,
            "{urdf}: most meshes become closed"
        );
        let raw = RenderScene::from_robot_unrepaired(&robot);
        let poses = robot.forward_kinematics(&q);
        // The bench's view, and two from the other sides, one below the hand.
        for eye in [eye, DVec3::new(-0.6, -0.7, 0.9), DVec3::new(0.5, -0.6, 0.1)] {
            let view = look_at(eye, DVec3::new(0.0, 0.0, 0.5));
            let (a, _) = render(&repaired, &poses, view, &camera);
            let (b, _) = render(&raw, &poses, view, &camera);
            let (silhouette, depth) = differences(&a, &b, 0.002);
            let covered = b.coverage();
            assert!(covered > 20_000, "{urdf}: the robot is in view");
            assert!(
                silhouette * 1000 <= covered && depth * 1000 <= covered,
                "{urdf}, eye {eye}: {silhouette} silhouette and {depth} depth differences in \
                 {covered} pixels"
            );
        }
    }
}

#[test]
fn dropping_hidden_triangles_changes_no_pixel_seen_from_outside() {
    // The triangles no outside camera sees are found by sampling rays, so the test is the
    // picture: random poses and views all round (none cutting into a part), the pruned
    // scene against the full one, pixel by pixel.
    use rand::{Rng, SeedableRng, rngs::SmallRng};
    let Some(dir) = shared_robots() else { return };
    let camera = PinholeCamera::kinect_640x480();
    let mut rng = SmallRng::seed_from_u64(7);
    for (urdf, least) in [
        ("franka_panda/panda.urdf", 10_000),
        ("kuka_iiwa/model.urdf", 50),
    ] {
        let robot = load_urdf(&dir.join(urdf), &[]).unwrap();
        let full = RenderScene::from_robot(&robot);
        let (pruned, dropped) = full.without_hidden(glance::model::DEFAULT_VISIBILITY_DIRECTIONS);
        assert_eq!(pruned.triangle_count() + dropped, full.triangle_count());
        assert!(
            dropped >= least,
            "{urdf}: {dropped} hidden triangles dropped"
        );
        let (mut differing, mut covered) = (0, 0);
        for _ in 0..16 {
            let q: Vec<f64> = robot
                .home()
                .iter()
                .map(|h| h + rng.random_range(-1.0..1.0))
                .collect();
            let poses = robot.forward_kinematics(&q);
            let (az, el) = (
                rng.random_range(0.0..std::f64::consts::TAU),
                rng.random_range(-0.6..1.2f64),
            );
            let r = rng.random_range(1.3..2.0);
            let target = DVec3::new(0.0, 0.0, 0.5);
            let eye = target + r * DVec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
            let view = look_at(eye, target);
            let mut rf = Rasterizer::new(&full);
            let mut a = RenderTarget::new(&camera);
            rf.render(&full, &poses, &view, &camera, &mut a);
            assert_eq!(
                rf.stats.near_clipped, 0,
                "{urdf}, eye {eye}: the camera is outside"
            );
            let (b, _) = render(&pruned, &poses, view, &camera);
            let (silhouette, depth) = differences(&a, &b, 1e-4);
            let link = (0..a.link.len())
                .filter(|&i| a.link[i] != 0 && b.link[i] != 0 && a.link[i] != b.link[i])
                .count();
            differing += silhouette + depth + link;
            covered += a.coverage();
        }
        eprintln!("{urdf}: {dropped} dropped; {differing} of {covered} covered pixels differ");
        assert!(covered > 100_000, "{urdf}: the robot is in view");
        assert!(
            differing * 10_000 <= covered,
            "{urdf}: {differing} of {covered} covered pixels differ"
        );
    }
}

#[test]
fn the_tracking_mesh_stays_within_its_bound() {
    let Some(dir) = shared_robots() else { return };
    let camera = PinholeCamera::kinect_640x480();
    let robot = load_urdf(&dir.join("kuka_iiwa/model.urdf"), &[]).unwrap();
    let full = RenderScene::from_robot(&robot);
    let (light, err) = full.simplified(0.001);
    assert!(err <= 0.001, "error reached {err}");
    assert!(light.triangle_count() * 2 < full.triangle_count());
    let q = [0.3, 0.5, 0.0, -1.0, 0.2, 0.9, 0.0];
    let poses = robot.forward_kinematics(&q);
    let view = look_at(DVec3::new(0.75, -0.35, 0.75), DVec3::new(0.0, 0.0, 0.6));
    let (a, _) = render(&full, &poses, view, &camera);
    let (b, _) = render(&light, &poses, view, &camera);
    // 1 mm at about 1 m is half a pixel: the outline moves by at most a pixel, so only a
    // thin rim of the silhouette may change, and depths agree to a few millimetres.
    let (silhouette, depth) = differences(&a, &b, 0.005);
    let covered = a.coverage();
    assert!(
        silhouette * 50 <= covered && depth * 100 <= covered,
        "{silhouette} silhouette and {depth} depth differences in {covered} pixels"
    );
}
