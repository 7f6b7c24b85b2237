//! Touch planning end to end: `glance touch explore` drives the simulated hand through five
//! ordered touches of a box via a `glance-touchd` it starts; this test attaches to the shape
//! service as a third process and checks what a user would: the model grows with each touch
//! and its largest variance falls.

mod common;

use std::time::{Duration, Instant};

use common::{bin, unique_prefix};
use glance_client::Glance;
use glance_ipc::{ShapeStatus, ShapeSummary};

#[test]
fn touchd_and_the_simulated_hand_explore_a_box() {
    let _serial = common::serial();
    let prefix = unique_prefix("touch");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("explore");
    // Attach first, so no update is missed (the explore command waits for touchd anyway).
    let glance = Glance::attach(&prefix).unwrap();
    let mut shapes = glance
        .subscribe::<ShapeSummary>(glance.names().touch_shape())
        .unwrap();
    let mut child = std::process::Command::new(bin("glance"))
        .args([
            "--prefix",
            &prefix,
            "touch",
            "explore",
            "--object",
            "box-3",
            "--touches",
            "5",
            "--strategy",
            "ordered",
            "--out",
            out.to_str().unwrap(),
        ])
        .env("RUST_LOG", "warn")
        .stdin(std::process::Stdio::null())
        .spawn()
        .expect("starting glance touch explore");
    let mut seen: Vec<ShapeSummary> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(240);
    let status = loop {
        if let Some(s) = shapes.next(Duration::from_millis(200)).unwrap() {
            seen.push(s);
        }
        if let Some(status) = child.try_wait().unwrap() {
            while let Some(s) = shapes.next(Duration::from_millis(50)).unwrap() {
                seen.push(s);
            }
            break status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("glance touch explore did not finish in time");
        }
    };
    assert!(status.success(), "glance touch explore failed: {status}");
    // One summary per update: the first view and five touches.
    let versions: Vec<u64> = seen.iter().map(|s| s.model_version).collect();
    assert!(seen.len() >= 6, "summaries seen: {versions:?}");
    assert!(versions.windows(2).all(|w| w[1] >= w[0]), "{versions:?}");
    let (first, last) = (seen[0], *seen.last().unwrap());
    assert_eq!(first.touches, 0);
    assert_eq!(last.touches, 5);
    assert!(last.training_points > first.training_points);
    assert!(
        last.max_variance < first.max_variance,
        "max variance {} → {}",
        first.max_variance,
        last.max_variance
    );
    assert_eq!(last.status & ShapeStatus::EMPTY_SURFACE, 0);
    // The box (8 × 6 × 16 cm = 768 cm³) is roughly its size.
    assert!(
        (400e-6..1200e-6).contains(&last.volume),
        "volume {} cm³",
        last.volume * 1e6
    );
    // The outputs a user gets.
    for f in [
        "model.ply",
        "model.obj",
        "model.png",
        "touches.csv",
        "contacts_world.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let table = std::fs::read_to_string(out.join("touches.csv")).unwrap();
    assert_eq!(table.lines().count(), 1 + 6, "{table}");
}

/// `glance-touchd` speaks the protocol directly: bad clouds and contacts are rejected and
/// do not stop it; a good view starts a model, a touch is integrated once the view after it
/// arrives, and each update publishes a shape and an action.
#[test]
fn touchd_rejects_bad_messages_and_integrates_good_ones() {
    use glance::node::Publication;
    use glance_ipc::{Header, ObjectCloud, TactileContacts, TouchAction, qos};
    use glance_sim::touch::objects::paper_object;
    use glance_sim::touch::world::{SceneLayout, TouchWorld};
    use iceoryx2::prelude::ipc;

    let _serial = common::serial();
    let prefix = unique_prefix("touchd");
    let _touchd = common::Proc::spawn("glance-touchd", &["--prefix", &prefix, "--duration", "120"]);
    let glance = Glance::attach(&prefix).unwrap();
    let names = glance.names().clone();
    let clouds = Publication::<ipc::Service, ObjectCloud>::open_with(
        glance.node(),
        names.object_cloud(),
        qos::Qos::IMAGE,
    )
    .unwrap();
    let contacts =
        Publication::<ipc::Service, TactileContacts>::open(glance.node(), names.tactile()).unwrap();
    let mut actions = glance
        .subscribe::<TouchAction>(names.touch_action())
        .unwrap();
    let mut world = TouchWorld::new(paper_object("cyl-1").unwrap(), SceneLayout::default(), 3);
    let eye = world.eye();
    let send_cloud = |points: &[glam::DVec3], after: u32, seq: u64, poison: bool| {
        clouds
            .publish_in_place(|c| {
                c.header = Header::new(seq, seq, seq);
                c.after_touch = after;
                c.eye = eye.to_array();
                c.count = points.len().min(c.points.len()) as u32;
                for (o, p) in c.points.iter_mut().zip(points) {
                    *o = p.as_vec3().to_array();
                }
                if poison {
                    c.points[0][1] = f32::NAN;
                }
            })
            .unwrap();
    };
    let view = world.view();
    // A poisoned view first, then the good one (resent until touchd has attached).
    let deadline = Instant::now() + Duration::from_secs(60);
    let first = loop {
        send_cloud(&view, 0, 0, true);
        send_cloud(&view, 0, 1, false);
        if let Some(a) = actions.next(Duration::from_secs(5)).unwrap() {
            break a;
        }
        assert!(Instant::now() < deadline, "no action from glance-touchd");
    };
    assert_eq!(first.touches, 0);
    assert!(first.model_version >= 1);
    // Drain updates caused by resent views.
    while actions.next(Duration::from_millis(1500)).unwrap().is_some() {}
    let executed = glance::touch::hand::TouchAction {
        angle: first.angle,
        height: first.height,
    };
    let outcome = world.touch(executed, first.axis);
    assert!(
        !outcome.cells.is_empty(),
        "the first touch of cyl-1 found nothing"
    );
    let msg =
        outcome.contacts_message(Header::new(0, 1, 1), 1, first.action_index as i32, executed);
    // Out-of-range pressure: rejected, nothing happens.
    let mut bad = msg;
    bad.cells[0].pressure = 7.0;
    contacts.publish(bad).unwrap();
    send_cloud(&world.view(), 1, 2, false);
    assert!(
        actions.next(Duration::from_secs(3)).unwrap().is_none(),
        "a rejected touch must not update the model"
    );
    // The good touch, and the view after it: one update with one touch.
    contacts.publish(msg).unwrap();
    send_cloud(&world.view(), 1, 3, false);
    let next = actions
        .next(Duration::from_secs(30))
        .unwrap()
        .expect("no update after a good touch");
    assert_eq!(next.touches, 1);
    assert!(next.model_version > first.model_version);
    assert_ne!(
        next.action_index, first.action_index,
        "the tried action was chosen again"
    );
}
