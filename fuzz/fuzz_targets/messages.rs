//! Message validation: every `#[repr(C)]` wire type with a `validate` method, built from the
//! fuzz bytes (all of these types are plain integers and floats, so any bytes are a value).
//! Whatever `validate` accepts must hold what its documentation promises: finite values in
//! range, counts within the arrays. Then the slip loop's algorithm (`SlipCore`, no IPC) on a
//! sequence of wrench samples, grasp states and ticks: a published margin is NaN exactly
//! when no fresh estimate exists, and finite otherwise.
//!
//! Input: first byte chooses the type (the last choice is the `SlipCore` sequence), second
//! byte bit 0 forces the header's schema version to the current one (so that the fuzzer gets
//! past the version check at once), the rest are the struct's bytes (zero-filled when short).
#![no_main]

use std::mem::size_of;
use std::sync::OnceLock;

use glance::gp::{GpRegression, SquaredExponential};
use glance::node::slip_loop::{SlipCore, SlipLoopSettings};
use glance::slip::{Feature, SensorMount, SlipModel, SlipMonitor, TrainingAction};
use glance_fuzz::split_selector;
use glance_ipc::{
    GateStage, GateTask, GateVerdict, GraspQuery, GraspState, GraspVerdict, Header,
    MAX_CLOUD_POINTS, MAX_GRASP_FEATURES, MAX_TACTILE_CELLS, ObjectCloud, SCHEMA_VERSION,
    ServiceNames, ServicePrefix, SlipMode, SlipStatus, TactileContacts, WrenchLimits, WrenchSample,
};
use libfuzzer_sys::fuzz_target;

/// Types for which every bit pattern is a valid value.
///
/// # Safety
///
/// Implement only for `#[repr(C)]` types whose fields are all integers, floats, or arrays or
/// structs of them (no `bool`, `char`, enum, reference or pointer).
unsafe trait AnyBits: Sized {
    fn header_mut(&mut self) -> &mut Header;
}

// SAFETY: header (integers) and f64 arrays.
unsafe impl AnyBits for WrenchSample {
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}
// SAFETY: header, u32 and f64 fields, a `Pose` of f64 arrays.
unsafe impl AnyBits for GraspState {
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}
// SAFETY: header, u32 counters, f64 and f32 arrays.
unsafe impl AnyBits for ObjectCloud {
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}
// SAFETY: header, u32/i32 and f64 fields, `TactileCell`s of f32 and u8 fields.
unsafe impl AnyBits for TactileContacts {
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}
// SAFETY: header, u64/u32 fields and an f64 array.
unsafe impl AnyBits for GraspQuery {
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}
// SAFETY: header, u64/u32 and f64 fields.
unsafe impl AnyBits for GraspVerdict {
    fn header_mut(&mut self) -> &mut Header {
        &mut self.header
    }
}

/// A `T` (on the heap: `ObjectCloud` is 196 kB) from the first `size_of::<T>()` bytes of
/// `bytes`, zero-filled when shorter; with `current`, the header says [`SCHEMA_VERSION`].
fn build<T: AnyBits>(bytes: &[u8], current: bool) -> Box<T> {
    let mut b = Box::<T>::new_zeroed();
    let n = bytes.len().min(size_of::<T>());
    // SAFETY: `n` bytes fit both the source slice and the destination allocation of
    // `size_of::<T>()` bytes, and a fresh allocation does not overlap `bytes`.
    unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), b.as_mut_ptr().cast::<u8>(), n) };
    // SAFETY: zeroed memory with some bytes overwritten is a valid `T`: any bit pattern is
    // (`T: AnyBits`), padding included.
    let mut t = unsafe { b.assume_init() };
    if current {
        t.header_mut().schema_version = SCHEMA_VERSION;
    }
    t
}

fn wrench(w: &WrenchSample) {
    let limits = WrenchLimits::default();
    if w.validate(&limits).is_ok() {
        assert_eq!(w.header.schema_version, SCHEMA_VERSION);
        for i in 0..3 {
            assert!(w.force[i].is_finite() && w.force[i].abs() <= limits.force[i]);
            assert!(w.torque[i].is_finite() && w.torque[i].abs() <= limits.torque[i]);
        }
    }
}

