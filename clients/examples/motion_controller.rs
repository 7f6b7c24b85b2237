//! A motion controller's loop beside glance: every 1 ms cycle it reads the newest slip state
//! without blocking or allocating, and scales the commanded speed down as the margin to the
//! slip boundary shrinks (stopping when the state is stale or beyond the boundary).
//!
//! `cargo run --release -p glance-client --example motion_controller -- [PREFIX] [SECONDS]`
//! next to a running `glanced` and `glance-sim` (or a real robot's drivers).

use std::time::{Duration, Instant};

use glance_client::Glance;
use glance_ipc::{SlipState, SlipStatus};

/// Speed scale for a slip state: full speed at margin ≥ 0.5, linearly slower below, zero at
/// the boundary or without a fresh estimate.
fn speed_scale(state: Option<&SlipState>) -> f64 {
    match state {
        Some(s) if s.status.is_fresh() && !s.status.has(SlipStatus::BEYOND_BOUNDARY) => {
            (s.margin / 0.5).clamp(0.0, 1.0)
        }
        // Not holding anything: the slip margin does not limit the motion.
        Some(s) if s.status.has(SlipStatus::NO_GRASP) => 1.0,
        _ => 0.0,
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let prefix = args.next().unwrap_or_else(|| "glance".into());
    let seconds: f64 = args.next().map_or(Ok(5.0), |s| s.parse())?;
    let glance = Glance::attach(&prefix)?;
    let mut slip = glance.slip()?;
    let period = Duration::from_millis(1);
    let mut last: Option<SlipState> = None;
    let (mut cycles, mut updates, mut slowed) = (0u64, 0u64, 0u64);
    let start = Instant::now();
    let mut next = start;
    while start.elapsed().as_secs_f64() < seconds {
        // The controller's own work would be here; glance costs one non-blocking poll.
        if let Some(s) = slip.latest()? {
            last = Some(s);
            updates += 1;
        }
        let scale = speed_scale(last.as_ref());
        if scale < 1.0 {
            slowed += 1;
        }
        cycles += 1;
        next += period;
        if let Some(wait) = next.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    println!(
        "{cycles} cycles, {updates} new slip states, speed reduced in {slowed} cycles; last margin {:.3}",
        last.map_or(f64::NAN, |s| s.margin)
    );
    Ok(())
}
