//! Touch planning (paper A): object point clouds, tactile contacts, the next touch and the
//! shape summary.

use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

use crate::Header;
use crate::validate::{InvalidSample, check_header, check_value};

/// Points an [`ObjectCloud`] carries at most (a segmented object of ~20 cm at 1 m from a
/// 640×480 Kinect covers fewer pixels).
pub const MAX_CLOUD_POINTS: usize = 16_384;
/// Tactile cells a [`TactileContacts`] carries at most: three fingers, two pads each, of
/// 6×14 and 6×13 cells (paper A, Section IV).
pub const MAX_TACTILE_CELLS: usize = 486;
/// Zernike norms a [`ShapeSummary`] carries (order 10: 36 (n, l) pairs).
pub const ZERNIKE_NORMS: usize = 36;
/// Categories a [`ShapeSummary`] scores at most.
pub const MAX_CATEGORIES: usize = 8;

/// A segmented object point cloud from the camera, world frame, m.
#[repr(C)]
#[derive(Debug, ZeroCopySend, PlacementDefault)]
#[type_name("glance::ObjectCloud")]
pub struct ObjectCloud {
    /// Common header; `source_stamp_ns` is the exposure time.
    pub header: Header,
    /// Touches completed when the cloud was taken (0: before the first touch).
    pub after_touch: u32,
    /// Points in `points`.
    pub count: u32,
    /// Camera position, world frame, m (the viewing direction is from here to the points).
    pub eye: [f64; 3],
    /// Points, world frame, m.
    pub points: [[f32; 3]; MAX_CLOUD_POINTS],
}

impl ObjectCloud {
    /// A zeroed cloud on the heap (196 kB: never on the stack).
    pub fn boxed_zeroed() -> Box<Self> {
        let b = Box::<Self>::new_zeroed();
        // SAFETY: every field is an integer, a float or an array of them, for which all-zero
        // bytes are a valid value.
        unsafe { b.assume_init() }
    }

    /// The points in use.
    pub fn points(&self) -> &[[f32; 3]] {
        &self.points[..(self.count as usize).min(MAX_CLOUD_POINTS)]
    }

    /// Checks the header, the count and that the eye and every point are finite and within
    /// 100 m.
    pub fn validate(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        if self.count as usize > MAX_CLOUD_POINTS {
            return Err(InvalidSample::BadCount {
                field: "count",
                value: self.count,
                limit: MAX_CLOUD_POINTS as u32,
            });
        }
        for v in self.eye {
            check_value("eye", v, 100.0)?;
        }
        for p in self.points() {
            for &v in p {
                check_value("points", v as f64, 100.0)?;
            }
        }
        Ok(())
    }
}

/// One touched tactile cell.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, PlacementDefault)]
#[type_name("glance::TactileCell")]
pub struct TactileCell {
    /// Cell position, world frame, m (from the hand's forward kinematics).
    pub position: [f32; 3],
    /// Pressure, normalised 0…1 of the pad's range.
    pub pressure: f32,
    /// Finger 0 (thumb), 1, 2.
    pub finger: u8,
    /// Link: 0 proximal, 1 distal.
    pub link: u8,
    /// Row on the pad.
    pub row: u8,
    /// Column on the pad.
    pub col: u8,
}

/// The touched cells of one touch.
#[repr(C)]
#[derive(Debug, Clone, Copy, ZeroCopySend, PlacementDefault)]
#[type_name("glance::TactileContacts")]
pub struct TactileContacts {
    /// Common header; `source_stamp_ns` is when the fingers stopped.
    pub header: Header,
    /// Index of this touch (1 for the first).
    pub touch: u32,
    /// Cells in `cells`.
    pub count: u32,
    /// Index of the executed action in the planner's grid ([`TouchAction::action_index`]);
    /// −1 for a touch from outside the grid.
    pub action_index: i32,
    /// Reserved, zero.
    pub reserved: u32,
    /// The executed action: approach angle about the vertical, rad.
    pub angle: f64,
    /// The executed action: palm height above the table, m.
    pub height: f64,
    /// The touched cells.
    pub cells: [TactileCell; MAX_TACTILE_CELLS],
}

