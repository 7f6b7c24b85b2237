//! A controller's per-cycle read of the newest slip state (`Subscription::latest`) allocates
//! nothing, whether a new state arrived or not — with a real iceoryx2 publisher in the same
//! process.

use glance::node::Publication;
use glance_client::Glance;
use glance_ipc::{Header, SlipState};
use iceoryx2::prelude::ipc;

#[path = "../../daemon/tests/support/counting_alloc.rs"]
mod counting_alloc;

#[test]
fn latest_slip_state_is_read_without_allocating() {
    let prefix = format!("poll-no-alloc-{}", std::process::id());
    let glance = Glance::attach(&prefix).unwrap();
    let publisher =
        Publication::<ipc::Service, SlipState>::open(glance.node(), glance.names().slip()).unwrap();
    let mut slip = glance.slip().unwrap();
    // Warm-up: the first receive may set up the connection to the publisher's segment.
    for seq in 0..4 {
        publisher
            .publish(SlipState {
                header: Header::new(seq, seq, seq),
                ..Default::default()
            })
            .unwrap();
        let _ = slip.latest().unwrap();
    }
    let mut got = 0;
    counting_alloc::reset();
    for seq in 4..1004u64 {
        // Publishing (outside the count) every other cycle: reads with and without news.
        if seq % 2 == 0 {
            publisher
                .publish(SlipState {
                    header: Header::new(seq, seq, seq),
                    margin: 0.5,
                    ..Default::default()
                })
                .unwrap();
        }
        let s = counting_alloc::counted(|| slip.latest().unwrap());
        if let Some(s) = s {
            assert_eq!(s.header.seq, seq);
            got += 1;
        }
    }
    assert_eq!(got, 500);
    assert_eq!(
        counting_alloc::allocations(),
        0,
        "Subscription::latest allocated"
    );
}
