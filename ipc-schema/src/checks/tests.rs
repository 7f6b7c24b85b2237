use super::*;
use crate::{CameraIntrinsics, Header, InputHealth, Pose};

fn header() -> Header {
    Header::new(3, 10, 9)
}

fn joints() -> JointState {
    JointState {
        header: header(),
        n: 7,
        ..Default::default()
    }
}

fn frame() -> Box<RgbdFrame> {
    let mut f = RgbdFrame::boxed_zeroed();
    f.header = header();
    f.intrinsics = CameraIntrinsics {
        fx: 525.0,
        fy: 525.0,
        cx: 319.5,
        cy: 239.5,
        width: 640,
        height: 480,
    };
    f.depth_scale = 0.001;
    f
}

fn estimate() -> PoseEstimate {
    PoseEstimate {
        header: header(),
        camera_in_base: Pose::default(),
        status: PoseStatus::CONVERGED,
        n_joints: 7,
        residual_px: 1.5,
        inlier_ratio: 0.9,
        ..Default::default()
    }
}

fn slip() -> SlipState {
    SlipState {
        header: header(),
        f_slip_mean: 10.0,
        f_slip_lower: 8.0,
        tau_slip_mean: 0.5,
        tau_slip_lower: 0.4,
        f_t: 2.0,
        tau_n: 0.1,
        margin: 0.6,
        mode: 1,
        ..Default::default()
    }
}

fn health() -> ProcessHealth {
    let mut h = ProcessHealth {
        header: header(),
        period_ns: 50_000_000,
        n_inputs: 1,
        ..Default::default()
    };
    h.inputs[0] = InputHealth {
        received: 10,
        rejected: 2,
        ..Default::default()
    };
    h.inputs[0].set_name("ft/wrench");
    h
}

/// Every message type: a plausible message passes, and another schema version fails.
#[test]
fn valid_messages_pass_and_other_versions_fail() {
    fn both<T: Validate>(mut t: T, version: impl Fn(&mut T) -> &mut u32) {
        assert_eq!(t.check(), Ok(()));
        *version(&mut t) = 7;
        assert!(matches!(
            t.check(),
            Err(InvalidSample::SchemaVersion { found: 7, .. })
        ));
    }
    both(joints(), |t| &mut t.header.schema_version);
    // The frame is 1.5 MB: checked in its box.
    let mut f = frame();
    assert_eq!(f.check(), Ok(()));
    f.header.schema_version = 7;
    assert!(f.check().is_err());
    both(
        CameraPoseTruth {
            header: header(),
            ..Default::default()
        },
        |t| &mut t.header.schema_version,
    );
    both(estimate(), |t| &mut t.header.schema_version);
    both(slip(), |t| &mut t.header.schema_version);
    both(
        LoopStatistics {
            header: header(),
            period_ns: 1,
            ..Default::default()
        },
        |t| &mut t.header.schema_version,
    );
    both(
        TouchAction {
            header: header(),
            ..Default::default()
        },
        |t| &mut t.header.schema_version,
    );
    both(
        ShapeSummary {
            header: header(),
            ..Default::default()
        },
        |t| &mut t.header.schema_version,
    );
    both(health(), |t| &mut t.header.schema_version);
}

#[test]
fn joint_states_reject_non_finite_out_of_range_and_bad_counts() {
    let mut j = joints();
    j.position[3] = f64::NAN;
    assert!(matches!(
        j.check(),
        Err(InvalidSample::NotFinite {
            field: "position",
            ..
        })
    ));
    // Entries past `n` are not read.
    let mut j = joints();
    j.position[9] = f64::INFINITY;
    assert_eq!(j.check(), Ok(()));
    j.velocity[0] = 1e9;
    assert!(matches!(
        j.check(),
        Err(InvalidSample::OutOfRange {
            field: "velocity",
            ..
        })
    ));
    let mut j = joints();
    j.n = 17;
    assert!(matches!(
        j.check(),
        Err(InvalidSample::BadCount { field: "n", .. })
    ));
}

#[test]
fn frames_reject_bad_intrinsics_and_depth_scale() {
    let mut f = frame();
    assert_eq!(f.check(), Ok(()));
    f.intrinsics.width = 641;
    assert!(matches!(
        f.check(),
        Err(InvalidSample::BadCount {
            field: "intrinsics.width",
            ..
        })
    ));
    f.intrinsics.width = 0;
    assert!(matches!(
        f.check(),
        Err(InvalidSample::NotPositive {
            field: "intrinsics.width",
            ..
        })
    ));
    f.intrinsics.width = 640;
    f.intrinsics.fy = -1.0;
    assert!(matches!(
        f.check(),
        Err(InvalidSample::NotPositive {
            field: "intrinsics.fy",
            ..
        })
    ));
    f.intrinsics.fy = 525.0;
    f.intrinsics.cx = f64::NAN;
    assert!(f.check().is_err());
    f.intrinsics.cx = 319.5;
    f.depth_scale = 0.0;
    assert!(matches!(
        f.check(),
        Err(InvalidSample::NotPositive {
            field: "depth_scale",
            ..
        })
    ));
    f.depth_scale = f64::INFINITY;
    assert!(f.check().is_err());
}

