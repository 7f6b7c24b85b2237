//! URDF → [`RobotModel`] through urdf-rs.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::{DAffine3, DQuat, DVec3, EulerRot, Vec3};

use super::primitive::{box_mesh, capsule_mesh, cylinder_mesh, sphere_mesh};
use super::{
    Joint, JointKind, Link, MeshResolver, ModelError, RobotModel, TriMesh, Visual, load_mesh,
};

/// How finely URDF primitives are tessellated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tessellation {
    /// Sides of a cylinder.
    pub cylinder_segments: u32,
    /// Latitude rings of a sphere (capsule caps use half).
    pub sphere_rings: u32,
}

impl Tessellation {
    /// The estimator's model: enough for sub-pixel silhouettes at tracking distances.
    pub const MODEL: Self = Self {
        cylinder_segments: 32,
        sphere_rings: 12,
    };
    /// The simulator's own, finer meshes, so simulation and estimation do not share geometry.
    pub const FINE: Self = Self {
        cylinder_segments: 96,
        sphere_rings: 36,
    };
}

/// URDF `<origin xyz rpy>`: fixed-axis roll, pitch, yaw, i.e. `R = Rz(yaw) Ry(pitch) Rx(roll)`.
fn pose(p: &urdf_rs::Pose) -> DAffine3 {
    let [r, pi, y] = *p.rpy;
    let q = DQuat::from_euler(EulerRot::ZYX, y, pi, r);
    DAffine3::from_rotation_translation(q, DVec3::from_array(*p.xyz))
}

/// Reads a URDF file; mesh paths resolve against its folder, `GLANCE_PACKAGE_PATH`,
/// `ROS_PACKAGE_PATH` and `extra_search_path`.
pub fn load_urdf(path: &Path, extra_search_path: &[PathBuf]) -> Result<RobotModel, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.into(),
        source,
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut resolver = MeshResolver::for_urdf(dir);
    resolver.search_path.extend_from_slice(extra_search_path);
    parse_urdf(&text, path, &resolver)
}

/// Parses URDF text; `path` names the file in errors.
pub fn parse_urdf(
    text: &str,
    path: &Path,
    resolver: &MeshResolver,
) -> Result<RobotModel, ModelError> {
    parse_urdf_tessellated(text, path, resolver, Tessellation::MODEL)
}

