//! The kinematic tree, forward kinematics and geometric Jacobians.

use std::path::Path;

use glam::{DAffine3, DQuat, DVec3};

use super::{ModelError, TriMesh};

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// Rotation about the axis within limits, rad.
    Revolute,
    /// Unlimited rotation about the axis.
    Continuous,
    /// Translation along the axis within limits, m.
    Prismatic,
    /// No motion.
    Fixed,
}

/// A joint between two links.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name.
    pub name: String,
    /// Motion type.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Child frame in the parent frame at zero joint value.
    pub origin: DAffine3,
    /// Unit axis in the joint (child) frame.
    pub axis: DVec3,
    /// Lower and upper limit, when limited.
    pub limits: Option<(f64, f64)>,
    /// Index of this joint's value in the joint vector; `None` for a fixed joint.
    pub dof: Option<usize>,
}

/// One visual of a link: a mesh placed in the link frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Visual {
    /// Mesh frame in the link frame.
    pub origin: DAffine3,
    /// Index into [`RobotModel::meshes`].
    pub mesh: usize,
    /// Colour of its URDF material (linear RGB, 0–1), if it names one.
    pub colour: Option<[f32; 3]>,
}

/// A rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name.
    pub name: String,
    /// Visual geometry.
    pub visuals: Vec<Visual>,
    /// The joint whose child this link is; `None` for the root.
    pub parent_joint: Option<usize>,
}

/// A robot: links, joints in a tree, meshes.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Name from the URDF.
    pub name: String,
    /// Links.
    pub links: Vec<Link>,
    /// Joints.
    pub joints: Vec<Joint>,
    /// Meshes referenced by the visuals.
    pub meshes: Vec<TriMesh>,
    /// Index of the root link.
    pub root: usize,
    /// Joints ordered so that each comes after the joint of its parent link.
    order: Vec<usize>,
    /// Movable joints in joint-vector order.
    dof_joints: Vec<usize>,
}

impl RobotModel {
    /// Builds and checks the tree: every link has at most one parent, there is exactly one
    /// root, every link is reachable from it. Movable joints get joint-vector indices in the
    /// order they appear in `joints`.
    pub fn new(
        name: String,
        mut links: Vec<Link>,
        mut joints: Vec<Joint>,
        meshes: Vec<TriMesh>,
        path: &Path,
    ) -> Result<Self, ModelError> {
        let not_tree = |message: String| ModelError::NotATree {
            path: path.into(),
            message,
        };
        for l in &mut links {
            l.parent_joint = None;
        }
        for (j, joint) in joints.iter().enumerate() {
            if let Some(prev) = links[joint.child].parent_joint {
                return Err(not_tree(format!(
                    "link `{}` is the child of both `{}` and `{}`",
                    links[joint.child].name, joints[prev].name, joint.name
                )));
            }
            links[joint.child].parent_joint = Some(j);
        }
        let roots: Vec<usize> = (0..links.len())
            .filter(|&l| links[l].parent_joint.is_none())
            .collect();
        let root = match roots.as_slice() {
            [r] => *r,
            [] => return Err(not_tree("no root link: the joints form a cycle".into())),
            many => {
                let names: Vec<_> = many.iter().map(|&l| links[l].name.as_str()).collect();
                return Err(not_tree(format!(
                    "several root links: {}",
                    names.join(", ")
                )));
            }
        };
        // Breadth-first from the root; links not reached lie on a cycle.
        let mut order = Vec::with_capacity(joints.len());
        let mut reached = vec![false; links.len()];
        reached[root] = true;
        let mut frontier = vec![root];
        while let Some(l) = frontier.pop() {
            for (j, joint) in joints.iter().enumerate() {
                if joint.parent == l && !reached[joint.child] {
                    reached[joint.child] = true;
                    order.push(j);
                    frontier.push(joint.child);
                }
            }
        }
        if let Some(l) = reached.iter().position(|r| !r) {
            return Err(not_tree(format!(
                "link `{}` is on a cycle, not reachable from the root `{}`",
                links[l].name, links[root].name
            )));
        }
        let mut dof_joints = Vec::new();
        for (j, joint) in joints.iter_mut().enumerate() {
            joint.dof = if joint.kind == JointKind::Fixed {
                None
            } else {
                dof_joints.push(j);
                Some(dof_joints.len() - 1)
            };
        }
        Ok(Self {
            name,
            links,
            joints,
            meshes,
            root,
            order,
            dof_joints,
        })
    }

