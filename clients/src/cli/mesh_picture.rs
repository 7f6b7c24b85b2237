//! Pictures of an object model like paper A, Fig. 2: the surface coloured by posterior
//! variance (dark green least uncertain, red most), shaded, with the visual points in yellow
//! and the tactile contacts in red, seen from the camera and from the opposite side.

use std::path::Path;

use glam::DVec3;
use glance::touch::export::variance_colour;
use glance::touch::marching::SurfaceMesh;

/// One view: a pinhole camera at `eye` looking at `target`, z up.
struct View {
    eye: DVec3,
    right: DVec3,
    down: DVec3,
    fwd: DVec3,
    focal: f64,
    size: usize,
}

impl View {
    fn new(eye: DVec3, target: DVec3, radius: f64, size: usize) -> Self {
        let fwd = (target - eye).normalize();
        let right = fwd.cross(DVec3::Z).try_normalize().unwrap_or(DVec3::X);
        let down = fwd.cross(right);
        let dist = (target - eye).length();
        // Fit a sphere of `radius` around the target into 90 % of the image.
        let focal = 0.45 * size as f64 * dist / radius.max(1e-6);
        Self {
            eye,
            right,
            down,
            fwd,
            focal,
            size,
        }
    }

    /// Pixel (x, y) and depth of a point, if in front of the camera.
    fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        let d = p - self.eye;
        let z = d.dot(self.fwd);
        (z > 1e-6).then(|| {
            let c = 0.5 * self.size as f64;
            (
                c + self.focal * d.dot(self.right) / z,
                c + self.focal * d.dot(self.down) / z,
                z,
            )
        })
    }
}

/// Draws one view into an RGB buffer of `size`² pixels.
fn draw(
    view: &View,
    mesh: &SurfaceMesh,
    variances: &[f64],
    points: &[(DVec3, [u8; 3])],
) -> Vec<u8> {
    let n = view.size;
    let mut rgb = vec![255u8; n * n * 3];
    let mut zbuf = vec![f64::INFINITY; n * n];
    let max_var = variances.iter().copied().fold(0.0, f64::max);
    let proj: Vec<Option<(f64, f64, f64)>> =
        mesh.vertices.iter().map(|v| view.project(*v)).collect();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| i as usize);
        let (Some(pa), Some(pb), Some(pc)) = (proj[a], proj[b], proj[c]) else {
            continue;
        };
        let (va, vb, vc) = (mesh.vertices[a], mesh.vertices[b], mesh.vertices[c]);
        let normal = (vb - va).cross(vc - va).normalize_or_zero();
        let to_eye = (view.eye - va).normalize_or_zero();
        let light = normal.dot(to_eye);
        if light <= 0.0 {
            continue; // back face
        }
        let shade = 0.35 + 0.65 * light;
        let area = (pb.0 - pa.0) * (pc.1 - pa.1) - (pb.1 - pa.1) * (pc.0 - pa.0);
        if area.abs() < 1e-12 {
            continue;
        }
        let x0 = pa.0.min(pb.0).min(pc.0).floor().max(0.0) as usize;
        let x1 = (pa.0.max(pb.0).max(pc.0).ceil() as usize).min(n - 1);
        let y0 = pa.1.min(pb.1).min(pc.1).floor().max(0.0) as usize;
        let y1 = (pa.1.max(pb.1).max(pc.1).ceil() as usize).min(n - 1);
        let var = |i: usize| variances.get(i).copied().unwrap_or(0.0);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let w0 = ((pb.0 - px) * (pc.1 - py) - (pb.1 - py) * (pc.0 - px)) / area;
                let w1 = ((pc.0 - px) * (pa.1 - py) - (pc.1 - py) * (pa.0 - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                let z = w0 * pa.2 + w1 * pb.2 + w2 * pc.2;
                let k = y * n + x;
                if z >= zbuf[k] {
                    continue;
                }
                zbuf[k] = z;
                let v = w0 * var(a) + w1 * var(b) + w2 * var(c);
                let col = variance_colour(v, max_var);
                for ch in 0..3 {
                    rgb[3 * k + ch] = (col[ch] as f64 * shade) as u8;
                }
            }
        }
    }
    // Points: drawn where they are not hidden behind the surface (1 mm tolerance).
    for (p, col) in points {
        let Some((x, y, z)) = view.project(*p) else {
            continue;
        };
        let (cx, cy) = (x as i64, y as i64);
        for dy in -1..=1 {
            for dx in -1..=1 {
                let (px, py) = (cx + dx, cy + dy);
                if px < 0 || py < 0 || px >= n as i64 || py >= n as i64 {
                    continue;
                }
                let k = py as usize * n + px as usize;
                if z <= zbuf[k] + 0.004 {
                    rgb[3 * k..3 * k + 3].copy_from_slice(col);
                }
            }
        }
    }
    rgb
}

/// Writes a PNG with the model seen from `eye` (the camera) and from the opposite side,
/// side by side.
pub fn write_model_picture(
    path: &Path,
    mesh: &SurfaceMesh,
    variances: &[f64],
    visual: &[DVec3],
    tactile: &[DVec3],
    eye: DVec3,
) -> anyhow::Result<()> {
    let size = 480;
    let centre = mesh.vertices.iter().sum::<DVec3>() / mesh.vertices.len().max(1) as f64;
    let radius = mesh
        .vertices
        .iter()
        .map(|v| v.distance(centre))
        .fold(0.0, f64::max);
    let offset = eye - centre;
    let opposite = centre + DVec3::new(-offset.x, -offset.y, offset.z);
    let mut points: Vec<(DVec3, [u8; 3])> = visual.iter().map(|p| (*p, [230, 200, 0])).collect();
    points.extend(tactile.iter().map(|p| (*p, [200, 0, 0])));
    let front = draw(
        &View::new(eye, centre, radius, size),
        mesh,
        variances,
        &points,
    );
    let back = draw(
        &View::new(opposite, centre, radius, size),
        mesh,
        variances,
        &points,
    );
    let mut both = vec![255u8; 2 * size * size * 3];
    for y in 0..size {
        let row = &mut both[y * 2 * size * 3..(y + 1) * 2 * size * 3];
        row[..size * 3].copy_from_slice(&front[y * size * 3..(y + 1) * size * 3]);
        row[size * 3..].copy_from_slice(&back[y * size * 3..(y + 1) * size * 3]);
    }
    super::camera::write_png(
        path,
        2 * size as u32,
        size as u32,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &both,
    )
}
