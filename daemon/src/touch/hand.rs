//! Geometry of a Schunk Dextrous Hand (SDH)-like three-finger tactile hand: links, tactile
//! pads, the opposed preshape, approach poses and the touch action grid of paper A
//! (Björkman et al., "Enhancing Visual Perception of Shape through Tactile Glances").
//!
//! Pure geometry in f64: the touch planner uses it to predict where the pads will be, the
//! simulator to place the collision boxes and the tactile cells.
//!
//! # Frames
//!
//! Hand frame: origin at the palm centre, +z the approach direction (palm toward object).
//! The thumb (finger 0) sits at −x, the two fingers at +x, one above the other along hand y
//! (finger 1 at +y, finger 2 at −y); all three close in hand x–z planes, toward the hand z
//! axis. In use ([`HandModel::approach_pose`]) hand y is world-vertical, so the closing plane
//! is horizontal, as in the paper's side touches parallel to the table.
//!
//! # Kinematics
//!
//! One closing angle θ per finger (the proximal joint; 0 = link along +z, positive = toward
//! the hand axis). The SDH's distal joint is separately actuated; here it is coupled to keep
//! one degree of freedom per finger, as the paper's "close until contact" needs: the distal
//! angle relative to the proximal link is `distal_preshape + distal_coupling·(θ − open_angle)`,
//! i.e. with the default coupling of 1 it turns by the same amount as the proximal joint.
//! In the preshape (θ = `open_angle` = −35°) the proximal links splay outward and the distal
//! links are parallel to the approach, so thumb and finger distal pads face each other
//! across a 14 cm aperture; objects narrower than that are caught in the V of the proximal
//! links, which is where most contacts happen.

use glam::{DAffine3, DMat3, DQuat, DVec2, DVec3};

/// Number of fingers (thumb first).
pub const FINGERS: usize = 3;
/// Tactile pads (links) per finger: proximal then distal.
pub const LINKS_PER_FINGER: usize = 2;

/// A tactile sensor matrix: its cell grid and where it sits on its link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadLayout {
    /// Cells along the link (rows).
    pub rows: usize,
    /// Cells across the link (columns).
    pub cols: usize,
    /// Where the pad centre sits along its link, as a fraction of the link length from the joint.
    pub centre_along: f64,
}

/// SDH-like hand dimensions (metres, radians).
///
/// | part | value | source |
/// |---|---|---|
/// | palm | 9 × 9 × 2 cm box | SDH base ≈ 9–10 cm across |
/// | finger bases | x = ±2.85 cm (thumb −x), fingers at y = ±3.3 cm | ≈ equilateral layout, side 6.6 cm |
/// | proximal link | 8.65 cm long, 2.2 cm wide, 1.6 cm thick | SDH2 data sheet (86.5 mm) |
/// | distal link | 6.85 cm long, same section | SDH2 data sheet (68.5 mm) |
/// | proximal pad | 14 rows × 6 cols | paper A: "6x14" (Weiss DSA 9205) |
/// | distal pad | 13 rows × 6 cols | paper A: "6x13" |
/// | cell pitch | 3.4 mm | DSA 9205 (matrix 20.4 mm wide) |
/// | proximal pad centre | 45 % of the link from the joint | pad spans 15–63 mm |
/// | distal pad centre | 42 % of the link from the joint | pad spans 7–51 mm |
/// | preshape / closed | θ = −35° / +80°, distal +35° | chosen: 14 cm aperture |
#[derive(Debug, Clone, PartialEq)]
pub struct HandModel {
    /// Palm box half extents in the hand frame (x across the grasp, y vertical in use, z approach).
    pub palm_half_extents: DVec3,
    /// |x| of the proximal joint axes: the thumb at −x, the two fingers at +x.
    pub finger_base_x: f64,
    /// Distance along hand y between the two fingers (finger 1 at +y/2, finger 2 at −y/2;
    /// the thumb at y = 0, between them).
    pub finger_spacing: f64,
    /// z of the proximal joint axes (a little in front of the palm face).
    pub knuckle_z: f64,
    /// Proximal link length, joint to joint.
    pub proximal_length: f64,
    /// Distal link length, joint to tip.
    pub distal_length: f64,
    /// Link thickness across the grasp (the pad is on the inner face).
    pub link_thickness: f64,
    /// Link width along the joint axis (hand y).
    pub link_width: f64,
    /// Tactile cell pitch, both directions.
    pub pad_pitch: f64,
    /// Proximal pad layout.
    pub proximal_pad: PadLayout,
    /// Distal pad layout.
    pub distal_pad: PadLayout,
    /// Proximal angle of the opposed preshape (fingers open).
    pub open_angle: f64,
    /// Proximal angle at the closing limit (a finger reaching it has touched nothing).
    pub closed_angle: f64,
    /// Distal angle relative to the proximal link in the preshape.
    pub distal_preshape: f64,
    /// How much the distal joint turns per radian of the proximal one.
    pub distal_coupling: f64,
}

