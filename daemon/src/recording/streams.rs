//! The recorded streams: which glance service each is, the MCAP channels it writes (with
//! their schemas), how a message is written into each channel and read back.

use std::fmt::Write as _;

use glance_ipc::{
    CameraIntrinsics, CameraPoseTruth, GraspState, GraspVerdict, Header, JointState,
    LoopStatistics, MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, MAX_TACTILE_CELLS, ObjectCloud, Pose,
    PoseEstimate, RgbdFrame, ServiceNames, ShapeSummary, SlipState, TactileCell, TactileContacts,
    TouchAction, Validate, WrenchSample, leaf,
};
use iceoryx2::prelude::{ServiceName, ZeroCopySend};
use serde_json::{Value, json};

use super::foxglove::{
    self, CAMERA_CALIBRATION, FLOAT32, FRAME_TRANSFORM, POINT_CLOUD, RAW_IMAGE, write_base64,
    write_timestamp,
};
use super::json::{Field, vec_schema, write_key, write_slice, write_str};

/// A glance service as it is recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stream {
    /// Wrist wrench samples (sensor).
    Wrench,
    /// Grasp states (sensor).
    Grasp,
    /// Slip states (estimate).
    Slip,
    /// Slip-loop statistics.
    SlipStats,
    /// Joint states (sensor).
    Joints,
    /// RGB-D frames (sensor).
    Rgbd,
    /// The simulator's true camera pose (sensor, for evaluation).
    CameraTruth,
    /// Camera pose estimates (estimate).
    Pose,
    /// Object point clouds (sensor).
    ObjectCloud,
    /// Tactile contacts (sensor).
    Tactile,
    /// Next-touch actions (estimate).
    TouchAction,
    /// Object shape summaries (estimate).
    TouchShape,
    /// Task-gating verdicts (estimate).
    GateVerdict,
}

/// One MCAP channel of a stream: topic `/<prefix>/<service leaf>[/<suffix>]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChannelSpec {
    /// Topic suffix after the service name (empty for the stream's main channel).
    pub suffix: &'static str,
    /// Schema name.
    pub schema_name: &'static str,
}

impl Stream {
    /// Every stream.
    pub const ALL: [Stream; 13] = [
        Stream::Wrench,
        Stream::Grasp,
        Stream::Slip,
        Stream::SlipStats,
        Stream::Joints,
        Stream::Rgbd,
        Stream::CameraTruth,
        Stream::Pose,
        Stream::ObjectCloud,
        Stream::Tactile,
        Stream::TouchAction,
        Stream::TouchShape,
        Stream::GateVerdict,
    ];