fn grasp(g: &GraspState) {
    if g.validate().is_ok() {
        assert_eq!(g.header.schema_version, SCHEMA_VERSION);
        let p = &g.hand_in_object;
        assert!(p.position.iter().all(|v| v.is_finite() && v.abs() <= 10.0));
        assert!(p.orientation.iter().all(|v| v.is_finite()));
        let norm = p.orientation.iter().map(|v| v * v).sum::<f64>().sqrt();
        assert!((norm - 1.0).abs() <= 1e-3, "quaternion norm {norm}");
        assert!(g.grip_force.is_finite() && g.grip_force.abs() <= 10_000.0);
        assert!(g.n_extra as usize <= MAX_GRASP_FEATURES);
        assert!(g.extra[..g.n_extra as usize].iter().all(|v| v.is_finite()));
    }
}

fn cloud(c: &ObjectCloud) {
    if c.validate().is_ok() {
        assert_eq!(c.header.schema_version, SCHEMA_VERSION);
        assert!(c.count as usize <= MAX_CLOUD_POINTS);
        assert_eq!(c.points().len(), c.count as usize);
        assert!(c.eye.iter().all(|v| v.is_finite()));
        assert!(c.points().iter().flatten().all(|v| v.is_finite()));
    }
}

fn tactile(t: &TactileContacts) {
    if t.validate().is_ok() {
        assert_eq!(t.header.schema_version, SCHEMA_VERSION);
        assert!(t.count as usize <= MAX_TACTILE_CELLS);
        assert_eq!(t.cells().len(), t.count as usize);
        assert!(t.angle.is_finite() && t.height.is_finite());
        for c in t.cells() {
            assert!(c.position.iter().all(|v| v.is_finite()));
            assert!((0.0..=1.0).contains(&c.pressure));
            assert!(c.finger <= 2 && c.link <= 1);
        }
    }
}

fn query(q: &GraspQuery) {
    if q.validate().is_ok() {
        assert_eq!(q.header.schema_version, SCHEMA_VERSION);
        assert!(q.task < GateTask::COUNT);
        assert!(q.stage == GateStage::PLANNED || q.stage == GateStage::EXECUTED);
        assert!(
            q.observed()
                .iter()
                .all(|v| v.is_finite() && v.abs() <= 1000.0)
        );
    }
}

fn verdict(v: &GraspVerdict) {
    if v.validate().is_ok() {
        assert_eq!(v.header.schema_version, SCHEMA_VERSION);
        if v.verdict == GateVerdict::ACCEPTED || v.verdict == GateVerdict::REJECTED {
            assert!((0.0..=1.0).contains(&v.p_success), "p {}", v.p_success);
        }
    }
}

/// A small slip model: flat f_slip ≈ 10 N and τ_slip ≈ 0.5 N·m over hand x, grip force and
/// the first extra feature (so that a grasp without extras lacks a feature).
fn monitor() -> &'static SlipMonitor {
    static MONITOR: OnceLock<SlipMonitor> = OnceLock::new();
    MONITOR.get_or_init(|| {
        let x: Vec<Vec<f64>> = (0..8)
            .map(|i| vec![0.01 * i as f64, 5.0 + i as f64, 0.1 * i as f64])
            .collect();
        let gp = |level: f64| {
            let kernel = SquaredExponential {
                signal_std: level,
                length_scales: vec![0.05, 5.0, 0.5],
                noise_std: 0.01 * level,
            };
            GpRegression::fit(kernel, &x, &[level; 8]).expect("fitting the fuzz slip model")
        };
        let model = SlipModel {
            features: vec![Feature::HandX, Feature::GripForce, Feature::Extra(0)],
            confidence_k: 2.0,
            f_slip: gp(10.0),
            tau_slip: gp(0.5),
            tau_action: TrainingAction::Push,
            description: "fuzz".into(),
            fit_options: Default::default(),
        };
        SlipMonitor::new(model, SensorMount::SIMULATED_HAND)
    })
}

