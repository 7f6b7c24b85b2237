//! Triangle meshes and the OBJ / STL readers.

use std::path::Path;

use glam::{Affine3A, Vec3};

use super::ModelError;

/// An indexed triangle mesh, positions in metres (f32: renderer precision).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles as vertex indices, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The mesh with every vertex transformed by `m`.
    pub fn transformed(&self, m: &Affine3A) -> Self {
        Self {
            positions: self
                .positions
                .iter()
                .map(|p| m.transform_point3(*p))
                .collect(),
            triangles: self.triangles.clone(),
        }
    }

    /// The mesh of `triangles` (indices into `positions`) with only the vertices they use,
    /// renumbered in their first-use order (which keeps index locality).
    pub(crate) fn compacted(
        positions: &[Vec3],
        triangles: impl IntoIterator<Item = [u32; 3]>,
    ) -> Self {
        let mut index = vec![u32::MAX; positions.len()];
        let mut out = TriMesh::default();
        for t in triangles {
            out.triangles.push(t.map(|i| {
                let slot = &mut index[i as usize];
                if *slot == u32::MAX {
                    *slot = out.positions.len() as u32;
                    out.positions.push(positions[i as usize]);
                }
                *slot
            }));
        }
        out
    }

    /// Appends `other`.
    pub fn append(&mut self, other: &TriMesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.triangles.extend(
            other
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[1] + base, t[2] + base]),
        );
    }

    /// Axis-aligned bounds (min, max); `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))),
        )
    }

    /// Whether the surface is closed and consistently oriented, facing outwards, after
    /// merging vertices at identical positions: every edge is traversed as often in one
    /// direction as in the other, and the enclosed volume is positive. An edge may have more
    /// than two triangles, as where two parts of a CAD export meet. Such a surface bounds a
    /// solid; seen from outside, its back faces lie behind a front face, so they can be
    /// culled. (A whole mesh inside out is caught; one piece inside out among outward ones is
    /// not told apart from a cavity, which is legitimate.)
    pub fn is_closed_and_oriented(&self) -> bool {
        let (welded, _) = self.welded();
        let edges = directed_edge_uses(&welded.triangles);
        let balanced = edges
            .iter()
            .all(|(&(a, b), &n)| edges.get(&(b, a)) == Some(&n));
        balanced && !edges.is_empty() && self.volume() > 0.0
    }

    /// Surface area, m².
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Enclosed volume of a closed mesh, m³ (divergence theorem).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.positions[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    fn check(self, path: &Path, link: &str) -> Result<Self, ModelError> {
        let n = self.positions.len() as u32;
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(ModelError::BadMesh {
                link: link.into(),
                path: path.into(),
                message: format!("vertex {i} is not finite"),
            });
        }
        if let Some(i) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&v| v >= n))
        {
            return Err(ModelError::BadMesh {
                link: link.into(),
                path: path.into(),
                message: format!("triangle {i} refers to a vertex beyond {n}"),
            });
        }
        Ok(self)
    }
}

/// The mesh formats [`load_mesh`] reads, told apart by the file's extension.
#[derive(Clone, Copy)]
enum MeshFormat {
    Obj,
    Stl,
}

impl MeshFormat {
    fn of(path: &Path, link: &str) -> Result<Self, ModelError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "obj" => Ok(Self::Obj),
            "stl" => Ok(Self::Stl),
            _ => Err(ModelError::UnsupportedMesh {
                link: link.into(),
                path: path.into(),
                extension: ext,
            }),
        }
    }
}

/// Reads an OBJ (any polygons, triangulated) or STL (binary or ASCII) file and scales it.
pub fn load_mesh(path: &Path, scale: Vec3, link: &str) -> Result<TriMesh, ModelError> {
    let format = MeshFormat::of(path, link)?;
    let bytes = std::fs::read(path).map_err(|source| ModelError::Io {
        path: path.into(),
        source,
    })?;
    parse_as(format, &bytes, path, scale, link)
}

/// [`load_mesh`] on the file's content `bytes`: `path` only chooses the format (by its
/// extension) and names the file in errors. OBJ materials (`.mtl`) are not read: only the
/// geometry is used.
pub fn parse_mesh(
    bytes: &[u8],
    path: &Path,
    scale: Vec3,
    link: &str,
) -> Result<TriMesh, ModelError> {
    parse_as(MeshFormat::of(path, link)?, bytes, path, scale, link)
}

