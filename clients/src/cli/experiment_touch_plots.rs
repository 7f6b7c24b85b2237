//! The figures of `glance experiment touch` (paper A, Fig. 3, 4, 5, 7, and accuracy).

use std::path::Path;

use glance::touch::planner::Strategy;
use glance_sim::touch::objects::PAPER_OBJECTS;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::experiment_touch::{Checkpoint, EMBEDDING_TOUCHES, Embedding, Run};

const CLASS_COLOURS: [RGBColor; 3] = [
    RGBColor(40, 90, 200),
    RGBColor(200, 120, 20),
    RGBColor(30, 150, 60),
];

fn span(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo.is_finite() && hi > lo {
        let pad = 0.08 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        (0.0, 1.0)
    }
}

/// Fig. 3: per object, the curvature distance to the all-touch result against touches,
/// ordered (solid) and the mean of the random runs (dashed).
pub fn convergence(
    path: &Path,
    runs: &[Run],
    ordered: &[&Run],
    ts: &[usize],
    distance: fn(&Checkpoint, &Checkpoint) -> f64,
) -> anyhow::Result<()> {
    super::plot::register_font();
    let root = BitMapBackend::new(path, (1500, 640)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 5));
    for (o, area) in panels.iter().enumerate() {
        let reference = ordered[o].last();
        let ord: Vec<(f64, f64)> = ordered[o]
            .checkpoints
            .iter()
            .map(|c| (c.touches as f64, distance(c, reference)))
            .collect();
        let randoms: Vec<&Run> = runs
            .iter()
            .filter(|r| r.object == o && r.strategy == Strategy::Random)
            .collect();
        let rnd: Vec<(f64, f64)> = ts
            .iter()
            .filter(|&&t| t <= ordered[o].last().touches)
            .map(|&t| {
                let v: Vec<f64> = randoms
                    .iter()
                    .map(|r| distance(r.at(t), reference))
                    .collect();
                (t as f64, v.iter().sum::<f64>() / v.len().max(1) as f64)
            })
            .collect();
        let ymax = ord.iter().chain(&rnd).map(|p| p.1).fold(1e-6, f64::max) * 1.1;
        let xmax = ordered[o].last().touches.max(1) as f64;
        let mut chart = ChartBuilder::on(area)
            .caption(PAPER_OBJECTS[o], ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(40)
            .build_cartesian_2d(0.0..xmax, 0.0..ymax)?;
        chart
            .configure_mesh()
            .label_style(("sans-serif", 11))
            .x_desc("touches")
            .draw()?;
        chart.draw_series(LineSeries::new(ord, BLUE.stroke_width(2)))?;
        chart.draw_series(DashedLineSeries::new(rnd, 5, 4, RED.stroke_width(2)))?;
    }
    root.present()?;
    Ok(())
}

/// Fig. 4: 2-D spectral embeddings after 0, 1, 4, 12, 54 touches, one row per descriptor and
/// strategy; colour = category.
pub fn embeddings(
    path: &Path,
    rows: &[(String, Vec<Embedding>)],
    classes: &[usize],
) -> anyhow::Result<()> {
    super::plot::register_font();
    let root = BitMapBackend::new(path, (1500, 300 * rows.len().max(1) as u32)).into_drawing_area();
    root.fill(&WHITE)?;
    let cells = root.split_evenly((rows.len().max(1), EMBEDDING_TOUCHES.len()));
    for (r, (label, embs)) in rows.iter().enumerate() {
        for (c, e) in embs.iter().enumerate() {
            let area = &cells[r * EMBEDDING_TOUCHES.len() + c];
            let (x0, x1) = span(e.points.iter().map(|p| p[0]));
            let (y0, y1) = span(e.points.iter().map(|p| p[1]));
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{label}, {} t. (ARI {:.2})", EMBEDDING_TOUCHES[c], e.ari),
                    ("sans-serif", 13),
                )
                .margin(6)
                .build_cartesian_2d(x0..x1, y0..y1)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .label_style(("sans-serif", 9))
                .draw()?;
            for (o, p) in e.points.iter().enumerate() {
                if !(p[0].is_finite() && p[1].is_finite()) {
                    continue;
                }
                let colour = CLASS_COLOURS[classes[o] % 3];
                chart.draw_series(std::iter::once(Circle::new(
                    (p[0], p[1]),
                    5,
                    colour.filled(),
                )))?;
                chart.draw_series(std::iter::once(Text::new(
                    PAPER_OBJECTS[o],
                    (p[0], p[1]),
                    ("sans-serif", 11).into_font().color(&BLACK),
                )))?;
            }
        }
    }
    root.present()?;
    Ok(())
}

