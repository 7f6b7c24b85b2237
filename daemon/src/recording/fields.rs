//! [`Field`] forms of the wire types (their JSON objects in a recording).

use glance_ipc::{
    CameraIntrinsics, CameraPoseTruth, GraspState, GraspVerdict, Header, JointState,
    LatenessHistogram, LoopStatistics, Pose, PoseEstimate, RtGrant, ShapeSummary, SlipState,
    SlipStatus, TactileCell, TouchAction, WrenchSample,
};
use serde_json::Value;

use super::json::{Field, FieldError, json_object};

json_object!(Header {
    seq,
    stamp_ns,
    source_stamp_ns,
    schema_version,
    reserved
});
json_object!(Pose {
    position,
    orientation
});
json_object!(CameraIntrinsics {
    fx,
    fy,
    cx,
    cy,
    width,
    height
});
json_object!(WrenchSample {
    header,
    force,
    torque
});
json_object!(GraspState {
    header,
    object_id,
    grasped,
    hand_in_object,
    grip_force,
    extra,
    n_extra,
    reserved
});
json_object!(SlipState {
    header,
    wrench_seq,
    grasp_seq,
    f_slip_mean,
    f_slip_lower,
    tau_slip_mean,
    tau_slip_lower,
    f_t,
    tau_n,
    margin,
    mode,
    status
});
json_object!(LatenessHistogram {
    bins,
    count,
    max_ns,
    sum_ns
});
json_object!(LoopStatistics {
    header,
    period_ns,
    ticks,
    missed_ticks,
    stale_ticks,
    rejected_samples,
    superseded_samples,
    compute_max_ns,
    compute_mean_ns,
    rt,
    cpu,
    lateness
});
json_object!(JointState {
    header,
    n,
    reserved,
    position,
    velocity
});
json_object!(CameraPoseTruth {
    header,
    camera_in_base
});
json_object!(PoseEstimate {
    header,
    frame_seq,
    camera_in_base,
    status,
    n_joints,
    joint_corrections,
    residual_px,
    inlier_ratio,
    iterations,
    edge_matches,
    depth_matches,
    reserved,
    frames_skipped,
    compute_ns
});
json_object!(TactileCell {
    position,
    pressure,
    finger,
    link,
    row,
    col
});
json_object!(TouchAction {
    header,
    model_version,
    action_index,
    strategy,
    status,
    touches,
    angle,
    height,
    axis,
    predicted_variance,
    compute_ns
});
json_object!(ShapeSummary {
    header,
    model_version,
    touches,
    status,
    training_points,
    n_categories,
    max_variance,
    centre,
    bounds,
    volume,
    area,
    zernike,
    median_curvature,
    category_scores,
    best_category,
    reserved,
    compute_ns
});
json_object!(GraspVerdict {
    header,
    hypothesis,
    task,
    stage,
    verdict,
    reserved,
    p_success,
    threshold
});

/// Newtypes over `u32` are written as the bare number.
macro_rules! u32_newtype {
    ($($t:ty),*) => {$(
        impl Field for $t {
            fn write_json(&self, out: &mut String) {
                self.0.write_json(out);
            }
            fn read_json(&mut self, v: &Value) -> Result<(), FieldError> {
                self.0.read_json(v)
            }
            fn schema() -> Value {
                u32::schema()
            }
        }
    )*};
}

u32_newtype!(SlipStatus, RtGrant);
