//! The `glance-touchd` process: object clouds and tactile contacts in, the next touch and
//! the shape summary out, after every model update. The algorithms are in
//! [`crate::touch`]; this is the IPC shell around an [`Exploration`].
//!
//! Protocol: a cloud with `after_touch = 0` starts a new object. Each touch's contacts are
//! integrated once the view taken after that touch has been registered to the first one
//! (with `touch.register = false`, at once). After each update one [`TouchAction`] and one
//! [`ShapeSummary`] are published, both with the model version.

use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use glam::DVec3;
use glance_ipc::{
    Header, MAX_CATEGORIES, ObjectCloud, ProcessKind, ServiceNames, ShapeStatus, ShapeSummary,
    TactileContacts, TouchAction, TouchActionStatus, TouchStrategy, ZERNIKE_NORMS, leaf, qos,
};
use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode, ipc};
use rand::SeedableRng;
use rand::rngs::SmallRng;

use super::GlanceConfig;
use super::Publication;
use super::health::{HealthBoard, HealthThread, warn_rejected};
use crate::rt::monotonic_ns;
use crate::touch::exploration::Exploration;
use crate::touch::hand::HandModel;
use crate::touch::planner::Strategy;
use crate::touch::references::{ReferenceError, ReferenceLibrary};

/// Errors of the touch daemon.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TouchdError {
    /// The reference library could not be read.
    #[error("touch.references: {0}")]
    References(#[from] ReferenceError),
    /// iceoryx2 failed.
    #[error("glance-touchd, {what}: {message}")]
    Ipc {
        /// What was being done.
        what: &'static str,
        /// The error.
        message: String,
    },
}

/// Counts of one run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TouchdSummary {
    /// Objects started (clouds with `after_touch = 0`).
    pub objects: u64,
    /// Views registered.
    pub registered: u64,
    /// Touches integrated.
    pub touches: u64,
    /// Model updates published.
    pub updates: u64,
    /// Messages rejected by validation.
    pub rejected: u64,
    /// Updates or registrations that failed (logged).
    pub failures: u64,
}

fn ipc_err(what: &'static str) -> impl Fn(String) -> TouchdError {
    move |message| TouchdError::Ipc { what, message }
}

fn cloud_points(c: &ObjectCloud) -> Vec<DVec3> {
    c.points()
        .iter()
        .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
        .collect()
}