    /// Colour of link `l`: the material colour of its first visual that has one (linear RGB,
    /// 0–1), if any.
    pub fn link_colour(&self, l: usize) -> Option<[f32; 3]> {
        self.links.get(l)?.visuals.iter().find_map(|v| v.colour)
    }

    /// Number of joint values (movable joints).
    pub fn dof(&self) -> usize {
        self.dof_joints.len()
    }

    /// Names of the movable joints, in joint-vector order.
    pub fn joint_names(&self) -> Vec<&str> {
        self.dof_joints
            .iter()
            .map(|&j| self.joints[j].name.as_str())
            .collect()
    }

    /// Movable joints, in joint-vector order.
    pub fn movable_joints(&self) -> impl Iterator<Item = &Joint> {
        self.dof_joints.iter().map(|&j| &self.joints[j])
    }

    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Triangles of all visuals.
    pub fn visual_triangle_count(&self) -> usize {
        self.links
            .iter()
            .flat_map(|l| &l.visuals)
            .map(|v| self.meshes[v.mesh].triangle_count())
            .sum()
    }

    /// A joint vector inside the limits: zero, clamped into each joint's range.
    pub fn home(&self) -> Vec<f64> {
        self.movable_joints()
            .map(|j| j.limits.map_or(0.0, |(lo, hi)| 0.0f64.clamp(lo, hi)))
            .collect()
    }

    /// The joint's motion for value `q`, in the joint frame.
    fn motion(joint: &Joint, q: f64) -> DAffine3 {
        match joint.kind {
            JointKind::Revolute | JointKind::Continuous => {
                DAffine3::from_quat(DQuat::from_axis_angle(joint.axis, q))
            }
            JointKind::Prismatic => DAffine3::from_translation(joint.axis * q),
            JointKind::Fixed => DAffine3::IDENTITY,
        }
    }

    /// Pose of every link in the frame of `base` (the root link's pose), allocation-free.
    #[track_caller]
    pub fn forward_kinematics_into(&self, q: &[f64], base: DAffine3, out: &mut [DAffine3]) {
        assert_eq!(q.len(), self.dof(), "joint vector length");
        assert_eq!(out.len(), self.links.len(), "one pose per link");
        out[self.root] = base;
        for &j in &self.order {
            let joint = &self.joints[j];
            let v = joint.dof.map_or(0.0, |d| q[d]);
            out[joint.child] = out[joint.parent] * joint.origin * Self::motion(joint, v);
        }
    }

    /// Pose of every link for joint vector `q`, the root at the identity.
    pub fn forward_kinematics(&self, q: &[f64]) -> Vec<DAffine3> {
        let mut out = vec![DAffine3::IDENTITY; self.links.len()];
        self.forward_kinematics_into(q, DAffine3::IDENTITY, &mut out);
        out
    }

    /// Geometric Jacobian of `link`'s origin in the root frame: one column `[v; ω]` per joint
    /// value (zero for joints not between the root and the link).
    pub fn jacobian(&self, q: &[f64], link: usize) -> Vec<[f64; 6]> {
        let poses = self.forward_kinematics(q);
        let p = poses[link].translation;
        let mut cols = vec![[0.0; 6]; self.dof()];
        let mut l = link;
        while let Some(j) = self.links[l].parent_joint {
            let joint = &self.joints[j];
            if let Some(d) = joint.dof {
                // The joint frame is the child frame before the joint's own motion.
                let frame = poses[joint.parent] * joint.origin;
                let z = frame.matrix3 * joint.axis;
                let c = match joint.kind {
                    JointKind::Prismatic => [z.x, z.y, z.z, 0.0, 0.0, 0.0],
                    _ => {
                        let v = z.cross(p - frame.translation);
                        [v.x, v.y, v.z, z.x, z.y, z.z]
                    }
                };
                cols[d] = c;
            }
            l = joint.parent;
        }
        cols
    }
}