impl Default for HandModel {
    fn default() -> Self {
        Self::sdh()
    }
}

/// A touch in the paper's discrete action space: approach angle and height (paper A, Sec. IV-A).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TouchAction {
    /// Direction the hand comes FROM, about world z (rad): the palm starts on the ray
    /// `axis + d·(cos angle, sin angle)`.
    pub angle: f64,
    /// Palm-centre height above the table (m).
    pub height: f64,
}

/// One tactile pad placed in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadFrame {
    /// Finger index (0 = thumb, 1 = upper finger, 2 = lower finger).
    pub finger: usize,
    /// Link index: 0 proximal, 1 distal.
    pub link: usize,
    /// Pad centre, on the link's inner face.
    pub centre: DVec3,
    /// Unit normal pointing into the grasp (away from the link).
    pub normal: DVec3,
    /// Unit axis across the link (columns), the finger joint axis direction.
    pub u_axis: DVec3,
    /// Unit axis along the link toward its tip (rows).
    pub v_axis: DVec3,
    /// Cells along the link.
    pub rows: usize,
    /// Cells across the link.
    pub cols: usize,
    /// Cell pitch (m).
    pub pitch: f64,
}

impl PadFrame {
    /// Centre of cell (`row`, `col`) on the pad surface; row 0 nearest the joint, col 0 at −u.
    pub fn cell_position(&self, row: usize, col: usize) -> DVec3 {
        let du = (col as f64 - (self.cols as f64 - 1.0) * 0.5) * self.pitch;
        let dv = (row as f64 - (self.rows as f64 - 1.0) * 0.5) * self.pitch;
        self.centre + self.u_axis * du + self.v_axis * dv
    }

    /// Number of cells.
    pub fn cell_count(&self) -> usize {
        self.rows * self.cols
    }
}

/// An oriented box of the hand (palm or link), for collision queries.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkBox {
    /// Box centre (world).
    pub centre: DVec3,
    /// Box orientation (box frame to world).
    pub rotation: DQuat,
    /// Half extents in the box frame.
    pub half_extents: DVec3,
    /// Finger it belongs to; `None` for the palm.
    pub finger: Option<usize>,
}

/// A link's pose in the hand frame: its joint, direction and inner normal.
#[derive(Debug, Clone, Copy)]
struct LinkFrame {
    joint: DVec3,
    along: DVec3,
    inner: DVec3,
    length: f64,
}

impl HandModel {
    /// The SDH-like hand of the table in the type's documentation.
    pub fn sdh() -> Self {
        Self {
            palm_half_extents: DVec3::new(0.045, 0.045, 0.01),
            finger_base_x: 0.0285,
            finger_spacing: 0.066,
            knuckle_z: 0.015,
            proximal_length: 0.0865,
            distal_length: 0.0685,
            link_thickness: 0.016,
            link_width: 0.022,
            pad_pitch: 0.0034,
            proximal_pad: PadLayout {
                rows: 14,
                cols: 6,
                centre_along: 0.45,
            },
            distal_pad: PadLayout {
                rows: 13,
                cols: 6,
                centre_along: 0.42,
            },
            open_angle: (-35.0f64).to_radians(),
            closed_angle: 80.0f64.to_radians(),
            distal_preshape: 35.0f64.to_radians(),
            distal_coupling: 1.0,
        }
    }

    /// Finger angles of the opposed preshape.
    pub fn preshape(&self) -> [f64; FINGERS] {
        [self.open_angle; FINGERS]
    }