    /// Short name (the `--services` value of `glance record`).
    pub fn name(self) -> &'static str {
        match self {
            Stream::Wrench => "wrench",
            Stream::Grasp => "grasp",
            Stream::Slip => "slip",
            Stream::SlipStats => "slip-stats",
            Stream::Joints => "joints",
            Stream::Rgbd => "rgbd",
            Stream::CameraTruth => "camera-truth",
            Stream::Pose => "pose",
            Stream::ObjectCloud => "cloud",
            Stream::Tactile => "tactile",
            Stream::TouchAction => "touch-action",
            Stream::TouchShape => "touch-shape",
            Stream::GateVerdict => "gate-verdict",
        }
    }

    /// The stream called `name`.
    pub fn parse(name: &str) -> Option<Stream> {
        Stream::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether `glance replay` publishes it again (what a robot's drivers would publish).
    pub fn is_sensor(self) -> bool {
        matches!(
            self,
            Stream::Wrench
                | Stream::Grasp
                | Stream::Joints
                | Stream::Rgbd
                | Stream::CameraTruth
                | Stream::ObjectCloud
                | Stream::Tactile
        )
    }

    /// The service name after the prefix (the MCAP topic is `/<prefix>/<leaf>`).
    pub fn service_leaf(self) -> &'static str {
        match self {
            Stream::Wrench => leaf::WRENCH,
            Stream::Grasp => leaf::GRASP,
            Stream::Slip => leaf::SLIP,
            Stream::SlipStats => leaf::SLIP_STATS,
            Stream::Joints => leaf::JOINTS,
            Stream::Rgbd => leaf::RGBD,
            Stream::CameraTruth => leaf::CAMERA_TRUTH,
            Stream::Pose => leaf::POSE,
            Stream::ObjectCloud => leaf::OBJECT_CLOUD,
            Stream::Tactile => leaf::TACTILE,
            Stream::TouchAction => leaf::TOUCH_ACTION,
            Stream::TouchShape => leaf::TOUCH_SHAPE,
            Stream::GateVerdict => leaf::GATE_VERDICTS,
        }
    }

    /// The glance service.
    pub fn service(self, names: &ServiceNames) -> ServiceName {
        match self {
            Stream::Wrench => names.wrench(),
            Stream::Grasp => names.grasp(),
            Stream::Slip => names.slip(),
            Stream::SlipStats => names.slip_stats(),
            Stream::Joints => names.joints(),
            Stream::Rgbd => names.rgbd(),
            Stream::CameraTruth => names.camera_truth(),
            Stream::Pose => names.pose(),
            Stream::ObjectCloud => names.object_cloud(),
            Stream::Tactile => names.tactile(),
            Stream::TouchAction => names.touch_action(),
            Stream::TouchShape => names.touch_shape(),
            Stream::GateVerdict => names.gate_verdicts(),
        }
    }

    /// Its MCAP channels.
    pub fn channels(self) -> &'static [ChannelSpec] {
        // A stream's only channel, as a literal so that the slice is promoted to 'static.
        macro_rules! one {
            ($schema:expr) => {
                &[ChannelSpec {
                    suffix: "",
                    schema_name: $schema,
                }]
            };
        }
        match self {
            Stream::Wrench => one!("glance.WrenchSample"),
            Stream::Grasp => one!("glance.GraspState"),
            Stream::Slip => one!("glance.SlipState"),
            Stream::SlipStats => one!("glance.LoopStatistics"),
            Stream::Joints => one!("glance.JointState"),
            Stream::Rgbd => &[
                ChannelSpec {
                    suffix: "color",
                    schema_name: RAW_IMAGE,
                },
                ChannelSpec {
                    suffix: "depth",
                    schema_name: RAW_IMAGE,
                },
                ChannelSpec {
                    suffix: "calibration",
                    schema_name: CAMERA_CALIBRATION,
                },
            ],
            Stream::CameraTruth => one!(FRAME_TRANSFORM),
            Stream::Pose => &[
                ChannelSpec {
                    suffix: "",
                    schema_name: "glance.PoseEstimate",
                },
                ChannelSpec {
                    suffix: "tf",
                    schema_name: FRAME_TRANSFORM,
                },
            ],
            Stream::ObjectCloud => one!(POINT_CLOUD),
            Stream::Tactile => one!("glance.TactileContacts"),
            Stream::TouchAction => one!("glance.TouchAction"),
            Stream::TouchShape => one!("glance.ShapeSummary"),
            Stream::GateVerdict => one!("glance.GraspVerdict"),
        }
    }

    /// JSON Schema of channel `channel` (an index into [`Stream::channels`]).
    pub fn schema(self, channel: usize) -> Value {
        let header = json!({"type": "object", "properties": {"header": Header::schema()}});
        let mut s = match (self, channel) {
            (Stream::Wrench, _) => WrenchSample::schema(),
            (Stream::Grasp, _) => GraspState::schema(),
            (Stream::Slip, _) => SlipState::schema(),
            (Stream::SlipStats, _) => LoopStatistics::schema(),
            (Stream::Joints, _) => JointState::schema(),
            (Stream::Rgbd, 2) => foxglove::camera_calibration_schema(header),
            (Stream::Rgbd, _) => foxglove::raw_image_schema(json!({
                "type": "object",
                "properties": {
                    "header": Header::schema(),
                    "intrinsics": CameraIntrinsics::schema(),
                    "depth_scale": f64::schema()
                }
            })),
            (Stream::CameraTruth, _) | (Stream::Pose, 1) => {
                foxglove::frame_transform_schema(header)
            }
            (Stream::Pose, _) => PoseEstimate::schema(),
            (Stream::ObjectCloud, _) => foxglove::point_cloud_schema(json!({
                "type": "object",
                "properties": {
                    "header": Header::schema(),
                    "after_touch": u32::schema(),
                    "eye": <[f64; 3]>::schema()
                }
            })),
            (Stream::Tactile, _) => tactile_schema(),
            (Stream::TouchAction, _) => TouchAction::schema(),
            (Stream::TouchShape, _) => ShapeSummary::schema(),
            (Stream::GateVerdict, _) => GraspVerdict::schema(),
        };
        s["$schema"] = json!("https://json-schema.org/draft/2020-12/schema");
        if s.get("title").is_none() {
            s["title"] = json!(self.channels()[channel.min(self.channels().len() - 1)].schema_name);
        }
        s
    }
}

