//! One hop (publish → subscriber receives) of a `SlipState`, through glance's publication and
//! subscription API, next to bare iceoryx2 with the same payload and QoS, in the same run.
//! Measured as half the round trip to an echo thread; busy-poll and event wake-up.
//!
//! `cargo bench -p glance-benches --bench ipc_hop`

#![allow(missing_docs)] // criterion_group! generates undocumented functions

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use glance::node::Publication;
use glance_client::Glance;
use glance_ipc::{SlipState, qos};
use iceoryx2::prelude::{NodeBuilder, ServiceName, SignalHandlingMode, ipc};

fn name(prefix: &str, leaf: &str) -> ServiceName {
    ServiceName::new(&format!("{prefix}/{leaf}")).unwrap()
}

#[derive(Clone, Copy)]
enum Wait {
    Poll,
    Event,
}

/// Echo with glance's API: `Subscription` in, `Publication` out.
fn glance_echo(prefix: String, wait: Wait, stop: Arc<AtomicBool>, ready: Arc<AtomicBool>) {
    let g = Glance::attach(&prefix).unwrap();
    let mut sub = g.subscribe::<SlipState>(name(&prefix, "ping")).unwrap();
    let pubn =
        Publication::<ipc::Service, SlipState>::open(g.node(), name(&prefix, "pong")).unwrap();
    ready.store(true, Ordering::SeqCst);
    while !stop.load(Ordering::Relaxed) {
        let got = match wait {
            Wait::Poll => sub.latest().unwrap(),
            Wait::Event => sub.next(Duration::from_millis(50)).unwrap(),
        };
        if let Some(s) = got {
            pubn.publish(s).unwrap();
        }
    }
}

/// Echo with bare iceoryx2: the same services and QoS, no glance code.
fn bare_echo(prefix: String, wait: Wait, stop: Arc<AtomicBool>, ready: Arc<AtomicBool>) {
    let node = NodeBuilder::new()
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .unwrap();
    let (ping, pong) = (name(&prefix, "ping"), name(&prefix, "pong"));
    let sub = qos::open_data::<ipc::Service, SlipState>(&node, &ping)
        .unwrap()
        .subscriber_builder()
        .create()
        .unwrap();
    let listener = qos::open_event(&node, &ping)
        .unwrap()
        .listener_builder()
        .create()
        .unwrap();
    let publisher = qos::open_data::<ipc::Service, SlipState>(&node, &pong)
        .unwrap()
        .publisher_builder()
        .create()
        .unwrap();
    let notifier = qos::open_event(&node, &pong)
        .unwrap()
        .notifier_builder()
        .create()
        .unwrap();
    ready.store(true, Ordering::SeqCst);
    while !stop.load(Ordering::Relaxed) {
        if let Wait::Event = wait {
            listener
                .timed_wait(|_| {}, Duration::from_millis(50))
                .unwrap();
        }
        while let Some(s) = sub.receive().unwrap() {
            publisher.send_copy(*s).unwrap();
            if let Wait::Event = wait {
                notifier.notify().unwrap();
            }
        }
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("ipc_hop");
    for (label, wait) in [("busy_poll", Wait::Poll), ("event_wakeup", Wait::Event)] {
        // glance
        let prefix = format!("bench-hop-g-{label}-{}", std::process::id());
        let stop = Arc::new(AtomicBool::new(false));
        let ready = Arc::new(AtomicBool::new(false));
        let echo = {
            let (p, s, r) = (prefix.clone(), stop.clone(), ready.clone());
            std::thread::spawn(move || glance_echo(p, wait, s, r))
        };
        while !ready.load(Ordering::SeqCst) {
            std::thread::yield_now();
        }
        let g = Glance::attach(&prefix).unwrap();
        let mut sub = g.subscribe::<SlipState>(name(&prefix, "pong")).unwrap();
        let pubn =
            Publication::<ipc::Service, SlipState>::open(g.node(), name(&prefix, "ping")).unwrap();
        std::thread::sleep(Duration::from_millis(50));
        group.bench_function(format!("glance/{label}"), |b| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for i in 0..iters {
                    let mut s = SlipState::default();
                    s.header.seq = i;
                    pubn.publish(s).unwrap();
                    loop {
                        let got = match wait {
                            Wait::Poll => sub.latest().unwrap(),
                            Wait::Event => sub.next(Duration::from_secs(1)).unwrap(),
                        };
                        if got.is_some() {
                            break;
                        }
                    }
                }
                start.elapsed() / 2
            })
        });
        stop.store(true, Ordering::SeqCst);
        echo.join().unwrap();

        // bare iceoryx2
        let prefix = format!("bench-hop-b-{label}-{}", std::process::id());
        let stop = Arc::new(AtomicBool::new(false));
        let ready = Arc::new(AtomicBool::new(false));
        let echo = {
            let (p, s, r) = (prefix.clone(), stop.clone(), ready.clone());
            std::thread::spawn(move || bare_echo(p, wait, s, r))
        };
        while !ready.load(Ordering::SeqCst) {
            std::thread::yield_now();
        }
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .unwrap();
        let (ping, pong) = (name(&prefix, "ping"), name(&prefix, "pong"));
        let publisher = qos::open_data::<ipc::Service, SlipState>(&node, &ping)
            .unwrap()
            .publisher_builder()
            .create()
            .unwrap();
        let notifier = qos::open_event(&node, &ping)
            .unwrap()
            .notifier_builder()
            .create()
            .unwrap();
        let sub = qos::open_data::<ipc::Service, SlipState>(&node, &pong)
            .unwrap()
            .subscriber_builder()
            .create()
            .unwrap();
        let listener = qos::open_event(&node, &pong)
            .unwrap()
            .listener_builder()
            .create()
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
        group.bench_function(format!("bare_iceoryx2/{label}"), |b| {
            b.iter_custom(|iters| {
                let start = Instant::now();
                for i in 0..iters {
                    let mut s = SlipState::default();
                    s.header.seq = i;
                    publisher.send_copy(s).unwrap();
                    if let Wait::Event = wait {
                        notifier.notify().unwrap();
                    }
                    loop {
                        if let Wait::Event = wait {
                            listener.timed_wait(|_| {}, Duration::from_secs(1)).unwrap();
                        }
                        if sub.receive().unwrap().is_some() {
                            break;
                        }
                    }
                }
                start.elapsed() / 2
            })
        });
        stop.store(true, Ordering::SeqCst);
        echo.join().unwrap();
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
