//! The demo's report: `report.md`, one PNG with a panel per capability, and a printed summary.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use super::DemoSummary;
use crate::cli::plot::register_font;

pub(crate) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

pub(crate) fn range(v: impl Iterator<Item = f64>, floor: f64) -> (f64, f64) {
    let (lo, hi) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = 0.08 * (hi - lo).max(floor);
    (lo - pad, hi + pad)
}

fn line_panel(
    area: &Area,
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
    marker: Option<f64>,
) -> anyhow::Result<()> {
    let (x0, x1) = range(points.iter().map(|p| p.0), 1.0);
    let (y0, y1) = range(points.iter().map(|p| p.1), 0.1);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(
        points
            .iter()
            .map(|&(x, y)| Circle::new((x, y), 2, BLUE.filled())),
    )?;
    if let Some(m) = marker {
        chart.draw_series(LineSeries::new([(m, y0), (m, y1)], RED.stroke_width(2)))?;
    }
    Ok(())
}

fn plot(path: &Path, s: &DemoSummary) -> anyhow::Result<()> {
    let slip = &s.slip;
    register_font();
    let root = BitMapBackend::new(path, (1400, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 2));
    let pose: Vec<(f64, f64)> = s
        .pose
        .samples
        .iter()
        .filter(|p| p.converged)
        .map(|p| (p.t, p.error_mm))
        .collect();
    line_panel(
        &panels[0],
        "robot pose: camera position error (converged estimates)",
        "time, s",
        "error, mm",
        &pose,
        None,
    )?;
    let touch: Vec<(f64, f64)> = s
        .touch
        .max_variance
        .iter()
        .enumerate()
        .map(|(i, v)| (i as f64, *v))
        .collect();
    line_panel(
        &panels[1],
        &format!("touch: {} — largest posterior variance", s.touch.object),
        "touches",
        "max variance",
        &touch,
        None,
    )?;
    let gate: Vec<(f64, f64)> = s
        .gate
        .steps
        .iter()
        .filter_map(|g| {
            g.p_executed
                .or(g.p_planned)
                .map(|p| (g.hypothesis as f64, p))
        })
        .collect();
    line_panel(
        &panels[2],
        &format!("gate: p(success) per hypothesis ({})", s.gate.task),
        "hypothesis",
        "p(success), last stage judged",
        &gate,
        None,
    )?;
    line_panel(
        &panels[3],
        "slip: margin during lift and pour (red: true slip)",
        "time in the run, s",
        "margin",
        &slip.trace,
        slip.true_slip_s,
    )?;
    root.present()?;
    Ok(())
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or("—".into(), |v| format!("{v:.2} {unit}"))
}

