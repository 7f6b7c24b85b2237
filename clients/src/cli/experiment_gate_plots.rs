//! The figures of `glance experiment gate` (paper D, Fig. 4–6): averaged ROC curves with
//! ±1 sd bands, the learned DAGs, and likelihood maps on the unit sphere and in a 2-D
//! feature space.

use std::path::Path;

use plotters::prelude::*;

/// One averaged ROC curve: true-positive rate mean and sd on an FPR grid.
#[derive(Debug, Clone)]
pub struct RocBand {
    /// Legend label (e.g. `KLR full`).
    pub label: String,
    /// Colour (paper D Fig. 5: red KLR full, pink KLR partial, blue BN full, green BN
    /// partial).
    pub colour: RGBColor,
    /// FPR grid.
    pub fpr: Vec<f64>,
    /// Mean TPR per grid point.
    pub mean: Vec<f64>,
    /// SD of the TPR per grid point.
    pub sd: Vec<f64>,
}

/// Paper D Fig. 5 colours, in the order KLR full, KLR partial, BN full, BN partial.
pub const ROC_COLOURS: [RGBColor; 4] = [
    RGBColor(210, 30, 30),
    RGBColor(240, 130, 190),
    RGBColor(40, 80, 210),
    RGBColor(30, 160, 60),
];