impl Default for TactileContacts {
    fn default() -> Self {
        Self {
            header: Header::default(),
            touch: 0,
            count: 0,
            action_index: -1,
            reserved: 0,
            angle: 0.0,
            height: 0.0,
            cells: [TactileCell::default(); MAX_TACTILE_CELLS],
        }
    }
}

impl TactileContacts {
    /// The cells in use.
    pub fn cells(&self) -> &[TactileCell] {
        &self.cells[..(self.count as usize).min(MAX_TACTILE_CELLS)]
    }

    /// Checks the header, the count, finite positions within 100 m, pressures in 0…1 and
    /// cell indices on a pad.
    pub fn validate(&self) -> Result<(), InvalidSample> {
        check_header(&self.header)?;
        if self.count as usize > MAX_TACTILE_CELLS {
            return Err(InvalidSample::BadCount {
                field: "count",
                value: self.count,
                limit: MAX_TACTILE_CELLS as u32,
            });
        }
        check_value("angle", self.angle, 10.0)?;
        check_value("height", self.height, 100.0)?;
        for c in self.cells() {
            for &v in &c.position {
                check_value("cells.position", v as f64, 100.0)?;
            }
            if !(0.0..=1.0).contains(&c.pressure) {
                return Err(InvalidSample::OutOfRange {
                    field: "cells.pressure",
                    value: c.pressure as f64,
                    limit: 1.0,
                });
            }
            if c.finger > 2 || c.link > 1 || c.row >= 14 || c.col >= 6 {
                return Err(InvalidSample::BadCount {
                    field: "cells.finger/link/row/col",
                    value: u32::from_le_bytes([c.finger, c.link, c.row, c.col]),
                    limit: 0,
                });
            }
        }
        Ok(())
    }
}

/// How a [`TouchAction`] was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TouchStrategy;

impl TouchStrategy {
    /// The action of maximum predicted variance (paper A: "ordered").
    pub const ORDERED: u32 = 0;
    /// A random untried action (paper A: "random").
    pub const RANDOM: u32 = 1;
}

/// Flags of a [`TouchAction`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct TouchActionStatus;

impl TouchActionStatus {
    /// Every action of the grid has been tried: `action_index` is invalid.
    pub const EXHAUSTED: u32 = 1;
    /// No model yet (no object cloud received).
    pub const NO_MODEL: u32 = 2;
    /// Every defined flag.
    pub const ALL: u32 = 3;
}

/// The next touch to execute.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend, PlacementDefault)]
#[type_name("glance::TouchAction")]
pub struct TouchAction {
    /// Common header; `source_stamp_ns` is the stamp of the newest input of the model.
    pub header: Header,
    /// Version of the model the action was chosen on.
    pub model_version: u64,
    /// Index into the action grid (angle-major).
    pub action_index: u32,
    /// [`TouchStrategy`].
    pub strategy: u32,
    /// [`TouchActionStatus`] flags.
    pub status: u32,
    /// Touches already integrated.
    pub touches: u32,
    /// Approach angle about the vertical, rad.
    pub angle: f64,
    /// Palm height above the table, m.
    pub height: f64,
    /// The vertical axis the hand approaches (model centroid x, y), m.
    pub axis: [f64; 2],
    /// Largest posterior variance over the action's pads (the selection score).
    pub predicted_variance: f64,
    /// Time spent choosing, ns.
    pub compute_ns: u64,
}

/// Flags of a [`ShapeSummary`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ShapeStatus;

