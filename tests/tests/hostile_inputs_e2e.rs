//! A buggy or hostile local publisher, end to end: this test publishes NaN, infinite,
//! out-of-range, miscounted and wrong-version messages of every input type of `glanced`
//! (slip and pose), `glance-touchd` and `glance-gated`. Every one must be rejected and counted
//! in the process's health report, none may crash a process, and nothing any process
//! publishes may fail the check a client applies.

mod common;

use std::time::Duration;

use common::{Proc, spawn_glanced, unique_prefix, write_model};
use glance::node::Publication;
use glance_client::{GateClient, Glance, ProcessWatch};
use glance_ipc::qos::Qos;
use glance_ipc::{
    GateStage, GateVerdict, GraspQuery, GraspState, Header, JointState, MAX_CLOUD_POINTS,
    ObjectCloud, ProcessHealth, ProcessKind, RgbdFrame, TactileCell, TactileContacts, WrenchSample,
    leaf,
};
use iceoryx2::prelude::{Node, NodeBuilder, ZeroCopySend, ipc};

/// Publishes each of `bad` (as a mutation of `good`), then one `good`, `gap` apart.
fn publish_all<T: Copy + core::fmt::Debug + ZeroCopySend + 'static>(
    node: &Node<ipc::Service>,
    service: iceoryx2::prelude::ServiceName,
    good: T,
    bad: &[fn(&mut T)],
    gap: Duration,
) {
    let publication = Publication::<ipc::Service, T>::open(node, service).unwrap();
    for mutate in bad {
        let mut m = good;
        mutate(&mut m);
        publication.publish(m).unwrap();
        std::thread::sleep(gap);
    }
    publication.publish(good).unwrap();
    std::thread::sleep(gap);
}

/// Waits until the process's report counts `rejected` on `input`; returns the report.
fn wait_rejected(watch: &mut ProcessWatch, input: &str, rejected: u64) -> ProcessHealth {
    let mut last = None;
    common::wait_for(Duration::from_secs(20), || {
        watch.alive().unwrap();
        let r = *watch.last_report()?;
        last = Some(r);
        r.inputs()
            .iter()
            .any(|i| i.name() == input && i.rejected >= rejected)
            .then_some(r)
    })
    .unwrap_or_else(|| panic!("{input}: {rejected} rejections not reported; last: {last:?}"))
}

fn count_of(report: &ProcessHealth, input: &str) -> (u64, u64) {
    let i = report
        .inputs()
        .iter()
        .find(|i| i.name() == input)
        .unwrap_or_else(|| panic!("no input {input}"));
    (i.received, i.rejected)
}

const H: Header = Header::new(0, 1, 1);