    /// Side of finger `f` along hand x: −1 for the thumb, +1 for the two fingers.
    pub fn finger_side(finger: usize) -> f64 {
        if finger == 0 { -1.0 } else { 1.0 }
    }

    /// Proximal joint position of finger `f` in the hand frame.
    pub fn finger_base(&self, finger: usize) -> DVec3 {
        let y = match finger {
            0 => 0.0,
            1 => 0.5 * self.finger_spacing,
            _ => -0.5 * self.finger_spacing,
        };
        DVec3::new(
            Self::finger_side(finger) * self.finger_base_x,
            y,
            self.knuckle_z,
        )
    }

    /// Distal angle relative to the proximal link at proximal angle `theta`.
    pub fn distal_angle(&self, theta: f64) -> f64 {
        self.distal_preshape + self.distal_coupling * (theta - self.open_angle)
    }

    /// Upper bounds on how far (m) any point of the proximal and of the distal link moves
    /// per radian of the closing angle: the proximal link turns about its joint, the distal
    /// one at `1 + distal_coupling` times the rate about a joint that itself moves by the
    /// proximal length per radian.
    pub fn link_sweep_radii(&self) -> [f64; LINKS_PER_FINGER] {
        let half = DVec2::new(0.5 * self.link_thickness, 0.5 * self.link_width);
        let r1 = (self.proximal_length.powi(2) + half.length_squared()).sqrt();
        let r2 = (self.distal_length.powi(2) + half.length_squared()).sqrt();
        [
            r1,
            self.proximal_length + (1.0 + self.distal_coupling.abs()) * r2,
        ]
    }

    /// Upper bound on how far (m) any point of a finger moves per radian of its closing angle.
    pub fn finger_sweep_radius(&self) -> f64 {
        let [r1, r2] = self.link_sweep_radii();
        r1.max(r2)
    }

    /// Furthest reach of the hand ahead of the palm centre (along +z) in any configuration.
    pub fn reach(&self) -> f64 {
        self.knuckle_z + self.proximal_length + self.distal_length + self.link_thickness
    }

    /// Both links of finger `f` at proximal angle `theta`, in the hand frame.
    fn link_frames(&self, finger: usize, theta: f64) -> [LinkFrame; LINKS_PER_FINGER] {
        let side = Self::finger_side(finger);
        // Link at absolute angle a: along (−side·sin a, 0, cos a), inner normal ⟂ toward the axis.
        let along = |a: f64| DVec3::new(-side * a.sin(), 0.0, a.cos());
        let inner = |a: f64| DVec3::new(-side * a.cos(), 0.0, -a.sin());
        let j1 = self.finger_base(finger);
        let a2 = theta + self.distal_angle(theta);
        let j2 = j1 + along(theta) * self.proximal_length;
        [
            LinkFrame {
                joint: j1,
                along: along(theta),
                inner: inner(theta),
                length: self.proximal_length,
            },
            LinkFrame {
                joint: j2,
                along: along(a2),
                inner: inner(a2),
                length: self.distal_length,
            },
        ]
    }

    /// Pad layout of link `link` (0 proximal, 1 distal).
    pub fn pad_layout(&self, link: usize) -> PadLayout {
        if link == 0 {
            self.proximal_pad
        } else {
            self.distal_pad
        }
    }

    /// The six tactile pads (finger-major, proximal first) for `finger_angles`.
    pub fn pads(&self, hand_pose: &DAffine3, finger_angles: [f64; FINGERS]) -> [PadFrame; 6] {
        let mut out = [PadFrame {
            finger: 0,
            link: 0,
            centre: DVec3::ZERO,
            normal: DVec3::Z,
            u_axis: DVec3::Y,
            v_axis: DVec3::Z,
            rows: 0,
            cols: 0,
            pitch: self.pad_pitch,
        }; 6];
        for (finger, &theta) in finger_angles.iter().enumerate() {
            for (link, lf) in self.link_frames(finger, theta).iter().enumerate() {
                let layout = self.pad_layout(link);
                let centre = lf.joint
                    + lf.along * (layout.centre_along * lf.length)
                    + lf.inner * (0.5 * self.link_thickness);
                out[finger * LINKS_PER_FINGER + link] = PadFrame {
                    finger,
                    link,
                    centre: hand_pose.transform_point3(centre),
                    normal: hand_pose.transform_vector3(lf.inner).normalize(),
                    u_axis: hand_pose.transform_vector3(DVec3::Y).normalize(),
                    v_axis: hand_pose.transform_vector3(lf.along).normalize(),
                    rows: layout.rows,
                    cols: layout.cols,
                    pitch: self.pad_pitch,
                };
            }
        }
        out
    }