fn parse_as(
    format: MeshFormat,
    bytes: &[u8],
    path: &Path,
    scale: Vec3,
    link: &str,
) -> Result<TriMesh, ModelError> {
    let bad = |message: String| ModelError::BadMesh {
        link: link.into(),
        path: path.into(),
        message,
    };
    let mut mesh = match format {
        MeshFormat::Obj => parse_obj(bytes, &bad)?,
        MeshFormat::Stl => parse_stl(bytes, &bad)?,
    };
    if scale != Vec3::ONE {
        for p in &mut mesh.positions {
            *p *= scale;
        }
        // A mirroring scale flips the winding; restore outward orientation.
        if scale.x * scale.y * scale.z < 0.0 {
            for t in &mut mesh.triangles {
                t.swap(1, 2);
            }
        }
    }
    mesh.check(path, link)
}

/// `text` without its texture-coordinate (`vt`) and normal (`vn`) statements: only positions
/// are used, and tobj 4.0.5 overflows computing the offset of a `vt`/`vn` index that is huge
/// or negative beyond the file's count (`f 1//-112`): a panic where overflow checks are on
/// (debug builds), a wrong index where not. Without those statements it never looks at
/// those indices. Lines are kept as empty lines.
fn geometry_only(text: &str) -> String {
    text.split_inclusive('\n')
        .map(|line| match line.split_whitespace().next() {
            Some("vt" | "vn") => "\n",
            _ => line,
        })
        .collect()
}

/// The first face index of `text` that names no vertex, as "line N: …". tobj reports only
/// "face vertex index out of bounds", with no place.
fn check_face_indices(text: &str) -> Result<(), String> {
    let total = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("v"))
        .count() as i64;
    let mut so_far = 0i64;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => so_far += 1,
            Some("f") => {
                for w in words {
                    let Some(Ok(i)) = w.split('/').next().map(str::parse::<i64>) else {
                        return Err(format!("line {}: face vertex {w:?} is not an index", n + 1));
                    };
                    // Positive: 1-based into all vertices; negative: relative to this line.
                    let ok = if i > 0 {
                        i <= total
                    } else {
                        i < 0 && -i <= so_far
                    };
                    if !ok {
                        return Err(format!(
                            "line {}: face index {i} names no vertex ({total} in the file)",
                            n + 1
                        ));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn parse_obj(bytes: &[u8], bad: &dyn Fn(String) -> ModelError) -> Result<TriMesh, ModelError> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| bad(format!("not UTF-8 text (byte {})", e.valid_up_to())))?;
    check_face_indices(text).map_err(bad)?;
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials (.mtl) are not needed for geometry: none is opened.
    let (models, _materials) =
        tobj::load_obj_buf(&mut geometry_only(text).as_bytes(), &options, |_| {
            Ok(Default::default())
        })
        .map_err(|e| bad(e.to_string()))?;
    let mut mesh = TriMesh::default();
    for m in models {
        let base = mesh.positions.len() as u32;
        let p = &m.mesh.positions;
        mesh.positions
            .extend(p.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])));
        mesh.triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|c| [c[0] + base, c[1] + base, c[2] + base]),
        );
    }
    if mesh.triangles.is_empty() {
        return Err(bad("no faces".into()));
    }
    Ok(mesh)
}

/// A binary STL whose length does not match the triangle count in its header, said with
/// the numbers (stl_io says only "failed to fill whole buffer").
fn check_binary_stl_length(bytes: &[u8]) -> Result<(), String> {
    let ascii = bytes.trim_ascii_start().starts_with(b"solid")
        && bytes.iter().take(512).all(|b| b.is_ascii());
    if ascii {
        return Ok(());
    }
    let Some(count) = bytes.get(80..84) else {
        return Err(format!(
            "{} bytes: too short for a binary STL (84-byte header) and not ASCII STL",
            bytes.len()
        ));
    };
    let n = u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as u64;
    let needed = 84 + 50 * n;
    if (bytes.len() as u64) < needed {
        return Err(format!(
            "binary STL truncated: its header says {n} triangles ({needed} bytes), the file \
             has {} bytes ({} whole triangles)",
            bytes.len(),
            (bytes.len() as u64 - 84) / 50
        ));
    }
    Ok(())
}

