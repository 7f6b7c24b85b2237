//! `glance monitor slip`.

use std::io::Write;
use std::time::Duration;

use anyhow::Context;
use glance_ipc::SlipState;

use crate::Glance;

/// Arguments of `glance monitor slip`.
#[derive(clap::Args, Debug)]
pub struct MonitorSlipArgs {
    /// Stop after this many states (default: until Ctrl-C).
    #[arg(long, short = 'n')]
    pub count: Option<u64>,
    /// One JSON object per line instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Give up when no state arrives for this many seconds.
    #[arg(long, default_value_t = 3.0)]
    pub timeout: f64,
}

fn num(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        serde_json::Value::Null
    }
}

/// One slip state as a JSON object (NaN fields, e.g. the margin of a stale state, are null).
pub fn slip_json(s: &SlipState) -> serde_json::Value {
    serde_json::json!({
        "seq": s.header.seq,
        "stamp_ns": s.header.stamp_ns,
        "source_stamp_ns": s.header.source_stamp_ns,
        "wrench_seq": s.wrench_seq,
        "grasp_seq": s.grasp_seq,
        "f_slip_mean": num(s.f_slip_mean),
        "f_slip_lower": num(s.f_slip_lower),
        "tau_slip_mean": num(s.tau_slip_mean),
        "tau_slip_lower": num(s.tau_slip_lower),
        "f_t": num(s.f_t),
        "tau_n": num(s.tau_n),
        "margin": num(s.margin),
        "mode": s.slip_mode().as_str(),
        "status": s.status.names(),
    })
}

/// Runs `glance monitor slip`.
pub fn run(prefix: &str, args: &MonitorSlipArgs) -> anyhow::Result<()> {
    let glance = Glance::attach(prefix).context("attaching to glance")?;
    let mut sub = glance.slip()?;
    let timeout = Duration::from_secs_f64(args.timeout.max(0.001));
    let mut out = std::io::stdout().lock();
    if !args.json {
        writeln!(
            out,
            "{:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>11}  status",
            "seq", "margin", "f_t N", "f_lb N", "τ_n Nm", "τ_lb Nm", "mode"
        )?;
    }
    let mut n = 0;
    while args.count.is_none_or(|c| n < c) {
        let s = sub.next(timeout)?.with_context(|| {
            format!(
                "no slip state on {} within {:.1} s: is glanced running with --prefix {prefix}?",
                sub.service(),
                args.timeout
            )
        })?;
        if args.json {
            writeln!(out, "{}", slip_json(&s))?;
        } else {
            writeln!(
                out,
                "{:>9} {:>8.3} {:>8.3} {:>8.3} {:>8.4} {:>8.4} {:>11}  {}",
                s.header.seq,
                s.margin,
                s.f_t,
                s.f_slip_lower,
                s.tau_n,
                s.tau_slip_lower,
                s.slip_mode().as_str(),
                s.status.names().join(",")
            )?;
        }
        n += 1;
    }
    Ok(())
}
