//! Shading of a rendering: what the simulated camera draws and what the keypoint database's
//! renders of the model look like, from one formula so the two agree.

use glam::Vec3;

use super::{PinholeCamera, RenderTarget};

/// Lambert shading (0.3 ambient + 0.7 diffuse) of pixel (u, v) of `target`, with the light at
/// the camera, from the surface normal estimated from the depth of the neighbouring pixels
/// on the same surface; 0.75 where no normal can be estimated (no depth, an isolated pixel).
pub fn lambert_shade(target: &RenderTarget, camera: &PinholeCamera, u: u32, v: u32) -> f32 {
    let (w, h) = (camera.width, camera.height);
    let link = target.link_at(u, v);
    let p = |uu: u32, vv: u32| target.depth(uu, vv).map(|z| camera.back_project(uu, vv, z));
    let Some(c) = p(u, v) else {
        return 0.75;
    };
    // A neighbour on the same surface (same part, no depth step): the outline's pixels take
    // one-sided differences instead of a flat fallback, which drew a bright one-pixel halo
    // round the robot that real shading does not have.
    let near = |uu: u32, vv: u32| {
        p(uu, vv).filter(|x| target.link_at(uu, vv) == link && (x.z - c.z).abs() < 0.02)
    };
    let tangent = |a: Option<Vec3>, b: Option<Vec3>| match (a, b) {
        (Some(a), Some(b)) => Some(b - a),
        (Some(a), None) => Some(c - a),
        (None, Some(b)) => Some(b - c),
        (None, None) => None,
    };
    let tu = tangent(
        (u > 0).then(|| near(u - 1, v)).flatten(),
        (u + 1 < w).then(|| near(u + 1, v)).flatten(),
    );
    let tv = tangent(
        (v > 0).then(|| near(u, v - 1)).flatten(),
        (v + 1 < h).then(|| near(u, v + 1)).flatten(),
    );
    let (Some(tu), Some(tv)) = (tu, tv) else {
        return 0.75;
    };
    let n = tu.cross(tv);
    if n.length_squared() < 1e-12 {
        return 0.75;
    }
    let cos = n.normalize().dot(-c.normalize()).abs();
    0.3 + 0.7 * cos
}
