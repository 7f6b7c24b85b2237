//! Message validation: every `#[repr(C)]` wire type, built from the fuzz bytes (all of these
//! types are plain integers and floats, so any bytes are a value), through its `validate`
//! method or the `Validate` trait every receiver calls. Whatever is accepted must hold what
//! the documentation promises: finite values in range, counts within the arrays, accessors
//! that index by those counts never out of bounds. Then the slip loop's algorithm (`SlipCore`, no IPC) on a
//! sequence of wrench samples, grasp states and ticks: a published margin is NaN exactly
//! when no fresh estimate exists, and finite otherwise.
//!
//! Input: first byte chooses the type (6: the `SlipCore` sequence; 7 and up: the types that
//! have only `Validate`), second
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
    CameraPoseTruth, GateStage, GateTask, GateVerdict, GraspQuery, GraspState, GraspVerdict,
    Header, JointState, LoopStatistics, MAX_CATEGORIES, MAX_CLOUD_POINTS, MAX_GRASP_FEATURES,
    MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, MAX_JOINTS, MAX_TACTILE_CELLS, ObjectCloud, PoseEstimate,
    ProcessHealth, RgbdFrame, SCHEMA_VERSION, ServiceNames, ServicePrefix, ShapeSummary, SlipMode,
    SlipState, SlipStatus, TactileContacts, TouchAction, Validate, WrenchLimits, WrenchSample,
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

/// `AnyBits` for types of plain integers, floats and arrays or newtypes of them.
macro_rules! any_bits {
    ($($t:ty),* $(,)?) => {$(
        // SAFETY: every field of these types is an integer, a float, or an array or `u32`
        // newtype of them (checked against their definitions in ipc-schema).
        unsafe impl AnyBits for $t {
            fn header_mut(&mut self) -> &mut Header {
                &mut self.header
            }
        }
    )*};
}

any_bits!(
    JointState,
    RgbdFrame,
    CameraPoseTruth,
    PoseEstimate,
    SlipState,
    LoopStatistics,
    TouchAction,
    ShapeSummary,
    ProcessHealth,
);

/// `Validate::check`; when it accepts, the header is of this version.
fn accepted<T: Validate>(t: &T) -> bool {
    let ok = t.check().is_ok();
    if ok {
        assert_eq!(t.header().schema_version, SCHEMA_VERSION);
    }
    ok
}

fn unit_quaternion(q: [f64; 4]) {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!((norm - 1.0).abs() <= 1e-3, "quaternion norm {norm}");
}

/// Every type that has only `Validate`: `which` picks it.
fn validated(which: u8, bytes: &[u8], current: bool) {
    match which {
        0 => {
            let j: Box<JointState> = build(bytes, current);
            if accepted(&*j) {
                let n = j.n as usize;
                assert!(n <= MAX_JOINTS);
                assert!(
                    j.position[..n]
                        .iter()
                        .chain(&j.velocity[..n])
                        .all(|v| v.is_finite())
                );
            }
        }
        1 => {
            let f: Box<RgbdFrame> = build(bytes, current);
            if accepted(&*f) {
                let k = f.intrinsics;
                assert!((1..=MAX_IMAGE_WIDTH as u32).contains(&k.width));
                assert!((1..=MAX_IMAGE_HEIGHT as u32).contains(&k.height));
                assert!(f.depth_scale.is_finite() && f.depth_scale > 0.0);
                assert!(k.fx > 0.0 && k.fy > 0.0 && k.cx.is_finite() && k.cy.is_finite());
                // Indexing by the accepted size stays inside the buffers.
                let _ = f.depth_m(k.width - 1, k.height - 1);
                assert_eq!(f.depth_m(k.width, 0), None);
            }
        }
        2 => {
            let t: Box<CameraPoseTruth> = build(bytes, current);
            if accepted(&*t) {
                unit_quaternion(t.camera_in_base.orientation);
            }
        }
        3 => {
            let e: Box<PoseEstimate> = build(bytes, current);
            if accepted(&*e) {
                unit_quaternion(e.camera_in_base.orientation);
                assert!(e.n_joints as usize <= MAX_JOINTS);
                assert!((0.0..=1.0).contains(&e.inlier_ratio));
                assert!(e.residual_px.is_finite() && e.residual_px >= -1.0);
            }
        }
        4 => {
            let s: Box<SlipState> = build(bytes, current);
            if accepted(&*s) {
                let all = [
                    s.f_slip_mean,
                    s.f_slip_lower,
                    s.tau_slip_mean,
                    s.tau_slip_lower,
                    s.f_t,
                    s.tau_n,
                    s.margin,
                ];
                assert!(all.iter().all(|v| !v.is_infinite()));
                if !s.margin.is_nan() {
                    assert!(!s.status.has(SlipStatus::STALE_WRENCH));
                    assert!(s.f_t.is_finite() && s.tau_n.is_finite());
                }
                let _ = s.slip_mode().as_str();
            }
        }
        5 => {
            let s: Box<LoopStatistics> = build(bytes, current);
            if accepted(&*s) {
                assert!(s.period_ns > 0);
                let h = &s.lateness;
                assert_eq!(h.bins.iter().sum::<u64>(), h.count);
                if let Some(q) = h.quantile_ns(0.99) {
                    assert!(q <= h.max_ns, "p99 {q} beyond the maximum {}", h.max_ns);
                }
            }
        }
        6 => {
            let a: Box<TouchAction> = build(bytes, current);
            if accepted(&*a) {
                assert!(a.angle.is_finite() && a.height.is_finite());
                assert!(a.predicted_variance.is_finite() && a.predicted_variance >= 0.0);
            }
        }
        7 => {
            let s: Box<ShapeSummary> = build(bytes, current);
            if accepted(&*s) {
                let n = s.n_categories as usize;
                assert!(n <= MAX_CATEGORIES);
                assert!(n == 0 || (s.best_category as usize) < n);
                assert!(s.category_scores[..n].iter().all(|v| v.is_finite()));
                assert!(s.zernike.iter().all(|v| v.is_finite()));
            }
        }
        _ => {
            let h: Box<ProcessHealth> = build(bytes, current);
            if accepted(&*h) {
                assert_eq!(h.inputs().len(), h.n_inputs as usize);
                for i in h.inputs() {
                    assert!(i.rejected <= i.received);
                    let _ = i.name();
                    assert!(i.lost() <= i.gaps);
                }
            }
        }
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
    match which % 16 {
        0 => wrench(&build(bytes, current)),
        1 => grasp(&build(bytes, current)),
        2 => cloud(&build(bytes, current)),
        3 => tactile(&build(bytes, current)),
        4 => query(&build(bytes, current)),
        5 => verdict(&build(bytes, current)),
        6 => slip_core(flags, bytes),
        k => validated(k - 7, bytes, current),
    }
});
