//! Paper D's grasp features (Tab. I, Sec. IV-B): object O (`obcl`, `size`, `cvox`), action A
//! (`dir`, `npos`, `rad` from the planned grasp; `fcon` from the real execution) and haptic
//! H (`iG`, `iC`, `pG`, `pC`, `aNV` from the real execution's tactile images).
//!
//! | feature | D | definition |
//! |---|---|---|
//! | obcl | 1 | 0 bottle, 1 mug |
//! | size | 3 | bounding-box extents x, y, z (m), object frame |
//! | cvox | 1 | volume / convex-hull volume |
//! | dir | 4 | quaternion (x, y, z, w) of the planned hand orientation in the object frame, w ≥ 0 |
//! | npos | 3 | unit vector from the object centre (bounding-box centre) to the planned palm centre |
//! | rad | 1 | that distance (m) |
//! | fcon | 7 | SDH-style joints: spread (0: the hand's opposed preshape is fixed), then per finger (thumb, upper, lower) the proximal and the distal joint angle (rad, distal relative to the proximal link) |
//! | iG | 30 | per pad (thumb proximal, thumb distal, upper proximal, upper distal, lower proximal, lower distal): pressure-weighted centroid (col, row) and central second moments (col², col·row, row²) of the pressure image, in cells from the pad centre |
//! | iC | 12 | per pad: the centroid (col, row) alone (paper D: iG contains iC) |
//! | pG | 9 | 3-D pressure distribution in the wrist (hand) frame, cell positions from fcon: mean (x, y, z) and central second moments (xx, xy, xz, yy, yz, zz), m and m² |
//! | pC | 3 | 3-D pressure centroid (= the mean of pG) |
//! | aNV | 3 | Σ τᵢ rᵢ, τ the pressure normalised to sum 1, r the cell's pad normal in the wrist frame (paper D, Sec. IV-B) |
//!
//! A pad without contact contributes zeros to iG and iC; a grasp without any contact has
//! zero pG, pC and aNV. The counts `n_pads` and `n_cells` (touched pads and cells) tell
//! these apart from a contact that happens to be centred.

use glam::{DAffine3, DMat3, DQuat, DVec3};

use super::objects::GraspObject;
use crate::touch::touch_sim::TouchOutcome;
use glance::touch::hand::{FINGERS, HandModel, LINKS_PER_FINGER};

/// Pads per hand.
const PADS: usize = FINGERS * LINKS_PER_FINGER;

/// Table I features of one grasp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GraspFeatures {
    /// Object class code (O₁).
    pub obcl: f64,
    /// Object extents (O₂).
    pub size: [f64; 3],
    /// Convexity (O₃).
    pub cvox: f64,
    /// Hand orientation quaternion (A₁), (x, y, z, w).
    pub dir: [f64; 4],
    /// Unit grasp position (A₂).
    pub npos: [f64; 3],
    /// Grasp radius (A₃).
    pub rad: f64,
    /// Final hand configuration (A₄).
    pub fcon: [f64; 7],
    /// 2-D pressure distribution per pad (H₁).
    pub ig: [f64; 30],
    /// 2-D pressure centroid per pad (H₂).
    pub ic: [f64; 12],
    /// 3-D pressure distribution (H₃).
    pub pg: [f64; 9],
    /// 3-D pressure centroid (H₄).
    pub pc: [f64; 3],
    /// Average normal vector (H₅).
    pub anv: [f64; 3],
    /// Pads with at least one touched cell.
    pub n_pads: usize,
    /// Touched cells.
    pub n_cells: usize,
}

/// Feature groups in column order: name and dimension.
pub const FEATURE_GROUPS: [(&str, usize); 12] = [
    ("obcl", 1),
    ("size", 3),
    ("cvox", 1),
    ("dir", 4),
    ("npos", 3),
    ("rad", 1),
    ("fcon", 7),
    ("iG", 30),
    ("iC", 12),
    ("pG", 9),
    ("pC", 3),
    ("aNV", 3),
];

/// Number of feature values (77).
pub const FEATURE_COUNT: usize = 77;

impl GraspFeatures {
    /// All values in [`FEATURE_GROUPS`] order.
    pub fn values(&self) -> [f64; FEATURE_COUNT] {
        let mut out = [0.0; FEATURE_COUNT];
        let mut i = 0;
        let mut put = |v: &[f64]| {
            out[i..i + v.len()].copy_from_slice(v);
            i += v.len();
        };
        put(&[self.obcl]);
        put(&self.size);
        put(&[self.cvox]);
        put(&self.dir);
        put(&self.npos);
        put(&[self.rad]);
        put(&self.fcon);
        put(&self.ig);
        put(&self.ic);
        put(&self.pg);
        put(&self.pc);
        put(&self.anv);
        out
    }

