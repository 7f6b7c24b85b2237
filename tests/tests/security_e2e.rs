//! Security end to end: the shared memory and files glance's processes create are the
//! owner's alone, and a service prefix keeps two instances on one machine apart.
//! The trust model is in `docs/security.md`.

mod common;

use std::collections::BTreeMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::Duration;

use common::{Proc, spawn_glanced, unique_prefix, write_model};
use glance_client::Glance;

/// Mode bits of every entry below `dir` (and `dir`), by path.
fn modes(dir: &Path, out: &mut BTreeMap<PathBuf, (u32, bool)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let Ok(m) = e.metadata() else { continue };
        out.insert(e.path(), (m.permissions().mode() & 0o7777, m.is_dir()));
        if m.is_dir() {
            modes(&e.path(), out);
        }
    }
}

fn snapshot() -> BTreeMap<PathBuf, (u32, bool)> {
    let mut m = BTreeMap::new();
    modes(Path::new("/dev/shm"), &mut m);
    modes(Path::new("/tmp/iceoryx2"), &mut m);
    m
}

#[test]
fn shared_memory_and_files_of_glance_are_owner_only() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("perm");
    let (model, _) = write_model(dir.path());
    let before = snapshot();
    let _daemon = spawn_glanced(&prefix, &model, &[]);
    let _sim = Proc::spawn("glance-sim", &["--prefix", &prefix, "--scenario", "hold"]);
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    common::fresh_slip(&mut slip).expect("fresh slip states");
    let after = snapshot();
    let mut checked = 0;
    for (path, (mode, is_dir)) in &after {
        if before.contains_key(path) {
            continue;
        }
        checked += 1;
        if *is_dir {
            // iceoryx2's node folders: group may list them (0750), nobody else; the files in
            // them are the owner's alone.
            assert_eq!(mode & 0o007, 0, "{} is {mode:o}", path.display());
        } else {
            assert_eq!(mode & 0o077, 0, "{} is {mode:o}", path.display());
        }
    }
    assert!(
        checked >= 10,
        "only {checked} new entries: did the services start?"
    );
}

#[test]
fn a_prefix_keeps_two_instances_apart() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (unique_prefix("inst-a"), unique_prefix("inst-b"));
    let (model, _) = write_model(dir.path());
    let m = model.to_str().unwrap();
    let _daemon_a = Proc::spawn("glanced", &["--prefix", &a, "--model", m, "--no-rt"]);
    let _daemon_b = Proc::spawn("glanced", &["--prefix", &b, "--model", m, "--no-rt"]);
    // Only instance A has a simulator.
    let _sim = Proc::spawn("glance-sim", &["--prefix", &a, "--scenario", "hold"]);
    let (ga, gb) = (Glance::attach(&a).unwrap(), Glance::attach(&b).unwrap());
    let (mut sa, mut sb) = (ga.slip().unwrap(), gb.slip().unwrap());
    common::fresh_slip(&mut sa).expect("instance A is fed by its simulator");
    // Instance B runs, but nothing of A's simulator reaches it.
    let mut states = 0;
    for _ in 0..200 {
        if let Some(s) = sb.next(Duration::from_millis(20)).unwrap() {
            states += 1;
            assert!(
                s.status.has(glance_ipc::SlipStatus::STALE_WRENCH),
                "B saw a wrench: {s:?}"
            );
        }
    }
    assert!(states > 0, "instance B publishes");
}