#[test]
fn poses_need_a_unit_quaternion_and_known_flags() {
    let mut e = estimate();
    e.camera_in_base.orientation = [0.0, 0.0, 0.0, 0.5];
    assert!(matches!(
        e.check(),
        Err(InvalidSample::OutOfRange {
            field: "camera_in_base.orientation",
            ..
        })
    ));
    let mut e = estimate();
    e.camera_in_base.position[1] = f64::NEG_INFINITY;
    assert!(e.check().is_err());
    let mut e = estimate();
    e.status = 64;
    assert!(matches!(
        e.check(),
        Err(InvalidSample::UnknownFlags {
            field: "status",
            ..
        })
    ));
    let mut e = estimate();
    e.inlier_ratio = 1.5;
    assert!(e.check().is_err());
    let mut e = estimate();
    e.residual_px = -1.0; // "none"
    assert_eq!(e.check(), Ok(()));
    e.residual_px = -2.0;
    assert!(e.check().is_err());
    let mut t = CameraPoseTruth {
        header: header(),
        ..Default::default()
    };
    t.camera_in_base.orientation = [f64::NAN, 0.0, 0.0, 1.0];
    assert!(t.check().is_err());
}

#[test]
fn slip_states_allow_nan_only_for_missing_values() {
    // A stale state: NaN margin, NaN wrench terms.
    let mut s = slip();
    s.status = SlipStatus(SlipStatus::STALE_WRENCH);
    s.margin = f64::NAN;
    s.f_t = f64::NAN;
    s.tau_n = f64::NAN;
    assert_eq!(s.check(), Ok(()));
    // A margin beside STALE is a stale number made to look fresh.
    s.margin = 0.5;
    assert!(s.check().is_err());
    // An infinity is never a value.
    let mut s = slip();
    s.f_slip_lower = f64::INFINITY;
    assert!(matches!(
        s.check(),
        Err(InvalidSample::NotFinite {
            field: "f_slip_lower",
            ..
        })
    ));
    // A margin without the wrench it was computed from.
    let mut s = slip();
    s.f_t = f64::NAN;
    assert!(s.check().is_err());
    let mut s = slip();
    s.mode = 3;
    assert!(s.check().is_err());
    let mut s = slip();
    s.status = SlipStatus(1 << 9);
    assert!(s.check().is_err());
}

#[test]
fn statistics_histogram_must_add_up() {
    let mut s = LoopStatistics {
        header: header(),
        period_ns: 1_538_461,
        ..Default::default()
    };
    s.lateness.record(12_000);
    assert_eq!(s.check(), Ok(()));
    s.lateness.count += 1;
    assert!(s.check().is_err());
    s.lateness.count -= 1;
    s.period_ns = 0;
    assert!(s.check().is_err());
}

#[test]
fn touch_outputs_are_finite_and_counted() {
    let mut a = TouchAction {
        header: header(),
        angle: 0.4,
        height: 0.1,
        predicted_variance: 0.2,
        ..Default::default()
    };
    assert_eq!(a.check(), Ok(()));
    a.predicted_variance = -0.1;
    assert!(a.check().is_err());
    a.predicted_variance = 0.2;
    a.angle = f64::NAN;
    assert!(a.check().is_err());
    a.angle = 0.4;
    a.strategy = 2;
    assert!(a.check().is_err());

    let mut s = ShapeSummary {
        header: header(),
        n_categories: 3,
        best_category: 2,
        ..Default::default()
    };
    assert_eq!(s.check(), Ok(()));
    s.best_category = 3;
    assert!(matches!(
        s.check(),
        Err(InvalidSample::BadCount {
            field: "best_category",
            ..
        })
    ));
    s.best_category = 0;
    s.category_scores[1] = f64::NAN;
    assert!(s.check().is_err());
    s.category_scores[1] = 0.0;
    // Scores past n_categories are not read.
    s.category_scores[5] = f64::NAN;
    assert_eq!(s.check(), Ok(()));
    s.n_categories = 9;
    assert!(s.check().is_err());
    s.n_categories = 3;
    s.zernike[35] = f64::INFINITY;
    assert!(s.check().is_err());
}

#[test]
fn health_counts_are_consistent() {
    let mut h = health();
    assert_eq!(h.inputs()[0].name(), "ft/wrench");
    h.inputs[0].rejected = 11;
    assert!(h.check().is_err());
    let mut h = health();
    h.n_inputs = 9;
    assert!(h.check().is_err());
    let mut i = InputHealth::default();
    i.set_name("a-very-long-service-leaf/with/ä/more");
    assert!(i.name().len() <= crate::health::HEALTH_NAME_BYTES);
    assert!(i.name().starts_with("a-very-long"));
}