/// Writes `report.md` and `demo.png` into `out`.
pub fn write(out: &Path, s: &DemoSummary) -> anyhow::Result<()> {
    plot(&out.join("demo.png"), s)?;
    let mut md = String::new();
    let _ = writeln!(md, "# glance demo\n");
    let _ = writeln!(
        md,
        "Prefix `{}`, {:.0} s, every process on the embedded robot and the simulator.\n",
        s.prefix, s.seconds
    );
    let _ = writeln!(md, "![panels](demo.png)\n");
    let _ = writeln!(md, "| capability | result |\n|---|---|");
    let _ = writeln!(
        md,
        "| robot pose (VVS, whole run) | {} estimates, {} converged; median error {:.1} mm, {:.2}° |",
        s.pose.estimates, s.pose.converged, s.pose.median_error_mm, s.pose.median_error_deg
    );
    let _ = writeln!(
        md,
        "| touch planning | {}: {} after {} touches ({}; truly {}) |",
        s.touch.object,
        s.touch.category.as_deref().unwrap_or("?"),
        s.touch.touches,
        if s.touch.clear { "clear" } else { "not clear" },
        s.touch.true_category
    );
    let passed = s.gate.steps.last().filter(|g| g.passed);
    let _ = writeln!(
        md,
        "| task gating | {} for {}: {} hypotheses, {} |",
        s.gate.object,
        s.gate.task,
        s.gate.steps.len(),
        match passed {
            Some(g) => format!(
                "#{} passed both guards (PLANNED {:.3}, EXECUTED {:.3}); simulated task {}",
                g.hypothesis,
                g.p_planned.unwrap_or(f64::NAN),
                g.p_executed.unwrap_or(f64::NAN),
                if g.would_succeed == Some(true) {
                    "succeeded"
                } else {
                    "failed"
                }
            ),
            None => "none passed".into(),
        }
    );
    let _ = writeln!(
        md,
        "| slip boundary | {} states at {:.0} Hz, {} gaps; smallest margin {:.3}; boundary crossed at {} ({}), object slipped at {}: {} of warning |",
        s.slip.states,
        s.slip.rate_hz,
        s.slip.sequence_gaps,
        s.slip.min_margin,
        opt(s.slip.first_beyond_s, "s"),
        s.slip.predicted_mode.as_deref().unwrap_or("-"),
        opt(s.slip.true_slip_s, "s"),
        opt(s.slip.warning_lead_ms, "ms")
    );
    if let Some(r) = &s.recording {
        let total: u64 = r.streams.values().map(|x| x.written).sum();
        let _ = writeln!(
            md,
            "| recording | `demo.mcap`: {total} messages, {:.1} MB, {} lost |",
            r.file_bytes as f64 / 1e6,
            r.lost()
        );
    }
    let _ = writeln!(
        md,
        "| clean-up | {} |",
        if s.leftover_services == 0 {
            "all processes stopped, no services left".to_string()
        } else {
            format!("{} services left behind", s.leftover_services)
        }
    );
    let _ = writeln!(md, "\n## Gating steps\n");
    for g in &s.gate.steps {
        let _ = writeln!(md, "- {}", g.describe_plain());
    }
    std::fs::write(out.join("report.md"), md)?;
    Ok(())
}

/// Prints the summary.
pub fn print(out: &Path, s: &DemoSummary) {
    println!(
        "glance demo ({:.0} s): report in {}",
        s.seconds,
        out.join("report.md").display()
    );
    println!(
        "  robot pose      {} estimates, {} converged, median error {:.1} mm / {:.2}°",
        s.pose.estimates, s.pose.converged, s.pose.median_error_mm, s.pose.median_error_deg
    );
    println!(
        "  touch           {}: {} after {} touches ({}; truly {})",
        s.touch.object,
        s.touch.category.as_deref().unwrap_or("?"),
        s.touch.touches,
        if s.touch.clear { "clear" } else { "not clear" },
        s.touch.true_category
    );
    println!(
        "  task gating     {} hypotheses, {}",
        s.gate.steps.len(),
        if s.gate.passed {
            "one passed both guards"
        } else {
            "none passed"
        }
    );
    println!(
        "  slip states     {} at {:.0} Hz, {} sequence gaps, {} fresh",
        s.slip.states, s.slip.rate_hz, s.slip.sequence_gaps, s.slip.fresh_states
    );
    println!("  smallest margin {:.3}", s.slip.min_margin);
    match (s.slip.first_beyond_s, s.slip.true_slip_s) {
        (Some(b), Some(t)) => println!(
            "  boundary crossed at {b:.2} s (predicted mode: {}), object slipped at {t:.2} s: {:.0} ms of warning",
            s.slip.predicted_mode.as_deref().unwrap_or("-"),
            s.slip.warning_lead_ms.unwrap_or(0.0)
        ),
        (Some(b), None) => println!("  boundary crossed at {b:.2} s; the object did not slip"),
        (None, Some(t)) => println!("  the object slipped at {t:.2} s WITHOUT a warning"),
        (None, None) => println!("  the boundary was not crossed and the object did not slip"),
    }
    if let Some(r) = &s.recording {
        println!(
            "  recording       {}: {:.1} MB, {} lost",
            r.file,
            r.file_bytes as f64 / 1e6,
            r.lost()
        );
    }
    println!(
        "  clean-up        {}",
        if s.leftover_services == 0 {
            "all processes stopped, no services left".to_string()
        } else {
            format!("{} services left behind!", s.leftover_services)
        }
    );
}
