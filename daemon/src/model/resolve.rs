//! Mesh paths as real URDFs write them: `package://pkg/rest`, `file:///abs`, absolute and
//! relative paths.

use std::path::{Path, PathBuf};

use super::ModelError;

/// Resolves mesh URIs against the URDF's folder and a search path.
#[derive(Debug, Clone, Default)]
pub struct MeshResolver {
    /// Folder of the URDF file.
    pub urdf_dir: PathBuf,
    /// Extra folders that contain ROS packages (like `ROS_PACKAGE_PATH`).
    pub search_path: Vec<PathBuf>,
}

impl MeshResolver {
    /// A resolver for a URDF in `urdf_dir`, with the folders of `GLANCE_PACKAGE_PATH` and
    /// `ROS_PACKAGE_PATH` (colon-separated) on the search path.
    pub fn for_urdf(urdf_dir: &Path) -> Self {
        let mut search_path = Vec::new();
        for var in ["GLANCE_PACKAGE_PATH", "ROS_PACKAGE_PATH"] {
            if let Ok(v) = std::env::var(var) {
                search_path.extend(v.split(':').filter(|s| !s.is_empty()).map(PathBuf::from));
            }
        }
        Self {
            urdf_dir: urdf_dir.into(),
            search_path,
        }
    }

    /// Candidate files for `uri`, in the order they are tried.
    pub fn candidates(&self, uri: &str) -> Vec<PathBuf> {
        if let Some(rest) = uri.strip_prefix("package://") {
            let (pkg, sub) = rest.split_once('/').unwrap_or((rest, ""));
            let mut c = Vec::new();
            // The package folder is the URDF's folder or one of its ancestors named `pkg`
            // (pkg/urdf/robot.urdf with pkg/meshes/…).
            for dir in self.urdf_dir.ancestors() {
                if dir.file_name().is_some_and(|n| n == pkg) {
                    c.push(dir.join(sub));
                }
            }
            for dir in &self.search_path {
                c.push(dir.join(pkg).join(sub));
            }
            // Exported URDFs often use `package://meshes/…` relative to their own folder.
            c.push(self.urdf_dir.join(pkg).join(sub));
            c.push(self.urdf_dir.join(sub));
            c
        } else if let Some(abs) = uri.strip_prefix("file://") {
            vec![PathBuf::from(abs)]
        } else {
            let p = Path::new(uri);
            if p.is_absolute() {
                vec![p.into()]
            } else {
                vec![self.urdf_dir.join(p)]
            }
        }
    }

    /// The first candidate that exists.
    pub fn resolve(&self, uri: &str, link: &str) -> Result<PathBuf, ModelError> {
        let c = self.candidates(uri);
        c.iter()
            .find(|p| p.is_file())
            .cloned()
            .ok_or_else(|| ModelError::MeshNotFound {
                link: link.into(),
                uri: uri.into(),
                tried: c
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }
}
