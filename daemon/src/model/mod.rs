//! Robot description: URDF (urdf-rs) with its meshes (OBJ, STL, URDF primitives), the
//! kinematic tree, forward kinematics for any joint vector and the geometric Jacobian of any
//! link. Used by the renderer and virtual visual servoing (paper C).

mod embedded;
mod error;
mod kinematics;
mod mesh;
mod primitive;
mod repair;
mod resolve;
mod simplify;
mod urdf;
mod visibility;

pub use embedded::{
    ARM_COLOUR, EMBEDDED_ROBOT_NAME, HAND_COLOUR, embedded_robot, embedded_robot_fine,
    embedded_urdf,
};
pub use error::ModelError;
pub use kinematics::{Joint, JointKind, Link, RobotModel, Visual};
pub use mesh::{TriMesh, load_mesh, parse_mesh};
pub use primitive::{box_mesh, capsule_mesh, cylinder_mesh, sphere_mesh};
pub use repair::RepairReport;
pub use resolve::MeshResolver;
pub use urdf::{Tessellation, load_urdf, parse_urdf, parse_urdf_tessellated};
pub use visibility::DEFAULT_DIRECTIONS as DEFAULT_VISIBILITY_DIRECTIONS;