fn parse_stl(bytes: &[u8], bad: &dyn Fn(String) -> ModelError) -> Result<TriMesh, ModelError> {
    check_binary_stl_length(bytes).map_err(bad)?;
    let stl = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).map_err(|e| bad(e.to_string()))?;
    let positions = stl
        .vertices
        .iter()
        .map(|v| Vec3::new(v[0], v[1], v[2]))
        .collect();
    let triangles = stl
        .faces
        .iter()
        .map(|f| f.vertices.map(|i| i as u32))
        .collect::<Vec<_>>();
    if triangles.is_empty() {
        return Err(bad("no faces".into()));
    }
    Ok(TriMesh {
        positions,
        triangles,
    })
}

/// How often each directed edge (a, b) is traversed by the triangles.
pub(super) fn directed_edge_uses(
    triangles: &[[u32; 3]],
) -> std::collections::HashMap<(u32, u32), u32> {
    let mut uses = std::collections::HashMap::with_capacity(triangles.len() * 3);
    for t in triangles {
        for k in 0..3 {
            *uses.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    uses
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obj(text: &str) -> Result<TriMesh, ModelError> {
        parse_mesh(text.as_bytes(), Path::new("m.obj"), Vec3::ONE, "link")
    }

    #[test]
    fn a_face_index_beyond_the_vertices_names_its_line_and_the_link() {
        let e = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 -4 2\n").unwrap_err();
        let text = e.to_string();
        assert!(
            text.contains("link `link`") && text.contains("m.obj"),
            "{text}"
        );
        assert!(text.contains("line 5: face index -4"), "{text}");
        assert!(
            obj("v 0 0 0\nf 1 0 1\n")
                .unwrap_err()
                .to_string()
                .contains("line 2")
        );
        assert!(
            obj("v 0 0 0\nf a b c\n")
                .unwrap_err()
                .to_string()
                .contains("not an index")
        );
    }

    #[test]
    fn a_truncated_binary_stl_says_how_many_triangles_it_claims_and_holds() {
        let mut b = vec![0u8; 80];
        b.extend_from_slice(&3u32.to_le_bytes());
        b.extend_from_slice(&[0u8; 120]);
        let e = parse_mesh(&b, Path::new("p.stl"), Vec3::ONE, "hand").unwrap_err();
        let text = e.to_string();
        assert!(text.contains("link `hand`: mesh p.stl"), "{text}");
        assert!(
            text.contains("3 triangles (234 bytes)") && text.contains("204 bytes (2 whole"),
            "{text}"
        );
        let short = parse_mesh(b"xyz", Path::new("p.stl"), Vec3::ONE, "hand").unwrap_err();
        assert!(short.to_string().contains("too short"), "{short}");
    }

    /// Found by the `obj` fuzz target (fuzz/corpus/obj/regression-normal-index-overflow): a
    /// relative normal index far before the first normal made tobj overflow.
    #[test]
    fn regression_negative_normal_or_texture_index_is_no_panic() {
        let faces = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n\
                     f 1//-112 2//1 3//1\nf 1/-9/1 2/1/1 3/1/1\nf 1/4611686018427387904/4611686018427387904 2 3\n";
        let mesh = obj(faces).unwrap();
        assert_eq!(mesh.triangle_count(), 3);
        assert_eq!(mesh.bounds(), Some((Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0))));
    }

    #[test]
    fn bad_obj_and_stl_name_the_file() {
        let e = obj("v 0 0 0\nf 1 2 3\n").unwrap_err().to_string();
        assert!(e.contains("m.obj"), "{e}");
        let e = parse_mesh(b"v 0 0 0\xff\n", Path::new("m.obj"), Vec3::ONE, "link")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.obj") && e.contains("byte 7"), "{e}");
        let e = parse_mesh(b"solid x\nfacet", Path::new("m.stl"), Vec3::ONE, "link")
            .unwrap_err()
            .to_string();
        assert!(e.contains("m.stl"), "{e}");
    }
}
