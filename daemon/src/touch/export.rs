//! Writing a model: the surface mesh as PLY (with the posterior variance per vertex, and a
//! colour from dark green, least uncertain, to red, most — paper A, Fig. 2) or OBJ, and
//! point sets as CSV.

use std::io::Write;
use std::path::Path;

use glam::DVec3;

use super::marching::SurfaceMesh;

/// Colour of a variance `v` on a scale up to `max`: dark green → yellow → red.
pub fn variance_colour(v: f64, max: f64) -> [u8; 3] {
    let t = if max > 0.0 {
        (v / max).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let lerp = |a: f64, b: f64, s: f64| (a + (b - a) * s).round() as u8;
    if t < 0.5 {
        let s = t * 2.0;
        [
            lerp(0.0, 230.0, s),
            lerp(100.0, 210.0, s),
            lerp(0.0, 0.0, s),
        ]
    } else {
        let s = (t - 0.5) * 2.0;
        [
            lerp(230.0, 220.0, s),
            lerp(210.0, 20.0, s),
            lerp(0.0, 20.0, s),
        ]
    }
}

/// Writes `mesh` as ASCII PLY with per-vertex `variance` and colour (scaled to the largest
/// variance). `variances` may be empty (no variance, grey).
pub fn write_ply(path: &Path, mesh: &SurfaceMesh, variances: &[f64]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    let with_var = variances.len() == mesh.vertices.len();
    let max = variances.iter().copied().fold(0.0, f64::max);
    writeln!(
        w,
        "ply\nformat ascii 1.0\ncomment glance touch model (paper A), metres"
    )?;
    writeln!(w, "element vertex {}", mesh.vertices.len())?;
    writeln!(w, "property float x\nproperty float y\nproperty float z")?;
    if with_var {
        writeln!(w, "property float variance")?;
    }
    writeln!(
        w,
        "property uchar red\nproperty uchar green\nproperty uchar blue"
    )?;
    writeln!(w, "element face {}", mesh.triangles.len())?;
    writeln!(w, "property list uchar int vertex_indices\nend_header")?;
    for (i, v) in mesh.vertices.iter().enumerate() {
        write!(w, "{} {} {}", v.x as f32, v.y as f32, v.z as f32)?;
        let c = if with_var {
            write!(w, " {}", variances[i] as f32)?;
            variance_colour(variances[i], max)
        } else {
            [180, 180, 180]
        };
        writeln!(w, " {} {} {}", c[0], c[1], c[2])?;
    }
    for t in &mesh.triangles {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    w.flush()
}

/// Writes `mesh` as Wavefront OBJ.
pub fn write_obj(path: &Path, mesh: &SurfaceMesh) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "# glance touch model (paper A), metres")?;
    for v in &mesh.vertices {
        writeln!(w, "v {} {} {}", v.x as f32, v.y as f32, v.z as f32)?;
    }
    for t in &mesh.triangles {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    w.flush()
}

/// Writes points as CSV `x,y,z` (m) with a header.
pub fn write_points_csv(path: &Path, points: &[DVec3]) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(w, "x,y,z")?;
    for p in points {
        writeln!(w, "{},{},{}", p.x, p.y, p.z)?;
    }
    w.flush()
}

/// Reads a PLY written by [`write_ply`]: the mesh and the per-vertex variances (empty if
/// the file has none). Errors name the line.
pub fn read_ply(path: &Path) -> Result<(SurfaceMesh, Vec<f64>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let bad = |line: usize, what: &str| format!("{}:{}: {what}", path.display(), line + 1);
    let mut lines = text.lines().enumerate();
    let (mut nv, mut nf, mut has_var) = (0usize, 0usize, false);
    for (i, l) in lines.by_ref() {
        let words: Vec<&str> = l.split_whitespace().collect();
        match words.as_slice() {
            ["element", "vertex", n] => nv = n.parse().map_err(|_| bad(i, "bad vertex count"))?,
            ["element", "face", n] => nf = n.parse().map_err(|_| bad(i, "bad face count"))?,
            ["property", "float", "variance"] => has_var = true,
            ["end_header"] => break,
            _ => {}
        }
    }
    let mut mesh = SurfaceMesh::default();
    let mut var = Vec::new();
    for _ in 0..nv {
        let (i, l) = lines
            .next()
            .ok_or_else(|| bad(0, "file ends inside the vertices"))?;
        let v: Vec<f64> = l
            .split_whitespace()
            .map(|x| x.parse::<f64>().map_err(|_| bad(i, "not a number")))
            .collect::<Result<_, _>>()?;
        if v.len() < 3 + usize::from(has_var) {
            return Err(bad(i, "vertex has too few values"));
        }
        mesh.vertices.push(DVec3::new(v[0], v[1], v[2]));
        if has_var {
            var.push(v[3]);
        }
    }
    for _ in 0..nf {
        let (i, l) = lines
            .next()
            .ok_or_else(|| bad(0, "file ends inside the faces"))?;
        let f: Vec<u32> = l
            .split_whitespace()
            .map(|x| x.parse::<u32>().map_err(|_| bad(i, "not an index")))
            .collect::<Result<_, _>>()?;
        if f.len() != 4 || f[0] != 3 || f[1..].iter().any(|&k| k as usize >= nv) {
            return Err(bad(i, "face is not a triangle of existing vertices"));
        }
        mesh.triangles.push([f[1], f[2], f[3]]);
    }
    Ok((mesh, var))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ply_round_trips_and_bad_files_name_the_line() {
        let mesh = SurfaceMesh {
            vertices: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.ply");
        write_ply(&p, &mesh, &[0.0, 1.0, 2.0, 3.0]).unwrap();
        let (back, var) = read_ply(&p).unwrap();
        assert_eq!(back.triangles, mesh.triangles);
        assert_eq!(back.vertices, mesh.vertices);
        assert_eq!(var, vec![0.0, 1.0, 2.0, 3.0]);
        let text = std::fs::read_to_string(&p)
            .unwrap()
            .replace("3 1 2 3", "3 1 2 9");
        std::fs::write(&p, text).unwrap();
        let e = read_ply(&p).unwrap_err();
        assert!(e.contains("m.ply:") && e.contains("face"), "{e}");
        assert_eq!(variance_colour(0.0, 1.0), [0, 100, 0]);
        assert_eq!(variance_colour(1.0, 1.0), [220, 20, 20]);
    }
}
