//! glance-sim: a simulated robot hand, wrist force/torque sensor and grasped object that stand
//! in for the hardware, so the whole glance system runs on one machine.
//!
//! - [`object`]: a box grasped along its length, with friction that varies smoothly with the
//!   grasp position (so the slip GPs have something to learn);
//! - [`stick_slip`]: stick–slip dynamics under a load along a fixed direction, against an
//!   elliptic limit surface;
//! - [`ft_sensor`]: an ATI Mini45-like noise, bias and quantisation model;
//! - [`actions`]: the training actions of paper B (slide, push on a corner, rotate) and the
//!   held-out test pushes;
//! - [`scenario`]: scripted live scenarios;
//! - [`camera_sim`], [`depth_noise`]: the simulated Kinect (RGB-D at 30 Hz) and the arm's
//!   scripted joint trajectory;
//! - [`publisher`]: the 650 Hz publishing loop of the `glance-sim` process;
//! - [`touch`]: paper A's touch world (objects, Kinect view, tactile hand);
//! - [`grasp`]: paper D's grasp dataset (bottles and mugs, noisy execution, task labels,
//!   Table I features, CSV).

#![warn(missing_docs)]

pub mod actions;
pub mod camera_sim;
pub mod campaign;
pub mod depth_noise;
pub mod ft_sensor;
pub mod grasp;
pub mod object;
pub mod publisher;
pub mod scenario;
pub mod stick_slip;
pub mod touch;
