//! The demo's slip phase: one run of the manipulation scenario (grasp, lift, transport, pour
//! until the box rotates in the hand, release), the margin shown live, the first boundary
//! crossing compared with the simulator's true slip.

use std::io::{IsTerminal, Write};
use std::sync::mpsc::Receiver;
use std::time::{Duration, Instant};

use glance_ipc::{SlipMode, SlipState, SlipStatus};

use crate::Subscription;

/// What the slip phase observed.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct SlipSummary {
    /// Slip states received.
    pub states: u64,
    /// States per second.
    pub rate_hz: f64,
    /// Gaps in the slip-state sequence numbers.
    pub sequence_gaps: u64,
    /// States with a fresh margin.
    pub fresh_states: u64,
    /// Smallest margin seen.
    pub min_margin: f64,
    /// Time of the first state beyond the boundary, s after the run started.
    pub first_beyond_s: Option<f64>,
    /// Predicted slip mode at that time.
    pub predicted_mode: Option<String>,
    /// When the simulated object actually slipped (ground truth), s.
    pub true_slip_s: Option<f64>,
    /// How long before the true slip the boundary was crossed, ms.
    pub warning_lead_ms: Option<f64>,
    /// Margin over time: (s, margin) of fresh states, every 10th.
    #[serde(skip)]
    pub trace: Vec<(f64, f64)>,
}

fn bar(margin: f64) -> String {
    let width = 30usize;
    if !margin.is_finite() {
        return format!("[{}]", "?".repeat(width));
    }
    let filled = ((margin.clamp(0.0, 1.0)) * width as f64).round() as usize;
    format!("[{}{}]", "#".repeat(filled), " ".repeat(width - filled))
}

/// Waits for the simulator's next scenario start (its `approach` phase event), then watches
/// slip states for `duration_s`. `events` are the simulator's JSON lines.
pub fn watch(
    slip: &mut Subscription<SlipState>,
    events: &Receiver<serde_json::Value>,
    duration_s: f64,
    plain: bool,
    mut simulator_alive: impl FnMut() -> bool,
) -> anyhow::Result<SlipSummary> {
    // The scenario repeats; a run is watched from its start. Events queued while the other
    // phases ran belong to earlier runs.
    while events.try_recv().is_ok() {}
    let wait_start = Instant::now();
    let t0 = loop {
        if !simulator_alive() {
            anyhow::bail!("the simulator exited before the manipulation started");
        }
        if wait_start.elapsed() > Duration::from_secs(20) {
            anyhow::bail!("no scenario start from the simulator within 20 s");
        }
        match events.recv_timeout(Duration::from_millis(100)) {
            Ok(ev) if ev["event"] == "phase" && ev["phase"] == "approach" => {
                break ev["stamp_ns"].as_u64().unwrap_or(0);
            }
            _ => {}
        }
    };
    // Older states are not this run's.
    while slip.latest()?.is_some() {}
    let live = std::io::stderr().is_terminal() && !plain;
    let mut summary = SlipSummary {
        min_margin: f64::INFINITY,
        ..Default::default()
    };
    let mut last_seq: Option<u64> = None;
    let mut last_draw = Instant::now();
    let mut true_slip_ns = None;
    let mut beyond_ns = None;
    let run_start = Instant::now();
    let rel = |ns: u64| (ns.saturating_sub(t0)) as f64 * 1e-9;
    while run_start.elapsed().as_secs_f64() < duration_s && simulator_alive() {
        for ev in events.try_iter() {
            if ev["event"] == "slip" && true_slip_ns.is_none() {
                true_slip_ns = ev["stamp_ns"].as_u64();
            }
        }
        let Some(s) = slip.next(Duration::from_millis(100))? else {
            continue;
        };
        summary.states += 1;
        if let Some(p) = last_seq
            && s.header.seq != p + 1
        {
            summary.sequence_gaps += 1;
        }
        last_seq = Some(s.header.seq);
        if s.status.is_fresh() {
            summary.fresh_states += 1;
            summary.min_margin = summary.min_margin.min(s.margin);
            if summary.fresh_states.is_multiple_of(10) {
                summary
                    .trace
                    .push((rel(s.header.source_stamp_ns), s.margin));
            }
            if s.status.has(SlipStatus::BEYOND_BOUNDARY) && beyond_ns.is_none() {
                beyond_ns = Some(s.header.source_stamp_ns);
                summary.predicted_mode = Some(s.slip_mode().as_str().to_string());
            }
        }
        if last_draw.elapsed() >= Duration::from_millis(if live { 50 } else { 500 }) {
            last_draw = Instant::now();
            let line = format!(
                "  t {:5.2} s  margin {:>6.3} {}  f_t {:5.2} N  τ_n {:6.4} N·m  {:<11} {}",
                rel(s.header.source_stamp_ns),
                s.margin,
                bar(s.margin),
                s.f_t,
                s.tau_n,
                if s.slip_mode() == SlipMode::Unknown {
                    "-"
                } else {
                    s.slip_mode().as_str()
                },
                s.status.names().join(",")
            );
            if live {
                eprint!("\r{line}\x1b[K");
                let _ = std::io::stderr().flush();
            } else {
                eprintln!("{line}");
            }
        }
    }
    if live {
        eprintln!();
    }
    for ev in events.try_iter() {
        if ev["event"] == "slip" && true_slip_ns.is_none() {
            true_slip_ns = ev["stamp_ns"].as_u64();
        }
    }
    summary.rate_hz = summary.states as f64 / run_start.elapsed().as_secs_f64().max(1e-9);
    summary.first_beyond_s = beyond_ns.map(rel);
    summary.true_slip_s = true_slip_ns.map(rel);
    if let (Some(b), Some(t)) = (beyond_ns, true_slip_ns) {
        summary.warning_lead_ms = Some((t as f64 - b as f64) * 1e-6);
    }
    if !summary.min_margin.is_finite() {
        summary.min_margin = f64::NAN;
    }
    Ok(summary)
}
