//! The robot and joint arguments shared by the commands that take a robot description.

use std::path::PathBuf;

use anyhow::bail;
use glance::model::{RobotModel, embedded_robot, load_urdf};

/// `--urdf`, `--package-path`, `--joints`.
#[derive(clap::Args, Debug, Clone)]
pub struct RobotArgs {
    /// Robot description (default: the embedded 7-DoF arm with a three-finger hand); a
    /// one-link URDF is a rigid object.
    #[arg(long)]
    pub urdf: Option<PathBuf>,
    /// Extra folders holding ROS packages, for `package://` mesh paths.
    #[arg(long, value_delimiter = ':')]
    pub package_path: Vec<PathBuf>,
    /// Joint values in joint order, rad or m, comma-separated (default: zero, clamped into
    /// the limits). `glance render --list-joints` prints the order.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub joints: Vec<f64>,
}

impl RobotArgs {
    /// The robot.
    pub fn load(&self) -> anyhow::Result<RobotModel> {
        Ok(match &self.urdf {
            Some(p) => load_urdf(p, &self.package_path)?,
            None => embedded_robot(),
        })
    }

    /// The joint vector for `robot`: `--joints`, or its home; an error names the joints when
    /// the count is wrong.
    pub fn joints_for(&self, robot: &RobotModel) -> anyhow::Result<Vec<f64>> {
        let q = if self.joints.is_empty() {
            robot.home()
        } else {
            self.joints.clone()
        };
        if q.len() != robot.dof() {
            bail!(
                "--joints has {} values, {} has {} joints: {}",
                q.len(),
                robot.name,
                robot.dof(),
                robot.joint_names().join(", ")
            );
        }
        Ok(q)
    }
}
