//! Process faults end to end, with real processes: `kill -9` each glance process while the
//! system streams. A client sees the loss within 100 ms (health reports stop), the others keep
//! running, iceoryx2's dead-node detection removes the dead process's resources when the
//! replacement starts, and the replacement is picked up by the same client ports, with no
//! re-attach and nothing else restarted.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{Proc, spawn_glanced, unique_prefix, write_model};
use glance::task::features::FeatureGroup;
use glance_client::{GateClient, Glance, ProcessWatch};
use glance_ipc::health::HEALTH_STALE_NS;
use glance_ipc::{GateVerdict, GraspQuery, ProcessKind};
use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::{CallbackProgression, Node, NodeState, ipc};

/// How long after a `kill -9` a client may take to mark the process STALE: the health period
/// makes it at most 100 ms after the last report; 20 ms more for the scheduling of a loaded
/// two-core machine (the test polls every millisecond).
const DETECT_LIMIT: Duration = Duration::from_millis(HEALTH_STALE_NS / 1_000_000 + 20);

/// Polls `watch` until `alive()` equals `want`; the time it took.
fn until_alive(watch: &mut ProcessWatch, want: bool, timeout: Duration) -> Option<Duration> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        if watch.alive().unwrap() == want {
            return Some(start.elapsed());
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    None
}

/// Nodes of this machine in state Dead whose name starts with `name`.
fn dead_nodes(name: &str) -> usize {
    let mut n = 0;
    Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = &state
            && view
                .details()
                .as_ref()
                .is_some_and(|d| d.name().as_str().starts_with(name))
        {
            n += 1;
        }
        CallbackProgression::Continue
    })
    .unwrap();
    n
}

#[test]
fn kill_9_of_glanced_is_seen_within_100_ms_cleaned_up_and_a_restart_is_picked_up() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("fault-glanced");
    let (model, _) = write_model(dir.path());
    let mut daemon = spawn_glanced(&prefix, &model, &[]);
    let mut sim = Proc::spawn(
        "glance-sim",
        &["--prefix", &prefix, "--scenario", "hold", "--no-noise"],
    );
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    let mut watch = glance.health(ProcessKind::Glanced).unwrap();
    until_alive(&mut watch, true, Duration::from_secs(20)).expect("glanced reports health");
    common::fresh_slip(&mut slip).expect("fresh slip states");
    let first_pid = watch.last_report().unwrap().pid;
    assert_eq!(first_pid as i32, daemon.pid());

    daemon.kill9();
    let detected = until_alive(&mut watch, false, Duration::from_secs(2)).expect("seen dead");
    assert!(
        detected <= DETECT_LIMIT,
        "glanced's death seen after {detected:?}"
    );
    // Its slip states stopped: what is queued is old, then nothing, and the stream is STALE
    // by two slip periods.
    while slip.latest().unwrap().is_some() {}
    std::thread::sleep(Duration::from_millis(10));
    assert_eq!(slip.latest().unwrap(), None);
    assert!(slip.is_stale(Duration::from_micros(2 * 1_538)));
    assert!(sim.is_running(), "the simulator must outlive glanced");
    assert!(
        dead_nodes("glanced") >= 1,
        "the killed daemon's nodes are dead"
    );

    // The replacement cleans up the dead nodes and is picked up by the same subscriptions.
    let daemon = spawn_glanced(&prefix, &model, &[]);
    until_alive(&mut watch, true, Duration::from_secs(20)).expect("the restart reports health");
    let s = common::fresh_slip(&mut slip).expect("fresh slip states from the restarted daemon");
    assert!(s.status.is_fresh());
    assert_eq!(watch.last_report().unwrap().pid as i32, daemon.pid());
    assert_eq!(
        dead_nodes("glanced"),
        0,
        "dead-node resources were cleaned up"
    );
    assert_eq!(slip.rejected(), 0);
    assert!(sim.is_running());
}