/// Runs the touch daemon until `stop` is set.
pub fn run_touchd(
    config: GlanceConfig,
    stop: Arc<AtomicBool>,
) -> Result<TouchdSummary, TouchdError> {
    super::daemon::quiet_iceoryx2_log();
    let names = ServiceNames::new(config.prefix());
    let references = match &config.touch.references {
        Some(p) => Some(ReferenceLibrary::load(p)?),
        None => None,
    };
    let node = NodeBuilder::new()
        .name(&NodeName::new("glance-touchd").map_err(|e| ipc_err("node name")(format!("{e:?}")))?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ipc_err("node")(format!("{e:?}")))?;
    let clouds = qos::open_data_with::<ipc::Service, ObjectCloud>(
        &node,
        &names.object_cloud(),
        qos::Qos::IMAGE,
    )
    .map_err(|e| ipc_err("cloud service")(format!("{e:?}")))?
    .subscriber_builder()
    .create()
    .map_err(|e| ipc_err("cloud subscriber")(format!("{e:?}")))?;
    let contacts = qos::open_data::<ipc::Service, TactileContacts>(&node, &names.tactile())
        .map_err(|e| ipc_err("tactile service")(format!("{e:?}")))?
        .subscriber_builder()
        .create()
        .map_err(|e| ipc_err("tactile subscriber")(format!("{e:?}")))?;
    let actions = Publication::<ipc::Service, TouchAction>::open(&node, names.touch_action())
        .map_err(|e| ipc_err("action service")(e.to_string()))?;
    let shapes = Publication::<ipc::Service, ShapeSummary>::open(&node, names.touch_shape())
        .map_err(|e| ipc_err("shape service")(e.to_string()))?;

    let board = Arc::new(HealthBoard::new(
        ProcessKind::Touchd,
        &[(leaf::OBJECT_CLOUD, 0), (leaf::TACTILE, 0)],
    ));
    let (cloud_input, tactile_input) =
        (board.input(leaf::OBJECT_CLOUD), board.input(leaf::TACTILE));
    let _health =
        HealthThread::start(&names, board).map_err(|e| ipc_err("health thread")(e.to_string()))?;

    let strategy = config.touch.strategy;
    let mut rng = SmallRng::seed_from_u64(config.touch.seed);
    let mut exploration: Option<Exploration> = None;
    let mut registered_through = 0u32;
    // Contacts waiting for the view after their touch: touch → (action, points, stamp).
    let mut pending: BTreeMap<u32, (Option<usize>, Vec<DVec3>, u64)> = BTreeMap::new();
    let mut newest_stamp = 0u64;
    let mut summary = TouchdSummary::default();
    let mut seq = 0u64;
    tracing::info!(strategy = ?strategy, prefix = %config.ipc.prefix, "touch daemon running");
    while !stop.load(Ordering::Relaxed) {
        let mut changed = false;
        while let Ok(Some(sample)) = clouds.receive() {
            let c: &ObjectCloud = &sample;
            if !cloud_input.admit(c) {
                summary.rejected += 1;
                warn_rejected(summary.rejected, "an object cloud", c);
                continue;
            }
            let points = cloud_points(c);
            newest_stamp = newest_stamp.max(c.header.source_stamp_ns);
            if c.after_touch == 0 {
                let eye = DVec3::from_array(c.eye);
                match Exploration::start(
                    &points,
                    eye,
                    HandModel::sdh(),
                    config.touch.exploration.clone(),
                ) {
                    Ok(ex) => {
                        exploration = Some(ex);
                        registered_through = 0;
                        pending.clear();
                        summary.objects += 1;
                        changed = true;
                        tracing::info!(points = points.len(), "new object");
                    }
                    Err(e) => {
                        summary.failures += 1;
                        tracing::warn!("cannot start a model from the cloud: {e}");
                    }
                }
            } else if let Some(ex) = exploration.as_mut() {
                if config.touch.register {
                    match ex.register_view(&points, c.after_touch) {
                        Ok(r) => {
                            summary.registered += 1;
                            tracing::debug!(touch = c.after_touch, rms = r.rms, "view registered");
                        }
                        Err(e) => {
                            summary.failures += 1;
                            tracing::warn!("{e}; keeping the previous registration");
                        }
                    }
                }
                registered_through = registered_through.max(c.after_touch);
            }
        }
        while let Ok(Some(sample)) = contacts.receive() {
            let t: &TactileContacts = &sample;
            if !tactile_input.admit(t) {
                summary.rejected += 1;
                warn_rejected(summary.rejected, "tactile contacts", t);
                continue;
            }
            let points: Vec<DVec3> = t
                .cells()
                .iter()
                .map(|c| {
                    DVec3::new(
                        c.position[0] as f64,
                        c.position[1] as f64,
                        c.position[2] as f64,
                    )
                })
                .collect();
            let action = usize::try_from(t.action_index).ok();
            pending.insert(t.touch, (action, points, t.header.source_stamp_ns));
        }
        if let Some(ex) = exploration.as_mut() {
            let ready: Vec<u32> = pending
                .keys()
                .copied()
                .filter(|&k| !config.touch.register || k <= registered_through)
                .collect();
            for k in ready {
                if let Some((action, points, stamp)) = pending.remove(&k) {
                    match ex.add_touch(action, &points) {
                        Ok(added) => {
                            summary.touches += 1;
                            newest_stamp = newest_stamp.max(stamp);
                            changed = true;
                            tracing::info!(
                                touch = k,
                                cells = points.len(),
                                added,
                                "touch integrated"
                            );
                        }
                        Err(e) => {
                            summary.failures += 1;
                            tracing::warn!("touch {k}: {e}");
                        }
                    }
                }
            }
        }
        let Some(ex) = exploration.as_mut().filter(|_| changed) else {
            std::thread::sleep(Duration::from_millis(2));
            continue;
        };
        let t0 = monotonic_ns();
        let now_header = |seq| Header::new(seq, monotonic_ns(), newest_stamp);
        match ex.update() {
            Ok(_) => {}
            Err(e) => {
                summary.failures += 1;
                tracing::warn!("model update: {e}");
                let shape = ShapeSummary {
                    header: now_header(seq),
                    model_version: ex.model().version(),
                    touches: ex.model().touches() as u32,
                    status: ShapeStatus::EMPTY_SURFACE,
                    ..ShapeSummary::default()
                };
                shapes
                    .publish_valid(shape)
                    .map_err(|e| ipc_err("publishing a shape")(e.to_string()))?;
                seq += 1;
                continue;
            }
        }
        let next = ex.next_touch(strategy, &mut rng);
        let t_update = monotonic_ns() - t0;
        let Some(state) = ex.state() else { continue };
        let d = &state.descriptor;
        let mut shape = ShapeSummary {
            header: now_header(seq),
            model_version: ex.model().version(),
            touches: ex.model().touches() as u32,
            training_points: ex.model().training_points() as u32,
            max_variance: state.max_variance,
            centre: ex.model().centre().to_array(),
            volume: d.volume,
            area: d.area,
            median_curvature: d.median_curvature,
            compute_ns: t_update,
            ..ShapeSummary::default()
        };
        shape.bounds[..3].copy_from_slice(&d.bounds.0.to_array());
        shape.bounds[3..].copy_from_slice(&d.bounds.1.to_array());
        for (o, v) in shape
            .zernike
            .iter_mut()
            .zip(&d.zernike.norms)
            .take(ZERNIKE_NORMS)
        {
            *o = *v;
        }
        if ex.model().is_indefinite() {
            shape.status |= ShapeStatus::INDEFINITE;
        }
        match &references {
            Some(lib) => {
                let scores = lib.scores(d);
                shape.n_categories = scores.len().min(MAX_CATEGORIES) as u32;
                for (o, s) in shape.category_scores.iter_mut().zip(&scores) {
                    *o = *s;
                }
                shape.best_category = scores
                    .iter()
                    .enumerate()
                    .max_by(|a, b| a.1.total_cmp(b.1))
                    .map_or(0, |(i, _)| i as u32);
            }
            None => shape.status |= ShapeStatus::NO_REFERENCES,
        }
        let mut action = TouchAction {
            header: now_header(seq),
            model_version: ex.model().version(),
            strategy: match strategy {
                Strategy::Random => TouchStrategy::RANDOM,
                _ => TouchStrategy::ORDERED,
            },
            touches: ex.model().touches() as u32,
            ..TouchAction::default()
        };
        match next {
            Some(n) => {
                action.action_index = n.index as u32;
                action.angle = n.action.angle;
                action.height = n.action.height;
                action.axis = n.axis;
                action.predicted_variance = n.predicted_variance;
            }
            None => action.status |= TouchActionStatus::EXHAUSTED,
        }
        action.compute_ns = monotonic_ns() - t0;
        // The snapshot is complete before the update is announced.
        if let Some(dir) = &config.touch.snapshot_dir
            && let Err(e) = write_snapshot(dir, ex)
        {
            tracing::warn!("snapshot in {}: {e}", dir.display());
        }
        shapes
            .publish_valid(shape)
            .map_err(|e| ipc_err("publishing a shape")(e.to_string()))?;
        actions
            .publish_valid(action)
            .map_err(|e| ipc_err("publishing an action")(e.to_string()))?;
        summary.updates += 1;
        seq += 1;
        tracing::info!(
            version = ex.model().version(),
            max_variance = state.max_variance,
            next = ?next.map(|n| n.index),
            ms = t_update as f64 * 1e-6,
            "model updated"
        );
    }
    Ok(summary)
}

/// Writes the model's mesh (with vertex variances) and points into `dir`.
fn write_snapshot(dir: &std::path::Path, ex: &Exploration) -> std::io::Result<()> {
    use crate::touch::export::{write_ply, write_points_csv};
    std::fs::create_dir_all(dir)?;
    let Some(state) = ex.state() else {
        return Ok(());
    };
    let var = ex.vertex_variances();
    // Write under a temporary name and rename, so a reader never sees half a file.
    let tmp = dir.join("model.ply.tmp");
    write_ply(&tmp, &state.descriptor.mesh, &var)?;
    std::fs::rename(&tmp, dir.join("model.ply"))?;
    write_points_csv(&dir.join("visual.csv"), ex.model().visual_points())?;
    write_points_csv(&dir.join("tactile.csv"), ex.model().tactile_points())?;
    Ok(())
}
