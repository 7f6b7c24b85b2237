//! PNG plots (plotters, bitmap backend, with an embedded DejaVu Sans so no system fonts are
//! needed).

use std::path::Path;
use std::sync::Once;

use anyhow::Context;
use plotters::prelude::*;
use plotters::style::FontStyle;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

/// Registers the embedded font with plotters (once).
pub fn register_font() {
    REGISTER.call_once(|| {
        // The font is embedded and valid; a failure would only lose the text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A GP curve over a 1-D input: x, mean, lower and upper band.
#[derive(Debug, Clone, Default)]
pub struct GpCurve {
    /// Inputs.
    pub x: Vec<f64>,
    /// Means.
    pub mean: Vec<f64>,
    /// Lower band (mean − 2σ).
    pub lower: Vec<f64>,
    /// Upper band (mean + 2σ).
    pub upper: Vec<f64>,
}

/// Writes a plot in the style of paper B, Fig. 10–12: GP mean (solid blue), 2σ bounds (dashed
/// red), training points (green squares), test points (orange triangles).
pub fn gp_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curve: &GpCurve,
    train: &[(f64, f64)],
    test: &[(f64, f64)],
) -> anyhow::Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let all_y = curve
        .lower
        .iter()
        .chain(&curve.upper)
        .chain(train.iter().map(|p| &p.1))
        .chain(test.iter().map(|p| &p.1));
    let (ymin, ymax) = all_y.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(*v), b.max(*v))
    });
    let pad = 0.08 * (ymax - ymin).max(1e-9);
    let (xmin, xmax) = (
        curve.x.first().copied().unwrap_or(0.0),
        curve.x.last().copied().unwrap_or(1.0),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(xmin..xmax, (ymin - pad)..(ymax + pad))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 16))
        .draw()?;
    let line = |ys: &[f64]| {
        curve
            .x
            .iter()
            .copied()
            .zip(ys.iter().copied())
            .collect::<Vec<_>>()
    };
    chart
        .draw_series(LineSeries::new(line(&curve.mean), BLUE.stroke_width(2)))?
        .label("GP mean")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    for (i, band) in [&curve.lower, &curve.upper].into_iter().enumerate() {
        let s = chart.draw_series(DashedLineSeries::new(line(band), 8, 5, RED.stroke_width(2)))?;
        if i == 0 {
            s.label("±2σ")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
        }
    }
    let green = RGBColor(0, 150, 0);
    chart
        .draw_series(train.iter().map(|&(x, y)| {
            EmptyElement::at((x, y)) + Rectangle::new([(-5, -5), (5, 5)], green.filled())
        }))?
        .label("training")
        .legend(move |(x, y)| Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], green.filled()));
    let orange = RGBColor(230, 160, 0);
    chart
        .draw_series(
            test.iter()
                .map(|&(x, y)| TriangleMarker::new((x, y), 8, orange.filled())),
        )?
        .label("test")
        .legend(move |(x, y)| TriangleMarker::new((x + 10, y), 7, orange.filled()));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()?;
    root.present()
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}
