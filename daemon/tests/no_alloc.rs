//! The slip loop allocates nothing of its own per tick after start-up: a counting global
//! allocator watches `SlipLoop::tick` over thousands of ticks with real iceoryx2 shared memory,
//! fresh wrenches, grasp updates, rejected samples and statistics publications.
//!
//! iceoryx2 0.10 itself heap-allocates one 48-byte shared-state object per loaned sample
//! (`Rc::new` in `port/details/chunk_mut_shared_state.rs`, reached from
//! `Publisher::loan_uninit`). The test therefore asserts that the allocations are exactly one
//! per loaned sample: any allocation in glance's ingest, GP prediction, margin, statistics or
//! logging path would break the equality.

use glance::gp::FitOptions;
use glance::node::{SlipLoop, SlipLoopSettings};
use glance::rt::{LoopRecorder, Tick, monotonic_ns};
use glance::slip::{Feature, SensorMount, SlipModel, SlipMonitor, TrainingAction, TrainingExample};
use glance_ipc::{
    GraspState, Header, Pose, RtGrant, ServiceNames, ServicePrefix, WrenchLimits, WrenchSample, qos,
};
use iceoryx2::prelude::{NodeBuilder, SignalHandlingMode, ipc};

#[path = "support/counting_alloc.rs"]
mod counting_alloc;

fn model() -> SlipModel {
    let mut ex = Vec::new();
    for i in 0..14 {
        let x = 0.02 + 0.02 * i as f64;
        ex.push(TrainingExample {
            action: TrainingAction::Slide,
            features: vec![x],
            value: 7.0 + (9.0 * x).sin(),
        });
    }
    for i in 0..10 {
        let x = 0.03 + 0.025 * i as f64;
        ex.push(TrainingExample {
            action: TrainingAction::Push,
            features: vec![x],
            value: 0.1 + 0.02 * (5.0 * x).cos(),
        });
    }
    SlipModel::train(
        vec![Feature::HandX],
        &ex,
        &FitOptions {
            restarts: 2,
            ..FitOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn slip_loop_ticks_allocate_nothing_after_start_up() {
    let prefix = ServicePrefix::new(&format!("noalloc-{}", std::process::id())).unwrap();
    let names = ServiceNames::new(prefix);
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let wrench_pub = qos::open_data::<ipc::Service, WrenchSample>(&node, &names.wrench())
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let grasp_pub = qos::open_data::<ipc::Service, GraspState>(&node, &names.grasp())
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let slip_sub = qos::open_data::<ipc::Service, glance_ipc::SlipState>(&node, &names.slip())
        .unwrap()
        .subscriber_builder()
        .create()
        .unwrap();
    let period_ns = 1_538_462;
    let settings = SlipLoopSettings {
        names: names.clone(),
        period_ns,
        stale_after_ns: 2 * period_ns,
        grasp_timeout_ns: 1_000_000_000,
        limits: WrenchLimits::default(),
        // Publish statistics often, so the counted ticks include many publications.
        stats_interval_ns: 1_000_000,
        tare_on_grasp: true,
    };
    let monitor = SlipMonitor::new(model(), SensorMount::SIMULATED_HAND);
    let mut slip_loop = SlipLoop::new(
        &node,
        settings,
        Some(monitor),
        LoopRecorder::new(period_ns, RtGrant(0), -1),
    )
    .unwrap();

    let mut seq = 0u64;
    let mut run = |ticks: u64, count: bool, slip_loop: &mut SlipLoop<ipc::Service>| {
        for k in 0..ticks {
            let now = monotonic_ns();
            let mut force = [0.0, 1.0 + 0.001 * k as f64, -2.0];
            if k % 50 == 7 {
                force[1] = f64::NAN; // rejected and counted
            }
            let w = WrenchSample {
                header: Header::new(seq, now, now),
                force,
                torque: [0.02, 0.0, 0.0],
            };
            wrench_pub.send_copy(w).unwrap();
            if k % 13 == 0 {
                let g = GraspState {
                    header: Header::new(seq, now, now),
                    object_id: 1,
                    grasped: (k % 26 == 0) as u32 | 1,
                    hand_in_object: Pose {
                        position: [0.05 + 0.0001 * (k % 100) as f64, 0.0, 0.0],
                        orientation: [0.0, 0.0, 0.0, 1.0],
                    },
                    grip_force: 12.0,
                    ..Default::default()
                };
                grasp_pub.send_copy(g).unwrap();
            }
            seq += 1;
            let tick = Tick {
                deadline_ns: now,
                woke_ns: now + 1_000,
                missed: 0,
            };
            let state = if count {
                counting_alloc::counted(|| slip_loop.tick(&tick).unwrap())
            } else {
                slip_loop.tick(&tick).unwrap()
            };
            assert!(state.margin.is_finite() || state.status.0 != 0);
            while slip_sub.receive().unwrap().is_some() {}
        }
    };
    run(300, false, &mut slip_loop); // start-up: connections, first samples
    counting_alloc::reset();
    let loans_before = slip_loop.samples_loaned();
    let start = monotonic_ns();
    run(5_000, true, &mut slip_loop);
    let allocations = counting_alloc::allocations();
    let stats = slip_loop.statistics();
    assert!(
        stats.rejected_samples >= 100,
        "NaN samples were counted: {}",
        stats.rejected_samples
    );
    assert!(
        monotonic_ns() - start > 5_000_000,
        "the counted ticks spanned several statistics intervals"
    );
    let loans = slip_loop.samples_loaned() - loans_before;
    assert!(
        loans > 5_000,
        "statistics were published during the counted ticks ({loans} loans)"
    );
    assert_eq!(
        allocations, loans,
        "{allocations} allocations in 5000 ticks with {loans} iceoryx2 loans"
    );
}