/// Checks one published slip state against what `SlipCore::compute` promises.
fn check_state(s: &glance_ipc::SlipState, with_model: bool) {
    let status = s.status;
    assert_eq!(s.header.schema_version, SCHEMA_VERSION);
    assert_eq!(status.has(SlipStatus::NO_MODEL), !with_model);
    let measured = [s.margin, s.f_t, s.tau_n];
    if status.has(SlipStatus::STALE_WRENCH) || status.has(SlipStatus::NO_MODEL) {
        // A stale state carries NaN, never an old number that looks fresh.
        assert!(measured.iter().all(|v| v.is_nan()), "{s:?}");
        assert_eq!(s.slip_mode(), SlipMode::Unknown, "{s:?}");
    }
    if s.margin.is_nan() {
        // A consumer that trusts `is_fresh()` never gets a NaN margin without being told the
        // model is uncertain.
        assert!(
            !status.is_fresh() || status.has(SlipStatus::UNCERTAIN_MODEL),
            "{s:?}"
        );
    } else {
        assert!(measured.iter().all(|v| v.is_finite()), "{s:?}");
        assert!(s.f_t >= 0.0 && s.tau_n >= 0.0, "{s:?}");
        assert_eq!(
            status.has(SlipStatus::BEYOND_BOUNDARY),
            s.margin < 0.0,
            "{s:?}"
        );
    }
}

/// The slip loop on a sequence of events: per event one opcode byte (wrench, grasp or tick),
/// then for a sample one flags byte and its bytes, for a tick two bytes of elapsed time.
fn slip_core(flags: u8, mut bytes: &[u8]) {
    let period_ns = 1_538_461;
    let settings = SlipLoopSettings {
        names: ServiceNames::new(ServicePrefix::default()),
        period_ns,
        stale_after_ns: 2 * period_ns,
        grasp_timeout_ns: 100_000_000,
        limits: WrenchLimits::default(),
        stats_interval_ns: 1_000_000_000,
        tare_on_grasp: flags & 2 != 0,
    };
    let with_model = flags & 4 != 0;
    let mut core = SlipCore::new(settings, with_model.then(|| monitor().clone()));
    let mut now: u64 = 1_000_000_000;
    let mut rejected = false;
    let mut seq = 0;
    while let Some((&op, rest)) = bytes.split_first() {
        bytes = rest;
        match op % 3 {
            0 | 1 => {
                let Some((&f, rest)) = bytes.split_first() else {
                    break;
                };
                let current = f & 1 != 0;
                let n = if op % 3 == 0 {
                    size_of::<WrenchSample>()
                } else {
                    size_of::<GraspState>()
                }
                .min(rest.len());
                let (sample, rest) = rest.split_at(n);
                bytes = rest;
                let accepted = if op % 3 == 0 {
                    core.offer_wrench(&build::<WrenchSample>(sample, current), now)
                } else {
                    core.offer_grasp(&build::<GraspState>(sample, current), now)
                };
                rejected |= !accepted;
            }
            _ => {
                let Some((step, rest)) = bytes.split_first_chunk::<2>() else {
                    break;
                };
                bytes = rest;
                now += u64::from(u16::from_le_bytes(*step)) * 10_000;
                let state = core.compute(now, rejected);
                assert_eq!(state.header.seq, seq);
                assert_eq!(state.status.has(SlipStatus::REJECTED_INPUT), rejected);
                check_state(&state, with_model);
                assert!(core.bias().iter().all(|v| v.is_finite()));
                seq += 1;
                rejected = false;
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((which, rest)) = split_selector(data) else {
        return;
    };
    let Some((flags, bytes)) = split_selector(rest) else {
        return;
    };
    let current = flags & 1 != 0;
    match which % 7 {
        0 => wrench(&build(bytes, current)),
        1 => grasp(&build(bytes, current)),
        2 => cloud(&build(bytes, current)),
        3 => tactile(&build(bytes, current)),
        4 => query(&build(bytes, current)),
        5 => verdict(&build(bytes, current)),
        _ => slip_core(flags, bytes),
    }
});