#[test]
fn bad_messages_of_every_input_type_are_rejected_counted_and_crash_nothing() {
    let _serial = common::serial();
    let dir = tempfile::tempdir().unwrap();
    let prefix = unique_prefix("hostile");
    let (model, _) = write_model(dir.path());
    let gate_model =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/gate/gate-model.json");
    let mut glanced = spawn_glanced(&prefix, &model, &["--pose"]);
    let mut touchd = Proc::spawn("glance-touchd", &["--prefix", &prefix]);
    let mut gated = Proc::spawn(
        "glance-gated",
        &["--prefix", &prefix, "--model", gate_model.to_str().unwrap()],
    );
    let glance = Glance::attach(&prefix).unwrap();
    let names = glance.names().clone();
    let mut slip = glance.slip().unwrap();
    let mut stats = glance.slip_stats().unwrap();
    let mut pose = glance.pose().unwrap();
    let mut watches: Vec<ProcessWatch> = ProcessKind::ALL
        .iter()
        .map(|&k| glance.health(k).unwrap())
        .collect();
    for w in &mut watches {
        common::wait_for(Duration::from_secs(30), || w.alive().unwrap().then_some(()))
            .unwrap_or_else(|| panic!("{} reports no health", w.process().name()));
    }
    let node = NodeBuilder::new().create::<ipc::Service>().unwrap();
    let gap = Duration::from_millis(5);

    // Slip loop inputs.
    let wrench = WrenchSample {
        header: H,
        force: [0.0, 1.0, -2.0],
        torque: [0.01, 0.0, 0.0],
    };
    let bad_wrenches: [fn(&mut WrenchSample); 4] = [
        |w| w.force[0] = f64::NAN,
        |w| w.torque[2] = f64::INFINITY,
        |w| w.force[1] = 1e4,
        |w| w.header.schema_version = 99,
    ];
    publish_all(&node, names.wrench(), wrench, &bad_wrenches, gap);
    let grasp = GraspState {
        header: H,
        grasped: 1,
        grip_force: 10.0,
        ..Default::default()
    };
    let bad_grasps: [fn(&mut GraspState); 4] = [
        |g| g.grip_force = f64::NAN,
        |g| g.hand_in_object.orientation = [0.0, 0.0, 0.0, 3.0],
        |g| g.n_extra = 99,
        |g| g.header.schema_version = 0,
    ];
    publish_all(&node, names.grasp(), grasp, &bad_grasps, gap);

    // Pose tracker inputs.
    // The embedded robot's joints (a state for another robot is rejected too).
    let joints = JointState {
        header: H,
        n: glance::model::embedded_robot().dof() as u32,
        ..Default::default()
    };
    let bad_joints: [fn(&mut JointState); 4] = [
        |j| j.position[0] = f64::NAN,
        |j| j.velocity[6] = f64::NEG_INFINITY,
        |j| j.n = 99,
        |j| j.header.schema_version = 2,
    ];
    publish_all(&node, names.joints(), joints, &bad_joints, gap);
    let frames =
        Publication::<ipc::Service, RgbdFrame>::open_with(&node, names.rgbd(), Qos::IMAGE).unwrap();
    let bad_frames: [fn(&mut RgbdFrame); 4] = [
        |f| f.intrinsics.width = 0,
        |f| f.intrinsics.fx = f64::NAN,
        |f| f.depth_scale = f64::INFINITY,
        |f| f.header.schema_version = 3,
    ];
    for mutate in bad_frames {
        frames
            .publish_in_place(|f| {
                f.header = H;
                f.intrinsics = glance::render::PinholeCamera::kinect_640x480().intrinsics();
                f.depth_scale = 0.001;
                mutate(f);
            })
            .unwrap();
        // The tracker takes only the newest frame: give it time to take each.
        std::thread::sleep(Duration::from_millis(300));
    }

    // Touch planning inputs.
    let clouds = Publication::<ipc::Service, ObjectCloud>::open_with(
        &node,
        names.object_cloud(),
        Qos::IMAGE,
    )
    .unwrap();
    let bad_clouds: [fn(&mut ObjectCloud); 4] = [
        |c| c.count = MAX_CLOUD_POINTS as u32 + 1,
        |c| c.eye[1] = f64::NAN,
        |c| c.points[3][2] = f32::INFINITY,
        |c| c.header.schema_version = 5,
    ];
    for mutate in bad_clouds {
        clouds
            .publish_in_place(|c| {
                c.header = H;
                c.count = 10;
                mutate(c);
            })
            .unwrap();
        std::thread::sleep(gap);
    }
    let contacts = TactileContacts {
        header: H,
        count: 1,
        cells: [TactileCell {
            pressure: 0.5,
            ..Default::default()
        }; glance_ipc::MAX_TACTILE_CELLS],
        ..Default::default()
    };
    let bad_contacts: [fn(&mut TactileContacts); 5] = [
        |t| t.count = 10_000,
        |t| t.cells[0].pressure = 2.0,
        |t| t.cells[0].finger = 7,
        |t| t.angle = f64::NAN,
        |t| t.header.schema_version = 9,
    ];
    let tactile =
        Publication::<ipc::Service, TactileContacts>::open(&node, names.tactile()).unwrap();
    for mutate in bad_contacts {
        let mut t = contacts;
        mutate(&mut t);
        tactile.publish(t).unwrap();
        std::thread::sleep(gap);
    }

    // Task gating: each bad query is answered INVALID, a good one gets a verdict.
    let mut client = GateClient::open(&glance).unwrap();
    let mut query = GraspQuery {
        stage: GateStage::PLANNED,
        ..GraspQuery::default()
    };
    query.features.fill(0.1);
    query.features[0] = 0.0;
    let bad_queries: [fn(&mut GraspQuery); 4] = [
        |q| q.task = 7,
        |q| q.stage = 0,
        |q| q.features[2] = f64::NAN,
        |q| q.features[1] = 1e9,
    ];
    for mutate in bad_queries {
        let mut q = query;
        mutate(&mut q);
        let v = client.ask(q, Duration::from_secs(30)).unwrap();
        assert_eq!(v.verdict, GateVerdict::INVALID, "{q:?} → {v:?}");
    }
    let v = client.ask(query, Duration::from_secs(30)).unwrap();
    assert!(matches!(
        v.verdict,
        GateVerdict::ACCEPTED | GateVerdict::REJECTED
    ));

    // Every rejection counted where it happened.
    let [glanced_w, touchd_w, gated_w] = &mut watches[..] else {
        unreachable!()
    };
    for (input, n) in [
        (leaf::WRENCH, 4),
        (leaf::GRASP, 4),
        (leaf::JOINTS, 4),
        (leaf::RGBD, 4),
    ] {
        let r = wait_rejected(glanced_w, input, n);
        let (received, rejected) = count_of(&r, input);
        assert_eq!(rejected, n, "{input}: rejected");
        assert!(
            received > rejected || input == leaf::RGBD,
            "{input}: {received} received"
        );
    }
    for (input, n) in [(leaf::OBJECT_CLOUD, 4), (leaf::TACTILE, 5)] {
        let r = wait_rejected(touchd_w, input, n);
        assert_eq!(count_of(&r, input).1, n, "{input}: rejected");
    }
    let r = wait_rejected(gated_w, leaf::GATE, 4);
    let (received, rejected) = count_of(&r, leaf::GATE);
    // A query unanswered for 250 ms is sent again, so a slow start may add one.
    assert!(
        received >= 5 && rejected == 4,
        "{received} received, {rejected} rejected"
    );

    // Nothing crashed, and nothing published fails a client's check.
    assert!(glanced.is_running() && touchd.is_running() && gated.is_running());
    let stats = common::wait_for(Duration::from_secs(5), || {
        stats
            .next(Duration::from_millis(200))
            .unwrap()
            .filter(|s| s.rejected_samples >= 8)
    })
    .expect("the slip loop's statistics count the rejected samples");
    assert_eq!(stats.rejected_samples, 8);
    assert!(stats.ticks > 0);
    for _ in 0..100 {
        slip.next(Duration::from_millis(10)).unwrap();
    }
    assert_eq!(
        slip.rejected(),
        0,
        "glanced published an invalid slip state"
    );
    while pose.next(Duration::from_millis(10)).unwrap().is_some() {}
    assert_eq!(
        pose.rejected(),
        0,
        "glanced published an invalid pose estimate"
    );
    // Health reports of every process pass the check too (the watches validate them).
    for w in &mut watches {
        assert!(w.alive().unwrap(), "{} died", w.process().name());
    }
}