    /// The two link boxes of one finger (proximal, distal) at closing angle `theta`.
    pub fn finger_boxes(&self, hand_pose: &DAffine3, finger: usize, theta: f64) -> [LinkBox; 2] {
        let (_, hand_rot, _) = hand_pose.to_scale_rotation_translation();
        let half_section = DVec2::new(0.5 * self.link_thickness, 0.5 * self.link_width);
        self.link_frames(finger, theta).map(|lf| {
            // Box frame: x outward (away from the pad), z along the link, y = z × x.
            let x = -lf.inner;
            let z = lf.along;
            let rot = DQuat::from_mat3(&DMat3::from_cols(x, z.cross(x), z));
            LinkBox {
                centre: hand_pose.transform_point3(lf.joint + lf.along * (0.5 * lf.length)),
                rotation: (hand_rot * rot).normalize(),
                half_extents: DVec3::new(half_section.x, half_section.y, 0.5 * lf.length),
                finger: Some(finger),
            }
        })
    }

    /// The palm box.
    pub fn palm_box(&self, hand_pose: &DAffine3) -> LinkBox {
        let (_, hand_rot, translation) = hand_pose.to_scale_rotation_translation();
        LinkBox {
            centre: translation,
            rotation: hand_rot.normalize(),
            half_extents: self.palm_half_extents,
            finger: None,
        }
    }

    /// Palm then, per finger, proximal and distal link boxes (7 in all).
    pub fn link_boxes(&self, hand_pose: &DAffine3, finger_angles: [f64; FINGERS]) -> Vec<LinkBox> {
        let mut out = Vec::with_capacity(1 + FINGERS * LINKS_PER_FINGER);
        out.push(self.palm_box(hand_pose));
        for (finger, &theta) in finger_angles.iter().enumerate() {
            out.extend(self.finger_boxes(hand_pose, finger, theta));
        }
        out
    }

    /// Hand pose for `action`: palm centre at `axis_xy + distance·(cos a, sin a)` and
    /// `action.height`, +z horizontal toward the axis, hand y world-up (so finger 1 is above
    /// finger 2 and the closing plane is horizontal), hand x = y × z.
    pub fn approach_pose(&self, action: TouchAction, axis_xy: DVec2, distance: f64) -> DAffine3 {
        let (s, c) = action.angle.sin_cos();
        let z = DVec3::new(-c, -s, 0.0);
        let y = DVec3::Z;
        let x = y.cross(z);
        let origin = DVec3::new(
            axis_xy.x + distance * c,
            axis_xy.y + distance * s,
            action.height,
        );
        DAffine3::from_mat3_translation(DMat3::from_cols(x, y, z), origin)
    }

    /// The paper's touch grid (Sec. IV-A): `n_angles` approach angles `i·angle_step`
    /// (9 × 22.5° spans 0–180°; the opposed thumb covers the other half of the circle)
    /// times `n_heights` palm heights spaced `height_step` apart and centred on
    /// `centroid.z` (6 × 2 cm: centroid ± 1, 3, 5 cm). Angle-major order. Heights are not
    /// filtered here: see the object's `valid_height`.
    pub fn action_grid(
        centroid: DVec3,
        n_angles: usize,
        angle_step: f64,
        n_heights: usize,
        height_step: f64,
    ) -> Vec<TouchAction> {
        let mid = (n_heights as f64 - 1.0) * 0.5;
        (0..n_angles)
            .flat_map(|i| {
                (0..n_heights).map(move |j| TouchAction {
                    angle: i as f64 * angle_step,
                    height: centroid.z + (j as f64 - mid) * height_step,
                })
            })
            .collect()
    }

    /// Total number of tactile cells (486 for the SDH: paper A, Sec. IV).
    pub fn cell_count(&self) -> usize {
        FINGERS
            * (self.proximal_pad.rows * self.proximal_pad.cols
                + self.distal_pad.rows * self.distal_pad.cols)
    }
}

#[cfg(test)]
mod tests;
