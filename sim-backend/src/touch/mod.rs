//! The touch-planning world of paper A: the ten objects (and any mesh) on a table, the
//! one-sided Kinect view of them, and the three-finger tactile hand that touches them.

pub mod objects;
pub mod touch_sim;
pub mod world;
