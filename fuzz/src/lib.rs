//! Helpers shared by the fuzz targets in `fuzz_targets/`.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// A folder of this process under the system's temporary folder (`TMPDIR`), created once.
/// `.ci/fuzz` points `TMPDIR` at a folder it removes afterwards.
pub fn scratch_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("glance-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("creating the fuzz scratch folder");
        dir
    })
}

/// Writes `bytes` to `name` in [`scratch_dir`] (the same file on every call, so that the
/// readers that only take a path can be fuzzed quickly) and returns its path.
pub fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join(name);
    std::fs::write(&path, bytes).expect("writing the fuzz input to a scratch file");
    path
}

/// A unit cube as OBJ text (quads, triangulated by the reader).
pub const CUBE_OBJ: &str = "\
v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

/// A tetrahedron as ASCII STL.
pub const TETRAHEDRON_STL: &str = "\
solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 1 0
vertex 1 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 0 1
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 1
vertex 0 1 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 1 0 0
vertex 0 1 0
vertex 0 0 1
endloop
endfacet
endsolid t
";

/// The first byte of `data` (to choose among several parsers) and the rest.
pub fn split_selector(data: &[u8]) -> Option<(u8, &[u8])> {
    data.split_first().map(|(&b, rest)| (b, rest))
}

/// The `obj` and `stl` targets: the first byte chooses a scale (one, uniform, non-uniform,
/// mirroring, huge, zero), the rest is the file.
pub fn mesh_case(data: &[u8], name: &str) {
    use glam::Vec3;
    let Some((selector, bytes)) = split_selector(data) else {
        return;
    };
    let scale = match selector % 6 {
        0 => Vec3::ONE,
        1 => Vec3::splat(0.001),
        2 => Vec3::new(2.0, 0.5, 1.0),
        3 => Vec3::new(-1.0, 1.0, 1.0),
        4 => Vec3::splat(1e30),
        _ => Vec3::ZERO,
    };
    let Ok(mesh) = glance::model::parse_mesh(bytes, Path::new(name), scale, "fuzz") else {
        return;
    };
    assert!(mesh.triangle_count() > 0);
    assert!(mesh.positions.iter().all(|p| p.is_finite()));
    let n = mesh.positions.len();
    assert!(mesh.triangles.iter().flatten().all(|&i| (i as usize) < n));
    // What the renderer does next with a loaded mesh (glance::render::scene) must not panic
    // either: weld and cap holes, then simplify (as `RenderScene` and the pose loop do).
    let _ = mesh.bounds();
    let (repaired, _) = mesh.repaired(0.5); // glance::render::scene::MAX_CAP_AREA
    let _ = repaired.simplified(1e-3);
}
