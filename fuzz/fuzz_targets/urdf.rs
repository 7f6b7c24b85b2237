//! URDF text: `parse_urdf` on arbitrary UTF-8 returns a robot model or an error, never panics.
//! Mesh URIs resolve against a scratch folder that holds `meshes/cube.obj` and
//! `meshes/tetrahedron.stl`, so that found, missing and unsupported meshes are all reached. A
//! model that parses must give finite link poses at its home configuration.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use glance::model::{MeshResolver, parse_urdf};
use glance_fuzz::{CUBE_OBJ, TETRAHEDRON_STL, scratch_dir};
use libfuzzer_sys::fuzz_target;

fn resolver() -> &'static MeshResolver {
    static RESOLVER: OnceLock<MeshResolver> = OnceLock::new();
    RESOLVER.get_or_init(|| {
        let dir = scratch_dir().join("urdf");
        let meshes = dir.join("meshes");
        std::fs::create_dir_all(&meshes).expect("creating the mesh folder");
        std::fs::write(meshes.join("cube.obj"), CUBE_OBJ).expect("writing cube.obj");
        std::fs::write(meshes.join("tetrahedron.stl"), TETRAHEDRON_STL)
            .expect("writing tetrahedron.stl");
        MeshResolver {
            urdf_dir: dir,
            search_path: Vec::new(),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = parse_urdf(text, Path::new("fuzz.urdf"), resolver()) else {
        return;
    };
    let q = model.home();
    assert_eq!(q.len(), model.dof());
    for (link, pose) in model.forward_kinematics(&q).iter().enumerate() {
        assert!(pose.is_finite(), "link {link} pose {pose:?} at home {q:?}");
    }
});
