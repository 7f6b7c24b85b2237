//! The renderer allocates nothing per frame: a counting global allocator watches
//! `Rasterizer::render` over many frames of a moving robot.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

use glam::DVec3;
use glance::model::embedded_robot;
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget, look_at};

struct Counting;
static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
thread_local!(static COUNTING: Cell<bool> = const { Cell::new(false) });

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    for k in 0..50 {
        for (i, v) in q.iter_mut().enumerate() {
            *v = 0.3 * ((k + i) as f64 * 0.2).sin();
        }
        robot.forward_kinematics_into(&q, glam::DAffine3::IDENTITY, &mut poses);
        COUNTING.with(|c| c.set(true));
        raster.render(&scene, &poses, &view, &camera, &mut target);
        target.compute_edges(0.02);
        COUNTING.with(|c| c.set(false));
        covered += target.coverage();
    }
    assert!(covered > 50 * 1000, "the robot was in view");
    assert_eq!(ALLOCATIONS.load(Ordering::SeqCst), 0);
}
