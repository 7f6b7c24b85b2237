use thiserror::Error;

/// Why a frame could not be used.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum VvsError {
    /// The image does not match the camera.
    #[error("image is {got_w}×{got_h} but the camera is {want_w}×{want_h}")]
    WrongSize {
        /// Image width.
        got_w: u32,
        /// Image height.
        got_h: u32,
        /// Camera width.
        want_w: u32,
        /// Camera height.
        want_h: u32,
    },
    /// Joint vector of the wrong length.
    #[error("{got} joint values for a robot with {want} joints")]
    WrongJointCount {
        /// Values given.
        got: usize,
        /// Joints of the robot.
        want: usize,
    },
}
