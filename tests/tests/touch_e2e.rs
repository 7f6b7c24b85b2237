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