/// Fig. 5: one panel per task with the averaged ROC curves and their ±1 sd bands.
pub fn roc_panels(path: &Path, panels: &[(String, Vec<RocBand>)]) -> anyhow::Result<()> {
    super::plot::register_font();
    let root =
        BitMapBackend::new(path, (480 * panels.len().max(1) as u32, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    for (area, (title, bands)) in root
        .split_evenly((1, panels.len().max(1)))
        .iter()
        .zip(panels)
    {
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc("false positive rate")
            .y_desc("true positive rate")
            .draw()?;
        for b in bands {
            let upper = b
                .fpr
                .iter()
                .zip(b.mean.iter().zip(&b.sd))
                .map(|(&x, (&m, &s))| (x, (m + s).min(1.0)));
            let lower = b
                .fpr
                .iter()
                .zip(b.mean.iter().zip(&b.sd))
                .rev()
                .map(|(&x, (&m, &s))| (x, (m - s).max(0.0)));
            let poly: Vec<(f64, f64)> = upper.chain(lower).collect();
            chart.draw_series(std::iter::once(Polygon::new(
                poly,
                b.colour.mix(0.18).filled(),
            )))?;
        }
        for b in bands {
            let colour = b.colour;
            chart
                .draw_series(LineSeries::new(
                    b.fpr.iter().copied().zip(b.mean.iter().copied()),
                    colour.stroke_width(2),
                ))?
                .label(b.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart.draw_series(LineSeries::new([(0.0, 0.0), (1.0, 1.0)], BLACK.mix(0.3)))?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()?;
    }
    root.present()?;
    Ok(())
}

/// A DAG to draw: node names, parent sets, which nodes are discrete (squares, as in
/// Fig. 4) and which are highlighted (thick border: selected for this task only).
#[derive(Debug, Clone)]
pub struct DagPicture {
    /// Title.
    pub title: String,
    /// Node names.
    pub names: Vec<String>,
    /// Parents of each node.
    pub parents: Vec<Vec<usize>>,
    /// Square (discrete in the paper's sense: task, obcl) or circle.
    pub square: Vec<bool>,
    /// Thick border.
    pub highlight: Vec<bool>,
}

/// Depth of each node (longest path from a root), for a layered layout.
fn layers(parents: &[Vec<usize>]) -> Vec<usize> {
    let n = parents.len();
    let mut depth = vec![0usize; n];
    // Relax n times: enough for any DAG of n nodes (longest path < n arcs).
    for _ in 0..n {
        let mut changed = false;
        for v in 0..n {
            for &p in &parents[v] {
                if depth[p] + 1 > depth[v] && depth[p] + 1 < n {
                    depth[v] = depth[p] + 1;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    depth
}

/// Fig. 4: the DAGs side by side, layered top to bottom by depth.
pub fn dags(path: &Path, pictures: &[DagPicture]) -> anyhow::Result<()> {
    super::plot::register_font();
    let (w, h) = (460i32, 520i32);
    let root = BitMapBackend::new(path, (w as u32 * pictures.len().max(1) as u32, h as u32))
        .into_drawing_area();
    root.fill(&WHITE)?;
    for (area, pic) in root
        .split_evenly((1, pictures.len().max(1)))
        .iter()
        .zip(pictures)
    {
        area.draw(&Text::new(pic.title.clone(), (12, 10), ("sans-serif", 20)))?;
        let depth = layers(&pic.parents);
        let rows = depth.iter().copied().max().unwrap_or(0) + 1;
        let mut pos = vec![(0i32, 0i32); pic.names.len()];
        for d in 0..rows {
            let members: Vec<usize> = (0..pic.names.len()).filter(|&v| depth[v] == d).collect();
            for (k, &v) in members.iter().enumerate() {
                let x = (w as f64 * (k as f64 + 1.0) / (members.len() as f64 + 1.0)) as i32;
                let y = 70 + ((h - 120) as f64 * d as f64 / (rows.max(2) - 1) as f64) as i32;
                pos[v] = (x, y);
            }
        }
        let r = 26i32;
        for (v, ps) in pic.parents.iter().enumerate() {
            for &p in ps {
                let a = (pos[p].0 as f64, pos[p].1 as f64);
                let b = (pos[v].0 as f64, pos[v].1 as f64);
                // An arc spanning more than one layer bends sideways, so it does not run
                // hidden behind the nodes between its ends.
                let bend = if depth[v].abs_diff(depth[p]) > 1 {
                    45.0
                } else {
                    0.0
                };
                let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt().max(1.0);
                let (nx, ny) = (-(b.1 - a.1) / len, (b.0 - a.0) / len);
                let c = ((a.0 + b.0) / 2.0 + nx * bend, (a.1 + b.1) / 2.0 + ny * bend);
                let point = |t: f64| {
                    let u = 1.0 - t;
                    (
                        u * u * a.0 + 2.0 * u * t * c.0 + t * t * b.0,
                        u * u * a.1 + 2.0 * u * t * c.1 + t * t * b.1,
                    )
                };
                let outside = |q: (f64, f64), centre: (f64, f64)| {
                    ((q.0 - centre.0).powi(2) + (q.1 - centre.1).powi(2)).sqrt() > r as f64 + 1.0
                };
                let path: Vec<(f64, f64)> = (0..=40)
                    .map(|i| point(i as f64 / 40.0))
                    .filter(|&q| outside(q, a) && outside(q, b))
                    .collect();
                if path.len() < 2 {
                    continue;
                }
                area.draw(&PathElement::new(
                    path.iter()
                        .map(|q| (q.0 as i32, q.1 as i32))
                        .collect::<Vec<_>>(),
                    BLACK.stroke_width(2),
                ))?;
                let tip = path[path.len() - 1];
                let prev = path[path.len() - 2];
                let l = ((tip.0 - prev.0).powi(2) + (tip.1 - prev.1).powi(2))
                    .sqrt()
                    .max(1e-9);
                let (ux, uy) = ((tip.0 - prev.0) / l, (tip.1 - prev.1) / l);
                let (bx, by) = (tip.0 - ux * 11.0, tip.1 - uy * 11.0);
                let head = vec![
                    (tip.0 as i32, tip.1 as i32),
                    ((bx - uy * 5.0) as i32, (by + ux * 5.0) as i32),
                    ((bx + uy * 5.0) as i32, (by - ux * 5.0) as i32),
                ];
                area.draw(&Polygon::new(head, BLACK.filled()))?;
            }
        }
        for (v, name) in pic.names.iter().enumerate() {
            let (x, y) = pos[v];
            let stroke = if pic.highlight[v] { 4 } else { 1 };
            let fill = RGBColor(235, 240, 250);
            if pic.square[v] {
                area.draw(&Rectangle::new(
                    [(x - r, y - r), (x + r, y + r)],
                    fill.filled(),
                ))?;
                area.draw(&Rectangle::new(
                    [(x - r, y - r), (x + r, y + r)],
                    BLACK.stroke_width(stroke),
                ))?;
            } else {
                area.draw(&Circle::new((x, y), r, fill.filled()))?;
                area.draw(&Circle::new((x, y), r, BLACK.stroke_width(stroke)))?;
            }
            let tw = (name.chars().count() as i32) * 4;
            area.draw(&Text::new(
                name.clone(),
                (x - tw, y - 8),
                ("sans-serif", 15),
            ))?;
        }
    }
    root.present()?;
    Ok(())
}

/// A DAG in Graphviz DOT (squares for discrete nodes, bold borders for highlighted ones).
pub fn dag_dot(pic: &DagPicture) -> String {
    let mut s = format!("digraph \"{}\" {{\n  rankdir=TB;\n", pic.title);
    for (v, name) in pic.names.iter().enumerate() {
        let shape = if pic.square[v] { "box" } else { "ellipse" };
        let pen = if pic.highlight[v] { ", penwidth=3" } else { "" };
        s.push_str(&format!("  \"{name}\" [shape={shape}{pen}];\n"));
    }
    for (v, ps) in pic.parents.iter().enumerate() {
        for &p in ps {
            s.push_str(&format!(
                "  \"{}\" -> \"{}\";\n",
                pic.names[p], pic.names[v]
            ));
        }
    }
    s.push_str("}\n");
    s
}

/// A titled function on the unit sphere (a panel of [`sphere_maps`]).
pub type SpherePanel<'a> = (String, Box<dyn Fn([f64; 3]) -> f64 + 'a>);
/// A titled function on the plane (a panel of [`plane_maps`]).
pub type PlanePanel<'a> = (String, Box<dyn Fn([f64; 2]) -> f64 + 'a>);

/// A grey level for a value in 0…1 (bright = likely, as in Fig. 6).
fn shade(v: f64) -> RGBColor {
    let g = (v.clamp(0.0, 1.0) * 255.0) as u8;
    RGBColor(g, g, g)
}

/// Fig. 6 left: values on the unit sphere, seen from an oblique viewpoint (30° above the
/// horizon), one disc per panel; panels are normalised to a shared maximum in consecutive
/// groups of `group` (e.g. the object classes of one task), so they compare within a group.
pub fn sphere_maps(path: &Path, panels: &[SpherePanel<'_>], group: usize) -> anyhow::Result<()> {
    super::plot::register_font();
    let size = 260i32;
    let root = BitMapBackend::new(
        path,
        (size as u32 * panels.len().max(1) as u32, size as u32 + 30),
    )
    .into_drawing_area();
    root.fill(&WHITE)?;
    let elevation = 30f64.to_radians();
    let (se, ce) = elevation.sin_cos();
    let areas = root.split_evenly((1, panels.len().max(1)));
    let mut panel_values = Vec::with_capacity(panels.len());
    for (area, (title, f)) in areas.iter().zip(panels) {
        area.draw(&Text::new(title.clone(), (8, 4), ("sans-serif", 15)))?;
        let r = (size / 2 - 14) as f64;
        let (cx, cy) = (size as f64 / 2.0, size as f64 / 2.0 + 22.0);
        let mut values = Vec::new();
        for py in 0..size {
            for px in 0..size {
                let u = (px as f64 - cx) / r;
                let w = (cy - py as f64) / r;
                let q = 1.0 - u * u - w * w;
                if q < 0.0 {
                    continue;
                }
                // Screen right = x, up = (0, sin e, cos e), toward the viewer =
                // (0, −cos e, sin e): the visible hemisphere's point in the object frame.
                let t = q.sqrt();
                let d = [u, w * se - t * ce, w * ce + t * se];
                values.push((px, py, f(d)));
            }
        }
        panel_values.push(values);
    }
    let group = group.max(1);
    for (k, values) in panel_values.iter().enumerate() {
        let first = k / group * group;
        let hi = panel_values[first..(first + group).min(panel_values.len())]
            .iter()
            .flat_map(|v| v.iter().map(|p| p.2))
            .fold(0.0f64, f64::max)
            .max(1e-300);
        for &(px, py, v) in values {
            areas[k].draw_pixel((px, py), &shade(v / hi))?;
        }
    }
    root.present()?;
    Ok(())
}

/// Fig. 6 right: a 2-D density map per panel over `[lo, hi]²`, all panels to one maximum.
pub fn plane_maps(
    path: &Path,
    axes: (&str, &str),
    range: ([f64; 2], [f64; 2]),
    panels: &[PlanePanel<'_>],
) -> anyhow::Result<()> {
    super::plot::register_font();
    let size = 260u32;
    let root = BitMapBackend::new(path, (size * panels.len().max(1) as u32, size + 40))
        .into_drawing_area();
    root.fill(&WHITE)?;
    let n = 120usize;
    // One maximum for all panels, found on the same grid first.
    let grid = |f: &dyn Fn([f64; 2]) -> f64| -> f64 {
        let mut hi = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let x = range.0[0] + (i as f64 + 0.5) * (range.0[1] - range.0[0]) / n as f64;
                let y = range.1[0] + (j as f64 + 0.5) * (range.1[1] - range.1[0]) / n as f64;
                hi = hi.max(f([x, y]));
            }
        }
        hi
    };
    let hi = panels
        .iter()
        .map(|(_, f)| grid(f.as_ref()))
        .fold(0.0f64, f64::max)
        .max(1e-300);
    for (area, (title, f)) in root
        .split_evenly((1, panels.len().max(1)))
        .iter()
        .zip(panels)
    {
        let mut chart = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 15))
            .margin(6)
            .x_label_area_size(26)
            .y_label_area_size(34)
            .build_cartesian_2d(range.0[0]..range.0[1], range.1[0]..range.1[1])?;
        chart
            .configure_mesh()
            .x_desc(axes.0)
            .y_desc(axes.1)
            .disable_mesh()
            .draw()?;
        let dx = (range.0[1] - range.0[0]) / n as f64;
        let dy = (range.1[1] - range.1[0]) / n as f64;
        let mut cells = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                let x = range.0[0] + (i as f64 + 0.5) * dx;
                let y = range.1[0] + (j as f64 + 0.5) * dy;
                cells.push((x, y, f([x, y])));
            }
        }
        chart.draw_series(cells.into_iter().map(|(x, y, v)| {
            Rectangle::new(
                [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                shade(v / hi).filled(),
            )
        }))?;
    }
    root.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layers_follow_the_arcs_and_dot_lists_every_arc() {
        let parents = vec![vec![], vec![0], vec![0, 1], vec![]];
        assert_eq!(layers(&parents), vec![0, 1, 2, 0]);
        let pic = DagPicture {
            title: "t".into(),
            names: ["T", "a", "b", "c"].map(String::from).to_vec(),
            parents,
            square: vec![true, false, false, false],
            highlight: vec![false; 4],
        };
        let dot = dag_dot(&pic);
        assert_eq!(dot.matches("->").count(), 3);
        assert!(dot.contains("\"T\" -> \"b\""));
    }
}