/// [`parse_urdf`] with a chosen tessellation of the primitives.
pub fn parse_urdf_tessellated(
    text: &str,
    path: &Path,
    resolver: &MeshResolver,
    tess: Tessellation,
) -> Result<RobotModel, ModelError> {
    // RustyXML (under urdf-rs) panics writing the document back out once the reserved
    // prefix `xmlns` is declared, which XML namespaces forbid anyway.
    if let Some(at) = text.find("xmlns:xmlns") {
        return Err(ModelError::Urdf {
            path: path.into(),
            message: format!(
                "line {}: the reserved prefix `xmlns` cannot be declared",
                text[..at].matches('\n').count() + 1
            ),
        });
    }
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf {
        path: path.into(),
        message: e.to_string(),
    })?;
    let link_index: HashMap<&str, usize> = robot
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    let mut meshes: Vec<TriMesh> = Vec::new();
    let mut by_file: HashMap<(PathBuf, [u32; 3]), usize> = HashMap::new();
    let mut links = Vec::with_capacity(robot.links.len());
    // A visual's material may only name one of the robot's top-level materials.
    let rgb = |m: &urdf_rs::Material| {
        m.color
            .as_ref()
            .map(|c| [c.rgba[0] as f32, c.rgba[1] as f32, c.rgba[2] as f32])
    };
    // Named materials: the top-level ones, and (as urdfdom does) those a visual defines,
    // which later visuals may name.
    let named: HashMap<&str, [f32; 3]> = robot
        .materials
        .iter()
        .chain(
            robot
                .links
                .iter()
                .flat_map(|l| l.visual.iter().filter_map(|v| v.material.as_ref())),
        )
        .filter(|m| !m.name.is_empty())
        .filter_map(|m| Some((m.name.as_str(), rgb(m)?)))
        .collect();
    for l in &robot.links {
        let mut visuals = Vec::new();
        for v in &l.visual {
            let colour = v.material.as_ref().and_then(|m| {
                rgb(m)
                    .or_else(|| named.get(m.name.as_str()).copied())
                    .filter(|c| c.iter().all(|x| x.is_finite()))
                    .map(|c| c.map(|x| x.clamp(0.0, 1.0)))
            });
            let bad = |message: String| ModelError::BadGeometry {
                link: l.name.clone(),
                message,
            };
            let positive = |name: &str, x: f64| {
                if x.is_finite() && x > 0.0 {
                    Ok(x as f32)
                } else {
                    Err(bad(format!("{name} = {x} must be positive")))
                }
            };
            let mesh = match &v.geometry {
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    let scale = scale.as_ref().map_or(Vec3::ONE, |s| {
                        Vec3::new(s[0] as f32, s[1] as f32, s[2] as f32)
                    });
                    if !scale.is_finite() || scale.x * scale.y * scale.z == 0.0 {
                        return Err(bad(format!(
                            "mesh scale {scale} must be finite and non-zero"
                        )));
                    }
                    let file = resolver.resolve(filename, &l.name)?;
                    let key = (file.clone(), scale.to_array().map(f32::to_bits));
                    if let Some(&i) = by_file.get(&key) {
                        visuals.push(Visual {
                            origin: pose(&v.origin),
                            mesh: i,
                            colour,
                        });
                        continue;
                    }
                    let m = load_mesh(&file, scale, &l.name)?;
                    by_file.insert(key, meshes.len());
                    m
                }
                urdf_rs::Geometry::Box { size } => box_mesh(Vec3::new(
                    positive("box size x", size[0])?,
                    positive("box size y", size[1])?,
                    positive("box size z", size[2])?,
                )),
                urdf_rs::Geometry::Cylinder { radius, length } => cylinder_mesh(
                    positive("cylinder radius", *radius)?,
                    positive("cylinder length", *length)?,
                    tess.cylinder_segments,
                ),
                urdf_rs::Geometry::Capsule { radius, length } => capsule_mesh(
                    positive("capsule radius", *radius)?,
                    positive("capsule length", *length)?,
                    tess.sphere_rings / 2,
                ),
                urdf_rs::Geometry::Sphere { radius } => {
                    sphere_mesh(positive("sphere radius", *radius)?, tess.sphere_rings)
                }
            };
            meshes.push(mesh);
            visuals.push(Visual {
                origin: pose(&v.origin),
                mesh: meshes.len() - 1,
                colour,
            });
        }
        links.push(Link {
            name: l.name.clone(),
            visuals,
            parent_joint: None,
        });
    }
    let mut joints = Vec::with_capacity(robot.joints.len());
    for j in &robot.joints {
        let find = |name: &str| {
            link_index
                .get(name)
                .copied()
                .ok_or_else(|| ModelError::UnknownLink {
                    path: path.into(),
                    joint: j.name.clone(),
                    link: name.into(),
                })
        };
        let kind = match j.joint_type {
            urdf_rs::JointType::Revolute => JointKind::Revolute,
            urdf_rs::JointType::Continuous => JointKind::Continuous,
            urdf_rs::JointType::Prismatic => JointKind::Prismatic,
            urdf_rs::JointType::Fixed => JointKind::Fixed,
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    path: path.into(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                });
            }
        };
        let axis = DVec3::from_array(*j.axis.xyz);
        if kind != JointKind::Fixed && !(axis.is_finite() && axis.length() > 1e-9) {
            return Err(ModelError::BadJoint {
                path: path.into(),
                joint: j.name.clone(),
                message: format!("axis {axis} must be non-zero"),
            });
        }
        let origin = pose(&j.origin);
        if !origin.is_finite() {
            return Err(ModelError::BadJoint {
                path: path.into(),
                joint: j.name.clone(),
                message: "origin is not finite".into(),
            });
        }
        let limits = match kind {
            JointKind::Revolute | JointKind::Prismatic => {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                // Infinite limits mean "unlimited"; NaN means nothing (and would make every
                // clamp into the range panic).
                if lo.is_nan() || hi.is_nan() || lo > hi {
                    return Err(ModelError::BadJoint {
                        path: path.into(),
                        joint: j.name.clone(),
                        message: format!("lower limit {lo} above upper limit {hi}"),
                    });
                }
                Some((lo, hi))
            }
            _ => None,
        };
        joints.push(Joint {
            name: j.name.clone(),
            kind,
            parent: find(&j.parent.link)?,
            child: find(&j.child.link)?,
            origin,
            axis: if kind == JointKind::Fixed {
                DVec3::Z
            } else {
                axis.normalize()
            },
            limits,
            dof: None,
        });
    }
    RobotModel::new(robot.name.clone(), links, joints, meshes, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(limit: &str) -> Result<RobotModel, ModelError> {
        let text = format!(
            r#"<robot name="r"><link name="a"/><link name="b"/>
               <joint name="j" type="prismatic"><parent link="a"/><child link="b"/>
               <axis xyz="1 0 0"/><limit {limit} effort="1" velocity="1"/></joint></robot>"#
        );
        parse_urdf(
            &text,
            Path::new("r.urdf"),
            &MeshResolver::for_urdf(Path::new(".")),
        )
    }

    /// Reproduced with the `urdf` fuzz target (fuzz/corpus/urdf/regression-nan-limit.urdf): a NaN
    /// limit was accepted, and `RobotModel::home` then panicked clamping into it.
    #[test]
    fn regression_nan_or_reversed_limits_are_errors_naming_the_joint() {
        for limit in [
            r#"lower="nan" upper="1""#,
            r#"lower="0" upper="NaN""#,
            r#"lower="inf" upper="-inf""#,
            r#"lower="2" upper="1""#,
        ] {
            let e = robot(limit).unwrap_err().to_string();
            assert!(
                e.starts_with("r.urdf: joint `j`: lower limit"),
                "{limit}: {e}"
            );
        }
        let m = robot(r#"lower="-inf" upper="inf""#).unwrap();
        assert_eq!(m.home(), vec![0.0]);
        let m = robot(r#"lower="0.5" upper="1""#).unwrap();
        assert_eq!(m.home(), vec![0.5]);
    }

    /// Found by the `urdf` fuzz target (fuzz/corpus/urdf/regression-xmlns-prefix): RustyXML
    /// panicked ("No namespace prefix bound") on a declaration of the `xmlns` prefix.
    #[test]
    fn regression_declaring_the_xmlns_prefix_is_an_error_naming_the_line() {
        let text = "<robot name=\"r\"\n  xmlns:xmlns=\"u\"><link name=\"a\"/></robot>";
        let e = parse_urdf(
            text,
            Path::new("r.urdf"),
            &MeshResolver::for_urdf(Path::new(".")),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("r.urdf") && e.contains("line 2"), "{e}");
    }
}
