use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

use crate::{Header, Pose};

/// Largest image width a [`RgbdFrame`] carries.
pub const MAX_IMAGE_WIDTH: usize = 640;
/// Largest image height a [`RgbdFrame`] carries.
pub const MAX_IMAGE_HEIGHT: usize = 480;
/// Joints a [`JointState`] carries at most.
pub const MAX_JOINTS: usize = 16;

/// Pinhole intrinsics of a camera, px.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, PlacementDefault)]
#[type_name("glance::CameraIntrinsics")]
pub struct CameraIntrinsics {
    /// Focal length x.
    pub fx: f64,
    /// Focal length y.
    pub fy: f64,
    /// Principal point x.
    pub cx: f64,
    /// Principal point y.
    pub cy: f64,
    /// Image width (≤ [`MAX_IMAGE_WIDTH`]).
    pub width: u32,
    /// Image height (≤ [`MAX_IMAGE_HEIGHT`]).
    pub height: u32,
}

/// One registered RGB-D frame (Kinect-like): colour and depth of the same pixels. Rows are
/// `width` pixels long and packed from the start of each buffer.
#[repr(C)]
#[derive(Debug, ZeroCopySend, PlacementDefault)]
#[type_name("glance::RgbdFrame")]
pub struct RgbdFrame {
    /// Common header; `source_stamp_ns` is the exposure time.
    pub header: Header,
    /// Intrinsics of both images.
    pub intrinsics: CameraIntrinsics,
    /// Metres per depth unit (0.001: depth in millimetres).
    pub depth_scale: f64,
    /// RGB, 8 bits per channel.
    pub rgb: [u8; MAX_IMAGE_WIDTH * MAX_IMAGE_HEIGHT * 3],
    /// Depth; 0 where the sensor returned nothing.
    pub depth: [u16; MAX_IMAGE_WIDTH * MAX_IMAGE_HEIGHT],
}

impl RgbdFrame {
    /// A zeroed frame on the heap (1.5 MB: never on the stack), for tools that build frames
    /// outside shared memory.
    pub fn boxed_zeroed() -> Box<Self> {
        let b = Box::<Self>::new_zeroed();
        // SAFETY: every field is an integer, a float or an array of them, for which all-zero
        // bytes are a valid value.
        unsafe { b.assume_init() }
    }

    /// Pixels of the image the intrinsics describe (width × height, at most the frame's
    /// capacity: a frame that claims more is cut, and a consumer checking the size sees it).
    fn pixels(&self) -> usize {
        let n = self.intrinsics.width as usize * self.intrinsics.height as usize;
        n.min(MAX_IMAGE_WIDTH * MAX_IMAGE_HEIGHT)
    }

    /// The RGB image itself, row-major, three bytes per pixel: the part of `rgb` that the
    /// intrinsics' width and height cover.
    pub fn rgb_image(&self) -> &[u8] {
        &self.rgb[..3 * self.pixels()]
    }

    /// The depth image itself, row-major, in `depth_scale` units: the part of `depth` that
    /// the intrinsics' width and height cover.
    pub fn depth_image(&self) -> &[u16] {
        &self.depth[..self.pixels()]
    }

    /// Depth of pixel (u, v) in metres; `None` when missing or outside the image.
    pub fn depth_m(&self, u: u32, v: u32) -> Option<f64> {
        let (w, h) = (self.intrinsics.width, self.intrinsics.height);
        if u >= w || v >= h {
            return None;
        }
        let d = self.depth[(v * w + u) as usize];
        (d != 0).then_some(d as f64 * self.depth_scale)
    }
}

/// Joint positions and velocities of the arm and hand, in the robot description's joint order.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::JointState")]
pub struct JointState {
    /// Common header.
    pub header: Header,
    /// Valid entries.
    pub n: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Positions, rad or m.
    pub position: [f64; MAX_JOINTS],
    /// Velocities, rad/s or m/s.
    pub velocity: [f64; MAX_JOINTS],
}

/// Ground truth of the simulator: the camera's pose in the robot base frame. For evaluation
/// only; no estimator subscribes to it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("glance::CameraPoseTruth")]
pub struct CameraPoseTruth {
    /// Common header.
    pub header: Header,
    /// Camera optical frame (x right, y down, z forward) in the robot base frame.
    pub camera_in_base: Pose,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_images_are_the_pixels_the_intrinsics_describe_and_never_more_than_the_frame() {
        let mut f = RgbdFrame::boxed_zeroed();
        f.intrinsics.width = 320;
        f.intrinsics.height = 240;
        f.rgb[3 * 320 * 240 - 1] = 7;
        f.depth[320 * 240 - 1] = 9;
        assert_eq!(f.rgb_image().len(), 3 * 320 * 240);
        assert_eq!(f.depth_image().len(), 320 * 240);
        assert_eq!(f.rgb_image().last(), Some(&7));
        assert_eq!(f.depth_image().last(), Some(&9));
        // A frame that claims more than it holds is cut to its capacity, not read past it.
        f.intrinsics.width = u32::MAX;
        f.intrinsics.height = 2;
        assert_eq!(f.depth_image().len(), MAX_IMAGE_WIDTH * MAX_IMAGE_HEIGHT);
        assert_eq!(f.rgb_image().len(), 3 * MAX_IMAGE_WIDTH * MAX_IMAGE_HEIGHT);
    }
}
