//! The exported functions, called as a C program would, against a real iceoryx2 publisher of
//! `glance_ipc::SlipState` (opened with glance's QoS, as glanced opens it) in this process.

use std::ffi::{CStr, c_char};
use std::ptr;
use std::time::{Duration, Instant};

use glance_c::*;
use glance_ipc::{Header, ServiceNames, ServicePrefix, SlipState, SlipStatus, qos};
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::{Node, NodeBuilder, SignalHandlingMode, ipc};

/// The last error message of this thread.
fn last_error() -> String {
    // SAFETY: the function returns a NUL-terminated string valid until the next failing call.
    unsafe { CStr::from_ptr(glance_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

/// A prefix of its own for each test.
fn prefix(test: &str) -> String {
    format!("cabi-api-{test}-{}", std::process::id())
}

/// Subscribes through the C API; panics on failure.
fn subscribe(prefix: &str) -> *mut GlanceSlipSubscriber {
    let c = std::ffi::CString::new(prefix).expect("no NUL");
    let mut err = GlanceError::Internal;
    // SAFETY: `c` is NUL-terminated and outlives the call; `err` is a valid out-pointer.
    let sub = unsafe { glance_slip_subscriber_new(c.as_ptr(), &raw mut err) };
    assert!(!sub.is_null(), "{err:?}: {}", last_error());
    assert_eq!(err, GlanceError::Ok);
    sub
}

/// A publisher of slip states with its notifier, as glanced publishes them.
struct SlipPublisher {
    publisher: Publisher<ipc::Service, SlipState, ()>,
    notifier: Notifier<ipc::Service>,
    _node: Node<ipc::Service>,
}

impl SlipPublisher {
    fn new(prefix: &str) -> Self {
        let node = NodeBuilder::new()
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<ipc::Service>()
            .expect("node");
        let name = ServiceNames::new(ServicePrefix::new(prefix).expect("prefix")).slip();
        let publisher = qos::open_data::<ipc::Service, SlipState>(&node, &name)
            .expect("slip service")
            .publisher_builder()
            .create()
            .expect("publisher");
        let notifier = qos::open_event(&node, &name)
            .expect("event service")
            .notifier_builder()
            .create()
            .expect("notifier");
        Self {
            publisher,
            notifier,
            _node: node,
        }
    }

    fn send(&self, state: SlipState) {
        self.publisher.send_copy(state).expect("send");
        self.notifier.notify().expect("notify");
    }
}

fn state(seq: u64) -> SlipState {
    SlipState {
        header: Header::new(seq, 1000 + seq, 900 + seq),
        wrench_seq: seq * 2,
        grasp_seq: 3,
        f_slip_mean: 8.0,
        f_slip_lower: 7.0,
        tau_slip_mean: 0.12,
        tau_slip_lower: 0.1,
        f_t: 1.0,
        tau_n: 0.01,
        margin: 0.75,
        mode: 1,
        status: SlipStatus(SlipStatus::UNCERTAIN_MODEL),
    }
}

#[test]
fn null_pointers_are_error_codes() {
    let mut err = GlanceError::Ok;
    // SAFETY: NULL prefix is allowed by the contract (it is reported); `err` is valid.
    let sub = unsafe { glance_slip_subscriber_new(ptr::null(), &raw mut err) };
    assert!(sub.is_null());
    assert_eq!(err, GlanceError::NullPointer);
    assert!(last_error().contains("prefix"), "{}", last_error());

    let mut out = GlanceSlipState::default();
    // SAFETY: NULL subscriber and NULL out are reported, not dereferenced.
    unsafe {
        assert_eq!(
            glance_slip_subscriber_latest(ptr::null_mut(), &raw mut out),
            -1
        );
        assert_eq!(
            glance_slip_subscriber_wait(ptr::null_mut(), 1, &raw mut out),
            -1
        );
        glance_slip_subscriber_free(ptr::null_mut());
    }
    let sub = subscribe(&prefix("null"));
    // SAFETY: `sub` is live; NULL `out` is reported.
    unsafe {
        assert_eq!(glance_slip_subscriber_latest(sub, ptr::null_mut()), -1);
        assert!(last_error().contains("out"), "{}", last_error());
        glance_slip_subscriber_free(sub);
    }
}

#[test]
fn invalid_utf8_and_invalid_prefixes_are_error_codes() {
    let bad: &[u8] = b"gl\xffance\0";
    let mut err = GlanceError::Ok;
    // SAFETY: `bad` is NUL-terminated and outlives the call.
    let sub = unsafe { glance_slip_subscriber_new(bad.as_ptr().cast::<c_char>(), &raw mut err) };
    assert!(sub.is_null());
    assert_eq!(err, GlanceError::InvalidUtf8);
    assert!(last_error().contains("UTF-8"), "{}", last_error());

    for bad in [c"", c"a b", c"/leading", c"trailing/"] {
        // SAFETY: `bad` is a NUL-terminated literal; NULL `err` is allowed.
        let sub = unsafe { glance_slip_subscriber_new(bad.as_ptr(), ptr::null_mut()) };
        assert!(sub.is_null(), "{bad:?} accepted");
        assert!(last_error().contains("prefix"), "{}", last_error());
    }
}

#[test]
fn error_messages_and_versions() {
    for code in [0, -1, -4, -6, -9, -10, -11] {
        // SAFETY: returns a static NUL-terminated string.
        let m = unsafe { CStr::from_ptr(glance_error_message(code)) };
        assert!(!m.is_empty());
        assert_ne!(m.to_str(), Ok("unknown error code"), "code {code}");
    }
    // SAFETY: as above.
    let unknown = unsafe { CStr::from_ptr(glance_error_message(42)) };
    assert_eq!(unknown.to_str(), Ok("unknown error code"));
    assert_eq!(glance_schema_version(), GLANCE_SCHEMA_VERSION);
    assert_eq!(GlanceError::Interrupted.code(), -9);
}

#[test]
fn latest_and_wait_deliver_what_a_glance_publisher_sends() {
    let p = prefix("roundtrip");
    let sub = subscribe(&p);
    let publisher = SlipPublisher::new(&p);
    let mut out = GlanceSlipState::default();

    // Nothing published yet: latest returns 0 at once, wait times out with 0.
    // SAFETY: `sub` is live and used by this thread only; `out` is valid.
    unsafe {
        assert_eq!(glance_slip_subscriber_latest(sub, &raw mut out), 0);
        let start = Instant::now();
        assert_eq!(glance_slip_subscriber_wait(sub, 30, &raw mut out), 0);
        assert!(start.elapsed() >= Duration::from_millis(30));
    }
    assert_eq!(out, GlanceSlipState::default(), "untouched on 0");

    // latest skips to the newest.
    for seq in 0..5 {
        publisher.send(state(seq));
    }
    // SAFETY: as above.
    let rc = unsafe { glance_slip_subscriber_latest(sub, &raw mut out) };
    assert_eq!(rc, 1);
    assert_eq!(out, GlanceSlipState::from(&state(4)));
    // SAFETY: as above.
    let rc = unsafe { glance_slip_subscriber_latest(sub, &raw mut out) };
    assert_eq!(rc, 0);

    // wait delivers in order, including states sent while it sleeps (by a second publisher
    // on another thread: iceoryx2 ports of the `ipc` flavour stay on their thread).
    let p2 = p.clone();
    let sender = std::thread::spawn(move || {
        let publisher = SlipPublisher::new(&p2);
        for seq in 5..10 {
            std::thread::sleep(Duration::from_millis(5));
            publisher.send(state(seq));
        }
    });
    for seq in 5..10 {
        // SAFETY: as above.
        let rc = unsafe { glance_slip_subscriber_wait(sub, 5000, &raw mut out) };
        assert_eq!(rc, 1, "{}", last_error());
        assert_eq!(out.header.seq, seq);
        assert_eq!(out.wrench_seq, seq * 2);
        assert_eq!(out.status, GLANCE_SLIP_STATUS_UNCERTAIN_MODEL);
        assert_eq!(out.margin, 0.75);
    }
    sender.join().expect("sender thread");

    // A state of another wire version is an error, not a silently misread state.
    let mut future = state(10);
    future.header.schema_version = GLANCE_SCHEMA_VERSION + 1;
    publisher.send(future);
    // SAFETY: as above.
    let rc = unsafe { glance_slip_subscriber_wait(sub, 5000, &raw mut out) };
    assert_eq!(rc, GlanceError::SchemaVersion.code());
    assert!(last_error().contains("schema version"), "{}", last_error());
    // SAFETY: `sub` came from `glance_slip_subscriber_new` and is freed once.
    unsafe { glance_slip_subscriber_free(sub) };
}