/// A message type that glance records.
/// Its header comes from [`Validate`], which a recorder also uses to drop invalid samples.
pub trait Recorded: core::fmt::Debug + ZeroCopySend + Validate + 'static {
    /// Its stream.
    const STREAM: Stream;
    /// Appends the JSON of channel `channel` of [`Stream::channels`] to `out`.
    fn encode(&self, channel: usize, out: &mut String);
}

macro_rules! own_schema {
    ($($t:ty => $s:ident),* $(,)?) => {$(
        impl Recorded for $t {
            const STREAM: Stream = Stream::$s;
            fn encode(&self, _channel: usize, out: &mut String) {
                self.write_json(out);
            }
        }
    )*};
}

own_schema!(
    WrenchSample => Wrench,
    GraspState => Grasp,
    SlipState => Slip,
    LoopStatistics => SlipStats,
    JointState => Joints,
    TouchAction => TouchAction,
    ShapeSummary => TouchShape,
    GraspVerdict => GateVerdict,
);

impl Recorded for RgbdFrame {
    const STREAM: Stream = Stream::Rgbd;
    fn encode(&self, channel: usize, out: &mut String) {
        let k = self.intrinsics;
        let (w, h) = (
            (k.width as usize).min(MAX_IMAGE_WIDTH),
            (k.height as usize).min(MAX_IMAGE_HEIGHT),
        );
        out.push('{');
        write_timestamp(out, self.header.source_stamp_ns);
        write_key(out, "frame_id", false);
        write_str(out, "camera");
        write_key(out, "width", false);
        (w as u32).write_json(out);
        write_key(out, "height", false);
        (h as u32).write_json(out);
        match channel {
            0 | 1 => {
                let (encoding, step) = if channel == 0 {
                    ("rgb8", 3 * w)
                } else {
                    ("16UC1", 2 * w)
                };
                write_key(out, "encoding", false);
                write_str(out, encoding);
                write_key(out, "step", false);
                (step as u32).write_json(out);
                write_key(out, "data", false);
                if channel == 0 {
                    let rgb = &self.rgb[..3 * w * h];
                    write_base64(out, rgb.len(), |at, dst| {
                        dst.copy_from_slice(&rgb[at..at + dst.len()])
                    });
                } else {
                    // Little-endian, as Foxglove reads 16UC1.
                    let depth = &self.depth[..w * h];
                    write_base64(out, 2 * depth.len(), |at, dst| {
                        for (i, b) in dst.iter_mut().enumerate() {
                            let byte = at + i;
                            *b = depth[byte / 2].to_le_bytes()[byte % 2];
                        }
                    });
                }
                write_key(out, "glance", false);
                out.push('{');
                write_key(out, "header", true);
                self.header.write_json(out);
                write_key(out, "intrinsics", false);
                k.write_json(out);
                write_key(out, "depth_scale", false);
                self.depth_scale.write_json(out);
                out.push('}');
            }
            _ => {
                write_key(out, "distortion_model", false);
                write_str(out, "plumb_bob");
                write_key(out, "D", false);
                write_slice(out, &[0.0f64; 5]);
                write_key(out, "K", false);
                write_slice(out, &[k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0]);
                write_key(out, "R", false);
                write_slice(out, &[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]);
                write_key(out, "P", false);
                write_slice(
                    out,
                    &[
                        k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
                    ],
                );
                write_glance_header(out, &self.header);
            }
        }
        out.push('}');
    }
}

fn write_glance_header(out: &mut String, header: &Header) {
    write_key(out, "glance", false);
    out.push('{');
    write_key(out, "header", true);
    header.write_json(out);
    out.push('}');
}