impl ShapeStatus {
    /// The mean is positive on every voxel: no surface, no descriptor.
    pub const EMPTY_SURFACE: u32 = 1;
    /// No category references are loaded: `category_scores` are zero.
    pub const NO_REFERENCES: u32 = 2;
    /// The thin-plate covariance was indefinite and the LBLᵀ fallback is in use.
    pub const INDEFINITE: u32 = 4;
    /// Every defined flag.
    pub const ALL: u32 = 7;
}

/// The current object model, summarised.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[type_name("glance::ShapeSummary")]
pub struct ShapeSummary {
    /// Common header; `source_stamp_ns` is the stamp of the newest input of the model.
    pub header: Header,
    /// Model version (1 after the visual fit, +1 per touch that added points).
    pub model_version: u64,
    /// Touches integrated.
    pub touches: u32,
    /// [`ShapeStatus`] flags.
    pub status: u32,
    /// GP training points.
    pub training_points: u32,
    /// Categories scored in `category_scores`.
    pub n_categories: u32,
    /// Largest posterior variance on the surface (paper A, Fig. 2 colours).
    pub max_variance: f64,
    /// Scene-cube centre, world frame, m.
    pub centre: [f64; 3],
    /// Axis-aligned bounds of the surface mesh: min then max, world frame, m.
    pub bounds: [f64; 6],
    /// Volume inside the surface, m³.
    pub volume: f64,
    /// Surface area, m².
    pub area: f64,
    /// 3-D Zernike norms ‖Ω_nl‖, order 10 (n, then l).
    pub zernike: [f64; ZERNIKE_NORMS],
    /// Median principal curvatures k1, k2 of the surface, 1/cm.
    pub median_curvature: [f64; 2],
    /// Similarity to each reference category, summing to 1 (categories in the order of
    /// the reference library).
    pub category_scores: [f64; MAX_CATEGORIES],
    /// Index of the best category.
    pub best_category: u32,
    /// Reserved, zero.
    pub reserved: u32,
    /// Time spent on the update and the descriptors, ns.
    pub compute_ns: u64,
}

impl Default for ShapeSummary {
    fn default() -> Self {
        Self {
            header: Header::default(),
            model_version: 0,
            touches: 0,
            status: 0,
            training_points: 0,
            n_categories: 0,
            max_variance: 0.0,
            centre: [0.0; 3],
            bounds: [0.0; 6],
            volume: 0.0,
            area: 0.0,
            zernike: [0.0; ZERNIKE_NORMS],
            median_curvature: [0.0; 2],
            category_scores: [0.0; MAX_CATEGORIES],
            best_category: 0,
            reserved: 0,
            compute_ns: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_contacts_are_rejected() {
        let mut c = TactileContacts {
            count: 1,
            ..TactileContacts::default()
        };
        c.header = Header::new(0, 0, 0);
        c.cells[0].pressure = 0.5;
        assert!(c.validate().is_ok());
        c.cells[0].position[1] = f32::NAN;
        assert!(matches!(c.validate(), Err(InvalidSample::NotFinite { .. })));
        c.cells[0].position[1] = 0.0;
        c.cells[0].col = 9;
        assert!(c.validate().is_err());
        c.cells[0].col = 0;
        c.count = MAX_TACTILE_CELLS as u32 + 1;
        assert!(matches!(c.validate(), Err(InvalidSample::BadCount { .. })));
        c.count = 1;
        c.header.schema_version += 1;
        assert!(matches!(
            c.validate(),
            Err(InvalidSample::SchemaVersion { .. })
        ));
    }

    #[test]
    fn bad_clouds_are_rejected() {
        let mut cloud = ObjectCloud::boxed_zeroed();
        cloud.header = Header::new(0, 0, 0);
        cloud.count = 3;
        assert!(cloud.validate().is_ok());
        cloud.points[2][0] = f32::INFINITY;
        assert!(cloud.validate().is_err());
        cloud.points[2][0] = 0.0;
        cloud.eye[0] = 1e9;
        assert!(matches!(
            cloud.validate(),
            Err(InvalidSample::OutOfRange { .. })
        ));
    }
}
