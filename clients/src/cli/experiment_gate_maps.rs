//! Paper D, Fig. 6: likelihood maps of a feature and the task's success given the object
//! class, p(x, T = true | obcl) = p(T = true | obcl) Σ_s p(s | T = true, obcl) · N_s(x), where s runs over
//! the feature's discrete states (mixture components, Eq. 4) and the state posterior comes
//! from the task's network by junction-tree inference.

use std::path::Path;

use glance::task::bn::JunctionTree;
use glance::task::features::{FeatureGroup, FeatureSet};
use glance::task::gate::{Encoder, TaskModel};
use glance::task::select::Gmm;

use super::experiment_gate::TaskResult;
use super::experiment_gate_plots as plots;

/// Object classes by `obcl` code.
const CLASSES: [&str; 2] = ["bottles", "mugs"];

/// p(state | T = true, obcl = class) of the node of `group`, or `None` when the model
/// lacks the group or the evidence is impossible.
fn state_posterior(
    model: &TaskModel,
    group: FeatureGroup,
    class: usize,
) -> Option<(Vec<f64>, &Gmm)> {
    let node = model.variables.iter().position(|v| v.group == group)? + 1;
    let Encoder::Continuous { discretiser, .. } = &model.variables[node - 1].encoder else {
        return None;
    };
    let obcl = model
        .variables
        .iter()
        .position(|v| v.group == FeatureGroup::Obcl)?
        + 1;
    let Encoder::Categorical { values } = &model.variables[obcl - 1].encoder else {
        return None;
    };
    let state = values.iter().position(|&v| v == class as f64)?;
    let mut jt = JunctionTree::new(&model.network).ok()?;
    let mut post = vec![0.0; model.network.cardinality(node)];
    jt.posterior(&[(0, 1), (obcl, state)], node, &mut post)
        .ok()?;
    // Weighted by p(T = true | obcl), so a class that never serves the task is dark.
    let mut task = [0.0; 2];
    jt.posterior(&[(obcl, state)], 0, &mut task).ok()?;
    for p in &mut post {
        *p *= task[1];
    }
    Some((post, discretiser.gmm()))
}

/// Σ_s post[s] · N_s(x), with N_s(x) = r_s(x) p(x) / w_s from the mixture.
fn density(gmm: &Gmm, post: &[f64], x: &[f64]) -> f64 {
    let (Ok(r), Ok(log_p)) = (gmm.responsibilities(x), gmm.log_density(x)) else {
        return 0.0;
    };
    let w = gmm.weights();
    let p = log_p.exp();
    post.iter()
        .zip(r.iter().zip(&w))
        .map(|(q, (r, w))| if *w > 0.0 { q * r * p / w } else { 0.0 })
        .sum()
}

/// Writes `npos_maps.png` (the unit sphere, per task and class) and
/// `haptic_<task>.png` (the task's first selected haptic group, its first two low-D
/// coordinates, the others at the data mean).
pub fn likelihood_maps(out: &Path, results: &[TaskResult]) -> anyhow::Result<()> {
    let mut sphere: Vec<plots::SpherePanel<'_>> = Vec::new();
    for r in results {
        for (c, name) in CLASSES.iter().enumerate() {
            let title = format!("{}, {name}", r.task.title());
            match state_posterior(&r.model, FeatureGroup::Npos, c) {
                Some((post, gmm)) => {
                    sphere.push((title, Box::new(move |d| density(gmm, &post, &d))))
                }
                None => sphere.push((format!("{title}: –"), Box::new(|_| 0.0))),
            }
        }
    }
    plots::sphere_maps(&out.join("npos_maps.png"), &sphere, CLASSES.len())?;

    for r in results {
        let Some(h) = r
            .model
            .variables
            .iter()
            .map(|v| v.group)
            .find(|g| g.set() == FeatureSet::H)
        else {
            continue;
        };
        let d = r.representation.dim(h);
        let values = &r.representation.values[&h];
        let n = (values.len() / d.max(1)).max(1);
        let mean: Vec<f64> = (0..d)
            .map(|k| values.iter().skip(k).step_by(d).sum::<f64>() / n as f64)
            .collect();
        let span = |k: usize| {
            let (lo, hi) = values
                .iter()
                .skip(k)
                .step_by(d)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                    (a.min(v), b.max(v))
                });
            if hi > lo {
                [lo, hi]
            } else {
                [lo - 1.0, lo + 1.0]
            }
        };
        let range = (span(0), if d > 1 { span(1) } else { [0.0, 1.0] });
        let mut panels: Vec<plots::PlanePanel<'_>> = Vec::new();
        for (c, name) in CLASSES.iter().enumerate() {
            let title = format!("p({}, {} | {name})", h.name(), r.task.title());
            if let Some((post, gmm)) = state_posterior(&r.model, h, c) {
                let mean = mean.clone();
                panels.push((
                    title,
                    Box::new(move |p| {
                        let mut x = mean.clone();
                        x[0] = p[0];
                        if d > 1 {
                            x[1] = p[1];
                        }
                        density(gmm, &post, &x)
                    }),
                ));
            }
        }
        let file = out.join(format!("haptic_{}.png", r.task.column()));
        plots::plane_maps(
            &file,
            (&format!("{} 1", h.name()), &format!("{} 2", h.name())),
            range,
            &panels,
        )?;
    }
    Ok(())
}