/// Fig. 5: the similarity matrices (curvatures left, Zernike right), white = 0, dark = 1.
pub fn similarity(path: &Path, curvature: &[Vec<f64>], zernike: &[Vec<f64>]) -> anyhow::Result<()> {
    super::plot::register_font();
    let root = BitMapBackend::new(path, (1100, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let halves = root.split_evenly((1, 2));
    for (area, (title, m)) in halves
        .iter()
        .zip([("curvatures", curvature), ("Zernike moments", zernike)])
    {
        let n = m.len();
        let mut chart = ChartBuilder::on(area)
            .caption(format!("similarity: {title}"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(60)
            .y_label_area_size(60)
            .build_cartesian_2d(0..n, 0..n)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(n)
            .y_labels(n)
            .x_label_formatter(&|i| PAPER_OBJECTS.get(*i).copied().unwrap_or("").to_string())
            .y_label_formatter(&|i| PAPER_OBJECTS.get(*i).copied().unwrap_or("").to_string())
            .label_style(("sans-serif", 10))
            .draw()?;
        chart.draw_series(
            (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| {
                    let v = m[i][j].clamp(0.0, 1.0);
                    let g = (255.0 * (1.0 - v)) as u8;
                    Rectangle::new(
                        [(j, n - 1 - i), (j + 1, n - i)],
                        RGBColor(g, g, 255).filled(),
                    )
                }),
        )?;
    }
    root.present()?;
    Ok(())
}

/// Fig. 7: the within/between quotient against touches, ordered (solid) and random (dashed).
pub fn quotient(
    path: &Path,
    ordered: &[(usize, f64)],
    random: &[(usize, f64)],
) -> anyhow::Result<()> {
    super::plot::register_font();
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let pts = |v: &[(usize, f64)]| v.iter().map(|&(t, q)| (t as f64, q)).collect::<Vec<_>>();
    let (y0, y1) = span(ordered.iter().chain(random).map(|p| p.1));
    let xmax = ordered
        .iter()
        .chain(random)
        .map(|p| p.0)
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "within / between category distance (curvatures)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..xmax, y0.min(0.0)..y1)?;
    chart
        .configure_mesh()
        .x_desc("touches")
        .y_desc("quotient")
        .draw()?;
    ordered_and_random(&mut chart, pts(ordered), pts(random))?;
    root.present()?;
    Ok(())
}

/// Chamfer distance and IoU to the true shape against touches (mean over objects).
pub fn accuracy(path: &Path, acc: &[(usize, [f64; 4])]) -> anyhow::Result<()> {
    super::plot::register_font();
    let root = BitMapBackend::new(path, (1200, 480)).into_drawing_area();
    root.fill(&WHITE)?;
    let halves = root.split_evenly((1, 2));
    let xmax = acc.last().map_or(1, |a| a.0).max(1) as f64;
    for (k, (area, title)) in halves
        .iter()
        .zip(["Chamfer distance, mm", "voxel IoU"])
        .enumerate()
    {
        let (i0, i1) = (2 * k, 2 * k + 1);
        let (y0, y1) = span(acc.iter().flat_map(|a| [a.1[i0], a.1[i1]]));
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..xmax, y0..y1)?;
        chart.configure_mesh().x_desc("touches").draw()?;
        ordered_and_random(
            &mut chart,
            acc.iter().map(|a| (a.0 as f64, a.1[i0])).collect(),
            acc.iter().map(|a| (a.0 as f64, a.1[i1])).collect(),
        )?;
    }
    root.present()?;
    Ok(())
}

/// The paper's two curves on one chart: ordered (solid blue), random (dashed red), legend.
fn ordered_and_random<'a>(
    chart: &mut ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ordered: Vec<(f64, f64)>,
    random: Vec<(f64, f64)>,
) -> anyhow::Result<()> {
    chart
        .draw_series(LineSeries::new(ordered, BLUE.stroke_width(2)))?
        .label("ordered")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    chart
        .draw_series(DashedLineSeries::new(random, 6, 4, RED.stroke_width(2)))?
        .label("random (mean)")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED.stroke_width(2)));
    chart
        .configure_series_labels()
        .border_style(BLACK)
        .background_style(WHITE.mix(0.8))
        .draw()?;
    Ok(())
}
