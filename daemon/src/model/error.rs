use std::path::PathBuf;

/// Errors loading a robot description or its meshes.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// A file cannot be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The URDF is not valid XML or does not follow the URDF schema.
    #[error("{path}: not a valid URDF: {message}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// What the parser reported.
        message: String,
    },
    /// A joint has a type glance cannot move (floating, planar, …).
    #[error(
        "{path}: joint `{joint}`: unsupported joint type {kind} (supported: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A joint names a link that does not exist.
    #[error("{path}: joint `{joint}` names unknown link `{link}`")]
    UnknownLink {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: String,
        /// The missing link.
        link: String,
    },
    /// The links do not form a tree (a link with two parents, a cycle, or no root).
    #[error("{path}: the kinematic structure is not a tree: {message}")]
    NotATree {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A joint axis is zero or not finite, or an origin is not finite.
    #[error("{path}: joint `{joint}`: {message}")]
    BadJoint {
        /// The file.
        path: PathBuf,
        /// The joint.
        joint: String,
        /// What is wrong.
        message: String,
    },
    /// A mesh file cannot be found.
    #[error("link `{link}`: mesh {uri:?} not found (looked in: {tried})")]
    MeshNotFound {
        /// The link.
        link: String,
        /// The path as written in the URDF.
        uri: String,
        /// Where glance looked.
        tried: String,
    },
    /// A mesh format glance does not read.
    #[error(
        "link `{link}`: mesh {path}: unsupported format {extension:?} (supported: .obj, .stl; convert DAE with e.g. `assimp export`)"
    )]
    UnsupportedMesh {
        /// The link.
        link: String,
        /// The file.
        path: PathBuf,
        /// Its extension.
        extension: String,
    },
    /// A mesh file is malformed.
    #[error("link `{link}`: mesh {path}: {message}")]
    BadMesh {
        /// The link whose visual it is.
        link: String,
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A primitive has a non-positive or non-finite size.
    #[error("link `{link}`: {message}")]
    BadGeometry {
        /// The link.
        link: String,
        /// What is wrong.
        message: String,
    },
}
