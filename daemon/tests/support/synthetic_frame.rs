//! A synthetic RGB-D frame of a robot for the VVS tests: rendered at a known pose and shaded
//! by the surface normal.

use glam::DAffine3;
use glance::model::RobotModel;
use glance::render::{PinholeCamera, Rasterizer, RenderScene, RenderTarget};

/// A shaded RGB image and a depth image (mm) of `robot` at `q` seen from `camera_from_base`.
pub fn synthetic_frame(
    robot: &RobotModel,
    q: &[f64],
    camera_from_base: DAffine3,
    camera: &PinholeCamera,
) -> (Vec<u8>, Vec<u16>) {
    let scene = RenderScene::from_robot(robot);
    let mut t = RenderTarget::new(camera);
    Rasterizer::new(&scene).render(
        &scene,
        &robot.forward_kinematics(q),
        &camera_from_base,
        camera,
        &mut t,
    );
    let (w, h) = (camera.width, camera.height);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    let mut depth = vec![0u16; (w * h) as usize];
    for v in 0..h {
        for u in 0..w {
            let i = (v * w + u) as usize;
            let g = match t.depth(u, v) {
                None => 70.0 + 20.0 * v as f32 / h as f32,
                Some(z) => {
                    depth[i] = (z * 1000.0).round() as u16;
                    // Shade by the surface normal from the depth gradient.
                    let p =
                        |uu: u32, vv: u32| t.depth(uu, vv).map(|d| camera.back_project(uu, vv, d));
                    let n = match (
                        p(u.saturating_sub(1), v),
                        p((u + 1).min(w - 1), v),
                        p(u, v.saturating_sub(1)),
                        p(u, (v + 1).min(h - 1)),
                    ) {
                        (Some(l), Some(r), Some(a), Some(b)) => {
                            (r - l).cross(b - a).normalize_or_zero()
                        }
                        _ => glam::Vec3::ZERO,
                    };
                    let c = camera.back_project(u, v, z).normalize();
                    140.0 + 100.0 * n.dot(-c).abs()
                }
            };
            rgb[3 * i..3 * i + 3].fill(g.clamp(0.0, 255.0) as u8);
        }
    }
    (rgb, depth)
}
