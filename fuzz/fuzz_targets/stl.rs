//! STL meshes, binary and ASCII: `glance::model::parse_mesh` (what `load_mesh` does with an
//! `.stl` file's bytes) on arbitrary bytes and a scale taken from the input returns a mesh or
//! an error, never panics; a mesh it returns has finite vertices, triangles that index them,
//! and at least one triangle.
#![no_main]

use glance_fuzz::mesh_case;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| mesh_case(data, "fuzz.stl"));
