//! Per-sample cost of the slip monitor (paper B, Eq. 10 on the GP lower bounds), and of a
//! whole slip-loop tick with real iceoryx2 shared memory.
//!
//! `cargo bench -p glance-benches --bench slip_monitor`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glance::gp::FitOptions;
use glance::node::{SlipLoop, SlipLoopSettings};
use glance::rt::{LoopRecorder, Tick, monotonic_ns};
use glance::slip::{SensorMount, SlipMonitor};
use glance_client::cli::slip_train::{TauAction, train};
use glance_ipc::{
    GraspState, Header, Pose, RtGrant, ServiceNames, ServicePrefix, WrenchLimits, WrenchSample, qos,
};
use glance_sim::campaign::Campaign;
use iceoryx2::prelude::{NodeBuilder, SignalHandlingMode, ipc};

fn monitor() -> SlipMonitor {
    // The paper's campaign: 14 slides, 10 pushes.
    let runs = Campaign {
        tests: 0,
        ..Campaign::default()
    }
    .run();
    let model = train(&runs, TauAction::Push, &FitOptions::default()).expect("model");
    SlipMonitor::new(model, SensorMount::SIMULATED_HAND)
}

fn bench(c: &mut Criterion) {
    let mut m = monitor();
    let mut x = 0.1;
    c.bench_function("slip_monitor/boundary_and_margin", |b| {
        b.iter(|| {
            // A new grasp position each sample, so nothing is cached.
            x = if x > 0.28 { 0.02 } else { x + 1e-4 };
            let boundary = m.boundary_at(black_box(&[x]));
            black_box(m.evaluate(
                black_box(&[0.3, 2.0, -1.0]),
                black_box(&[0.05, 0.0, 0.01]),
                &boundary,
            ))
        })
    });
    let boundary = m.boundary_at(&[0.12]);
    c.bench_function("slip_monitor/margin_only", |b| {
        b.iter(|| {
            black_box(m.evaluate(
                black_box(&[0.3, 2.0, -1.0]),
                black_box(&[0.05, 0.0, 0.01]),
                &boundary,
            ))
        })
    });

    // A full tick: receive a wrench from shared memory, validate, compute, publish.
    let names = ServiceNames::new(
        ServicePrefix::new(&format!("bench-tick-{}", std::process::id())).unwrap(),
    );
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
    let period_ns = 1_538_462;
    let settings = SlipLoopSettings {
        names: names.clone(),
        period_ns,
        stale_after_ns: 2 * period_ns,
        grasp_timeout_ns: u64::MAX / 4,
        limits: WrenchLimits::default(),
        stats_interval_ns: 1_000_000_000,
        tare_on_grasp: true,
    };
    let mut slip_loop = SlipLoop::new(
        &node,
        settings,
        Some(monitor()),
        LoopRecorder::new(period_ns, RtGrant(0), -1),
    )
    .unwrap();
    let now = monotonic_ns();
    grasp_pub
        .send_copy(GraspState {
            header: Header::new(0, now, now),
            object_id: 1,
            grasped: 1,
            hand_in_object: Pose {
                position: [0.12, 0.0, 0.0],
                orientation: [0.0, 0.0, 0.0, 1.0],
            },
            grip_force: 12.0,
            ..Default::default()
        })
        .unwrap();
    let mut seq = 0;
    c.bench_function("slip_loop/tick_with_ipc", |b| {
        b.iter(|| {
            let now = monotonic_ns();
            wrench_pub
                .send_copy(WrenchSample {
                    header: Header::new(seq, now, now),
                    force: [0.3, 2.0, -1.0],
                    torque: [0.05, 0.0, 0.01],
                })
                .unwrap();
            seq += 1;
            black_box(
                slip_loop
                    .tick(&Tick {
                        deadline_ns: now,
                        woke_ns: now,
                        missed: 0,
                    })
                    .unwrap(),
            )
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
