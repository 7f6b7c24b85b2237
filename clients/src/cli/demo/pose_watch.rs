//! The demo's check on the robot pose service: every estimate against the simulator's true
//! camera pose at the same frame.

use std::collections::VecDeque;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use glam::{DQuat, DVec3};
use glance_ipc::{CameraPoseTruth, Pose, PoseEstimate, PoseStatus};

use crate::Glance;

/// One pose estimate and its error.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PoseSample {
    /// Seconds since the watch started.
    pub t: f64,
    /// Whether the tracker converged.
    pub converged: bool,
    /// Camera position error, mm (NaN without a matching true pose).
    pub error_mm: f64,
    /// Camera orientation error, degrees.
    pub error_deg: f64,
}

fn to_glam(p: &Pose) -> (DVec3, DQuat) {
    let [x, y, z, w] = p.orientation;
    (
        DVec3::from_array(p.position),
        DQuat::from_xyzw(x, y, z, w).normalize(),
    )
}

/// Watches pose estimates until `stop`; returns them with their errors.
pub fn watch(prefix: &str, stop: Arc<AtomicBool>) -> anyhow::Result<Vec<PoseSample>> {
    let glance = Glance::attach(prefix)?;
    let mut estimates = glance.subscribe::<PoseEstimate>(glance.names().pose())?;
    let truths = glance.subscribe::<CameraPoseTruth>(glance.names().camera_truth())?;
    let mut recent: VecDeque<CameraPoseTruth> = VecDeque::with_capacity(128);
    let t0 = glance::rt::monotonic_ns();
    let mut out = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        while let Some(t) = truths.poll_with(|t| *t)? {
            if recent.len() == 128 {
                recent.pop_front();
            }
            recent.push_back(t);
        }
        let Some(e) = estimates.next(Duration::from_millis(100))? else {
            continue;
        };
        while let Some(t) = truths.poll_with(|t| *t)? {
            if recent.len() == 128 {
                recent.pop_front();
            }
            recent.push_back(t);
        }
        // The truth of the estimated frame: the same exposure stamp.
        let truth = recent
            .iter()
            .min_by_key(|t| t.header.source_stamp_ns.abs_diff(e.header.source_stamp_ns));
        let (error_mm, error_deg) = match truth {
            Some(t) if t.header.source_stamp_ns.abs_diff(e.header.source_stamp_ns) < 20_000_000 => {
                let (pe, qe) = to_glam(&e.camera_in_base);
                let (pt, qt) = to_glam(&t.camera_in_base);
                ((pe - pt).length() * 1e3, qe.angle_between(qt).to_degrees())
            }
            _ => (f64::NAN, f64::NAN),
        };
        out.push(PoseSample {
            t: e.header.stamp_ns.saturating_sub(t0) as f64 * 1e-9,
            converged: e.status & PoseStatus::CONVERGED != 0,
            error_mm,
            error_deg,
        });
    }
    Ok(out)
}