fn write_transform(out: &mut String, header: &Header, child: &str, pose: &Pose) {
    out.push('{');
    write_timestamp(out, header.source_stamp_ns);
    write_key(out, "parent_frame_id", false);
    write_str(out, "base");
    write_key(out, "child_frame_id", false);
    write_str(out, child);
    write_key(out, "translation", false);
    write_xyz(out, &pose.position, &["x", "y", "z"]);
    write_key(out, "rotation", false);
    write_xyz(out, &pose.orientation, &["x", "y", "z", "w"]);
    write_glance_header(out, header);
    out.push('}');
}

fn write_xyz(out: &mut String, v: &[f64], names: &[&str]) {
    out.push('{');
    for (i, (x, n)) in v.iter().zip(names).enumerate() {
        write_key(out, n, i == 0);
        x.write_json(out);
    }
    out.push('}');
}

impl Recorded for CameraPoseTruth {
    const STREAM: Stream = Stream::CameraTruth;
    fn encode(&self, _channel: usize, out: &mut String) {
        write_transform(out, &self.header, "camera_truth", &self.camera_in_base);
    }
}

/// The pose estimate as glance writes it (channel 0) and as a Foxglove transform (channel 1),
/// so the estimate shows in Foxglove's 3-D panel beside the truth.
fn encode_pose(p: &PoseEstimate, channel: usize, out: &mut String) {
    if channel == 0 {
        p.write_json(out);
    } else {
        write_transform(out, &p.header, "camera_estimate", &p.camera_in_base);
    }
}

impl Recorded for ObjectCloud {
    const STREAM: Stream = Stream::ObjectCloud;
    fn encode(&self, _channel: usize, out: &mut String) {
        let points = self.points();
        out.push('{');
        write_timestamp(out, self.header.source_stamp_ns);
        write_key(out, "frame_id", false);
        write_str(out, "world");
        write_key(out, "pose", false);
        out.push_str(
            "{\"position\":{\"x\":0,\"y\":0,\"z\":0},\"orientation\":{\"x\":0,\"y\":0,\"z\":0,\"w\":1}}",
        );
        write_key(out, "point_stride", false);
        out.push_str("12");
        write_key(out, "fields", false);
        out.push('[');
        for (i, axis) in ["x", "y", "z"].iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            let _ = write!(
                out,
                "{{\"name\":\"{axis}\",\"offset\":{},\"type\":{FLOAT32}}}",
                4 * i
            );
        }
        out.push(']');
        write_key(out, "data", false);
        write_base64(out, 12 * points.len(), |at, dst| {
            for (i, b) in dst.iter_mut().enumerate() {
                let byte = at + i;
                let (p, rest) = (byte / 12, byte % 12);
                *b = points[p][rest / 4].to_le_bytes()[rest % 4];
            }
        });
        write_key(out, "glance", false);
        out.push('{');
        write_key(out, "header", true);
        self.header.write_json(out);
        write_key(out, "after_touch", false);
        self.after_touch.write_json(out);
        write_key(out, "eye", false);
        self.eye.write_json(out);
        out.push('}');
        out.push('}');
    }
}

fn tactile_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "header": Header::schema(),
            "touch": u32::schema(),
            "count": u32::schema(),
            "action_index": i32::schema(),
            "reserved": u32::schema(),
            "angle": f64::schema(),
            "height": f64::schema(),
            "cells": vec_schema::<TactileCell>(MAX_TACTILE_CELLS)
        },
        "required": ["header", "touch", "count", "action_index", "angle", "height", "cells"]
    })
}

impl Recorded for TactileContacts {
    const STREAM: Stream = Stream::Tactile;
    fn encode(&self, _channel: usize, out: &mut String) {
        let n = (self.count as usize).min(MAX_TACTILE_CELLS);
        out.push('{');
        write_key(out, "header", true);
        self.header.write_json(out);
        write_key(out, "touch", false);
        self.touch.write_json(out);
        write_key(out, "count", false);
        self.count.write_json(out);
        write_key(out, "action_index", false);
        self.action_index.write_json(out);
        write_key(out, "reserved", false);
        self.reserved.write_json(out);
        write_key(out, "angle", false);
        self.angle.write_json(out);
        write_key(out, "height", false);
        self.height.write_json(out);
        write_key(out, "cells", false);
        write_slice(out, &self.cells[..n]);
        out.push('}');
    }
}

impl Recorded for PoseEstimate {
    const STREAM: Stream = Stream::Pose;
    fn encode(&self, channel: usize, out: &mut String) {
        encode_pose(self, channel, out);
    }
}
