//! One touch exploration against `glance-touchd`, shared by `glance touch explore` and
//! `glance demo`: publishes the simulated camera's view of the object and each touch's
//! tactile contacts, and waits for the daemon's model update after each.

use std::time::{Duration, Instant};

use anyhow::bail;
use glam::DVec3;
use glance::node::Publication;
use glance_ipc::{
    Header, MAX_CLOUD_POINTS, ObjectCloud, ServiceNames, ServicePrefix, ShapeSummary,
    TactileContacts, TouchAction, qos,
};
use glance_sim::touch::world::TouchWorld;
use iceoryx2::prelude::ipc;

use super::procs::ChildGuard;
use crate::{Glance, Subscription};

/// What one touch did.
#[derive(Debug, Clone)]
pub struct TouchStep {
    /// Touch number (1-based).
    pub touch: u32,
    /// The action executed.
    pub action: TouchAction,
    /// Tactile cells in contact.
    pub cells: usize,
    /// Their positions, world frame.
    pub contacts: Vec<DVec3>,
}

/// A running exploration.
pub struct TouchSession {
    /// The simulated scene.
    pub world: TouchWorld,
    clouds: Publication<ipc::Service, ObjectCloud>,
    contacts: Publication<ipc::Service, TactileContacts>,
    actions: Subscription<TouchAction>,
    shapes: Subscription<ShapeSummary>,
    timeout: Duration,
    seq: u64,
    touches: u32,
    /// The next action glance-touchd proposes.
    pub action: TouchAction,
    /// The latest shape summary.
    pub shape: Option<ShapeSummary>,
}

fn publish_cloud(
    out: &Publication<ipc::Service, ObjectCloud>,
    points: &[DVec3],
    eye: DVec3,
    after_touch: u32,
    seq: u64,
) -> anyhow::Result<()> {
    let stamp = glance::rt::monotonic_ns();
    out.publish_in_place(|c| {
        c.header = Header::new(seq, stamp, stamp);
        c.after_touch = after_touch;
        c.eye = eye.to_array();
        let n = points.len().min(MAX_CLOUD_POINTS);
        c.count = n as u32;
        for (o, p) in c.points.iter_mut().zip(points) {
            *o = p.as_vec3().to_array();
        }
    })?;
    Ok(())
}

impl TouchSession {
    /// Publishes the first view of `world` to the glance-touchd of `prefix` and waits for its
    /// first model. `daemon`, if given, is watched: its exit ends the wait with an error.
    pub fn start(
        glance: &Glance,
        prefix: &str,
        world: TouchWorld,
        timeout: Duration,
        daemon: &mut Option<ChildGuard>,
    ) -> anyhow::Result<Self> {
        let names = ServiceNames::new(ServicePrefix::new(prefix)?);
        let clouds = Publication::<ipc::Service, ObjectCloud>::open_with(
            glance.node(),
            names.object_cloud(),
            qos::Qos::IMAGE,
        )?;
        let contacts =
            Publication::<ipc::Service, TactileContacts>::open(glance.node(), names.tactile())?;
        let actions = glance.subscribe::<TouchAction>(names.touch_action())?;
        let shapes = glance.subscribe::<ShapeSummary>(names.touch_shape())?;
        let mut s = Self {
            world,
            clouds,
            contacts,
            actions,
            shapes,
            timeout,
            seq: 0,
            touches: 0,
            action: TouchAction::default(),
            shape: None,
        };
        let first = s.world.view();
        tracing::info!(points = first.len(), "first view");
        // Publish until the daemon has answered: its subscriber may attach after the first try.
        loop {
            publish_cloud(&s.clouds, &first, s.world.eye(), 0, s.seq)?;
            s.seq += 1;
            match s.wait_update(0, daemon) {
                Ok(()) => return Ok(s),
                Err(e) if s.seq < 3 => tracing::debug!("retrying the first view: {e}"),
                Err(e) => return Err(e),
            }
        }
    }

    /// Waits for the update that integrated `touches` touches.
    fn wait_update(&mut self, touches: u32, daemon: &mut Option<ChildGuard>) -> anyhow::Result<()> {
        let deadline = Instant::now() + self.timeout;
        loop {
            if daemon.as_mut().is_some_and(ChildGuard::has_exited) {
                bail!("glance-touchd exited (see its log above)");
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                bail!(
                    "no model update with {touches} touches from glance-touchd within {:.0} s",
                    self.timeout.as_secs_f64()
                );
            }
            if let Some(a) = self.actions.next(left.min(Duration::from_millis(200)))?
                && a.touches >= touches
            {
                self.action = a;
                if let Some(s) = self.shapes.latest()? {
                    self.shape = Some(s);
                }
                return Ok(());
            }
        }
    }

    /// Touches the object with the proposed action, publishes the contacts and the new view,
    /// and waits for the updated model.
    pub fn touch(&mut self, daemon: &mut Option<ChildGuard>) -> anyhow::Result<TouchStep> {
        let proposed = self.action;
        let executed = glance::touch::hand::TouchAction {
            angle: proposed.angle,
            height: proposed.height,
        };
        let outcome = self.world.touch(executed, proposed.axis);
        self.touches += 1;
        let t = self.touches;
        let stamp = glance::rt::monotonic_ns();
        let msg = outcome.contacts_message(
            Header::new(u64::from(t), stamp, stamp),
            t,
            proposed.action_index as i32,
            executed,
        );
        self.contacts.publish(msg)?;
        let view = self.world.view();
        publish_cloud(&self.clouds, &view, self.world.eye(), t, self.seq)?;
        self.seq += 1;
        self.wait_update(t, daemon)?;
        Ok(TouchStep {
            touch: t,
            action: proposed,
            cells: outcome.cells.len(),
            contacts: outcome
                .cells
                .iter()
                .map(|c| c.position.as_dvec3())
                .collect(),
        })
    }
}