#[test]
fn kill_9_of_touchd_and_gated_is_seen_within_100_ms_and_restarts_are_picked_up() {
    let _serial = common::serial();
    let prefix = unique_prefix("fault-services");
    let gate_model = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/gate/gate-model.json");
    let gate_args = [
        "--prefix",
        prefix.as_str(),
        "--model",
        gate_model.to_str().unwrap(),
    ];
    let mut gated = Proc::spawn("glance-gated", &gate_args);
    let mut touchd = Proc::spawn("glance-touchd", &["--prefix", &prefix]);
    let glance = Glance::attach(&prefix).unwrap();
    let mut gate_watch = glance.health(ProcessKind::Gated).unwrap();
    let mut touch_watch = glance.health(ProcessKind::Touchd).unwrap();
    let mut client = GateClient::open(&glance).unwrap();
    let mut query = GraspQuery::default();
    query.features.fill(0.1);
    query.features[FeatureGroup::Obcl.range().start] = 0.0;
    let answered = |client: &mut GateClient, timeout| {
        client.ask(query, timeout).map(|v| {
            assert!(
                v.verdict == GateVerdict::ACCEPTED || v.verdict == GateVerdict::REJECTED,
                "{v:?}"
            );
        })
    };
    answered(&mut client, Duration::from_secs(30)).expect("a verdict");
    until_alive(&mut gate_watch, true, Duration::from_secs(20)).expect("gated health");
    until_alive(&mut touch_watch, true, Duration::from_secs(20)).expect("touchd health");

    for (kind, watch, proc) in [
        (ProcessKind::Gated, &mut gate_watch, &mut gated),
        (ProcessKind::Touchd, &mut touch_watch, &mut touchd),
    ] {
        proc.kill9();
        let detected = until_alive(watch, false, Duration::from_secs(2)).expect("seen dead");
        assert!(
            detected <= DETECT_LIMIT,
            "{}: seen after {detected:?}",
            kind.name()
        );
    }
    // Nobody answers now: the client says so within its timeout instead of hanging.
    assert!(answered(&mut client, Duration::from_millis(200)).is_err());

    let gated = Proc::spawn("glance-gated", &gate_args);
    let touchd = Proc::spawn("glance-touchd", &["--prefix", &prefix]);
    // The same client and watches, no re-attach.
    answered(&mut client, Duration::from_secs(30)).expect("a verdict from the restarted gate");
    until_alive(&mut gate_watch, true, Duration::from_secs(20)).expect("gated back");
    until_alive(&mut touch_watch, true, Duration::from_secs(20)).expect("touchd back");
    assert_eq!(gate_watch.last_report().unwrap().pid as i32, gated.pid());
    assert_eq!(touch_watch.last_report().unwrap().pid as i32, touchd.pid());
    assert_eq!(dead_nodes("glance-gated"), 0);
    assert_eq!(dead_nodes("glance-touchd"), 0);
}

#[test]
fn a_client_that_never_reads_slows_nothing_and_its_overflow_is_counted() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("fault-slow");
    let (model, _) = write_model(dir.path());
    let _daemon = spawn_glanced(&prefix, &model, &[]);
    let _sim = Proc::spawn(
        "glance-sim",
        &["--prefix", &prefix, "--scenario", "hold", "--no-noise"],
    );
    let glance = Glance::attach(&prefix).unwrap();
    let mut slip = glance.slip().unwrap();
    common::fresh_slip(&mut slip).expect("fresh slip states");
    // A client that subscribes to the slip state and the wrench stream and never reads.
    let lazy = Glance::attach(&prefix).unwrap();
    let lazy_slip = lazy.slip().unwrap();
    let lazy_wrench = lazy
        .subscribe::<glance_ipc::WrenchSample>(lazy.names().wrench())
        .unwrap();
    // Meanwhile the slip states keep coming at the loop's rate to a reader that keeps up.
    while slip.latest().unwrap().is_some() {}
    let start = Instant::now();
    let mut first = None;
    let mut last = None;
    while start.elapsed() < Duration::from_secs(2) {
        if let Some(s) = slip.next(Duration::from_millis(20)).unwrap() {
            first.get_or_insert(s.header.seq);
            last = Some(s.header.seq);
        }
    }
    let published = last.unwrap() - first.unwrap();
    let rate = published as f64 / start.elapsed().as_secs_f64();
    assert!(
        rate > 600.0,
        "slip states at {rate:.0} Hz with a lazy client attached"
    );
    // The lazy client's queue overflowed: the publisher overwrote the oldest samples (it
    // never waited), and the client's first reads count what it lost.
    let queued = take(&lazy_slip);
    assert!(
        queued > 0 && queued < published,
        "{queued} of {published} were queued"
    );
    // 64 samples of buffer are 100 ms at 650 Hz: wait longer, and the queue overflows.
    std::thread::sleep(Duration::from_millis(250));
    take(&lazy_slip);
    assert!(lazy_slip.missed() > 0, "the overflow is counted");
    take(&lazy_wrench);
    std::thread::sleep(Duration::from_millis(250));
    take(&lazy_wrench);
    assert!(lazy_wrench.missed() > 0);
}

/// Takes every queued sample of `s`; how many.
fn take<T: core::fmt::Debug + iceoryx2::prelude::ZeroCopySend + glance_ipc::Validate>(
    s: &glance_client::Subscription<T>,
) -> u64 {
    let mut n = 0;
    while s.poll_with(|_| ()).unwrap().is_some() {
        n += 1;
    }
    n
}
