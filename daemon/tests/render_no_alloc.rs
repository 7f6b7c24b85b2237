//! The renderer allocates nothing per frame: a counting global allocator watches
//! `Rasterizer::render` over many frames of a moving robot.

use glam::DVec3;
use glance::model::embedded_robot;
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget, look_at};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn rendering_allocates_nothing_per_frame() {
    let robot = embedded_robot();
    let scene = RenderScene::from_robot(&robot);
    let camera = PinholeCamera::kinect_640x480();
    let mut raster = Rasterizer::new(&scene);
    let mut target = RenderTarget::new(&camera);
    let view = look_at(DVec3::new(1.6, 0.8, 1.0), DVec3::new(0.0, 0.0, 0.6)).unwrap();
    let mut q = robot.home();
    let mut poses = robot.forward_kinematics(&q);
    let mut covered = 0;
    counting_alloc::reset();
    for k in 0..50 {
        for (i, v) in q.iter_mut().enumerate() {
            *v = 0.3 * ((k + i) as f64 * 0.2).sin();
        }
        robot.forward_kinematics_into(&q, glam::DAffine3::IDENTITY, &mut poses);
        counting_alloc::counted(|| {
            raster.render(&scene, &poses, &view, &camera, &mut target);
            target.compute_edges(0.02);
        });
        covered += target.coverage();
    }
    assert!(covered > 50 * 1000, "the robot was in view");
    assert_eq!(counting_alloc::allocations(), 0);
}