    /// The inverse of [`Self::values`] (with the counts given separately).
    pub fn from_values(v: &[f64; FEATURE_COUNT], n_pads: usize, n_cells: usize) -> Self {
        let mut i = 0;
        let mut take = |n: usize| {
            let s = &v[i..i + n];
            i += n;
            s
        };
        let one = |s: &[f64]| s[0];
        Self {
            obcl: one(take(1)),
            size: take(3).try_into().unwrap_or_default(),
            cvox: one(take(1)),
            dir: take(4).try_into().unwrap_or_default(),
            npos: take(3).try_into().unwrap_or_default(),
            rad: one(take(1)),
            fcon: take(7).try_into().unwrap_or_default(),
            ig: take(30).try_into().unwrap_or([0.0; 30]),
            ic: take(12).try_into().unwrap_or_default(),
            pg: take(9).try_into().unwrap_or_default(),
            pc: take(3).try_into().unwrap_or_default(),
            anv: take(3).try_into().unwrap_or_default(),
            n_pads,
            n_cells,
        }
    }

    /// Column names: `obcl, size_0, size_1, …, aNV_2`.
    pub fn names() -> Vec<String> {
        FEATURE_GROUPS
            .iter()
            .flat_map(|&(g, d)| {
                (0..d).map(move |i| {
                    if d == 1 {
                        g.to_owned()
                    } else {
                        format!("{g}_{i}")
                    }
                })
            })
            .collect()
    }
}

/// Features of a grasp: the planned hand pose (object frame) gives A₁₋₃; the executed
/// outcome (world frame) gives A₄ and H.
pub fn features(
    object: &GraspObject,
    model: &HandModel,
    planned_hand: &DAffine3,
    executed: &TouchOutcome,
) -> GraspFeatures {
    let size = object.size();
    let mut q = DQuat::from_mat3(&planned_hand.matrix3).normalize();
    if q.w < 0.0 {
        q = -q;
    }
    let offset = planned_hand.translation - object.centre();
    let rad = offset.length();
    let npos = offset.normalize_or(DVec3::Z);

    let angles = executed.finger_angles;
    let mut fcon = [0.0; 7];
    for f in 0..FINGERS {
        fcon[1 + 2 * f] = angles[f];
        fcon[2 + 2 * f] = model.distal_angle(angles[f]);
    }

    // Per-pad image moments (cell units) and the 3-D distribution in the wrist frame.
    let pads = model.pads(&DAffine3::IDENTITY, angles);
    let mut sums = [[0.0f64; 6]; PADS]; // Σw, Σw·c, Σw·r, Σw·c², Σw·c·r, Σw·r²
    let mut total = 0.0;
    let mut m1 = DVec3::ZERO;
    let mut m2 = DMat3::ZERO;
    let mut anv = DVec3::ZERO;
    for cell in &executed.cells {
        let k = cell.finger * LINKS_PER_FINGER + cell.link;
        let pad = &pads[k];
        let w = f64::from(cell.pressure);
        let c = cell.col as f64 - 0.5 * (pad.cols as f64 - 1.0);
        let r = cell.row as f64 - 0.5 * (pad.rows as f64 - 1.0);
        let s = &mut sums[k];
        for (acc, v) in s.iter_mut().zip([1.0, c, r, c * c, c * r, r * r]) {
            *acc += w * v;
        }
        let p = pad.cell_position(cell.row, cell.col);
        total += w;
        m1 += p * w;
        m2 += DMat3::from_cols(p * p.x, p * p.y, p * p.z) * w;
        anv += pad.normal * w;
    }
    let mut ig = [0.0; 30];
    let mut ic = [0.0; 12];
    for (k, s) in sums.iter().enumerate() {
        if s[0] <= 0.0 {
            continue;
        }
        let (cc, rr) = (s[1] / s[0], s[2] / s[0]);
        let mom = [
            cc,
            rr,
            s[3] / s[0] - cc * cc,
            s[4] / s[0] - cc * rr,
            s[5] / s[0] - rr * rr,
        ];
        ig[5 * k..5 * k + 5].copy_from_slice(&mom);
        ic[2 * k] = cc;
        ic[2 * k + 1] = rr;
    }
    let (mut pg, mut pc, mut anv_out) = ([0.0; 9], [0.0; 3], [0.0; 3]);
    if total > 0.0 {
        let mean = m1 / total;
        let cov =
            m2 * (1.0 / total) - DMat3::from_cols(mean * mean.x, mean * mean.y, mean * mean.z);
        pc = mean.to_array();
        pg[..3].copy_from_slice(&pc);
        pg[3..].copy_from_slice(&[
            cov.x_axis.x,
            cov.y_axis.x,
            cov.z_axis.x,
            cov.y_axis.y,
            cov.z_axis.y,
            cov.z_axis.z,
        ]);
        anv_out = (anv / total).to_array();
    }
    GraspFeatures {
        obcl: object.class().code(),
        size: size.to_array(),
        cvox: object.cvox(),
        dir: q.to_array(),
        npos: npos.to_array(),
        rad,
        fcon,
        ig,
        ic,
        pg,
        pc,
        anv: anv_out,
        n_pads: sums.iter().filter(|s| s[0] > 0.0).count(),
        n_cells: executed.cells.len(),
    }
}
