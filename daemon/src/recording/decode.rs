//! Reading recorded channels back into wire messages.

use glance_ipc::{
    CameraPoseTruth, GraspState, GraspVerdict, Header, JointState, LoopStatistics,
    MAX_CLOUD_POINTS, MAX_IMAGE_HEIGHT, MAX_IMAGE_WIDTH, ObjectCloud, PoseEstimate, RgbdFrame,
    ShapeSummary, SlipState, TactileContacts, TouchAction, WrenchSample,
};
use serde_json::{Map, Value};

use super::foxglove::read_base64;
use super::json::{Field, FieldError, as_object, read_member, read_prefix};
use super::streams::Stream;

/// A recorded message, decoded. Large messages are boxed.
#[derive(Debug)]
pub enum Message {
    /// A wrench sample.
    Wrench(WrenchSample),
    /// A grasp state.
    Grasp(GraspState),
    /// A slip state.
    Slip(SlipState),
    /// Slip-loop statistics.
    SlipStats(Box<LoopStatistics>),
    /// A joint state.
    Joints(JointState),
    /// An RGB-D frame (assembled from its colour and depth channels).
    Rgbd(Box<RgbdFrame>),
    /// The true camera pose.
    CameraTruth(CameraPoseTruth),
    /// A pose estimate.
    Pose(PoseEstimate),
    /// An object point cloud.
    ObjectCloud(Box<ObjectCloud>),
    /// Tactile contacts.
    Tactile(Box<TactileContacts>),
    /// A next-touch action.
    TouchAction(TouchAction),
    /// A shape summary.
    TouchShape(Box<ShapeSummary>),
    /// A gate verdict.
    GateVerdict(GraspVerdict),
}

impl Message {
    /// Its stream.
    pub fn stream(&self) -> Stream {
        match self {
            Message::Wrench(_) => Stream::Wrench,
            Message::Grasp(_) => Stream::Grasp,
            Message::Slip(_) => Stream::Slip,
            Message::SlipStats(_) => Stream::SlipStats,
            Message::Joints(_) => Stream::Joints,
            Message::Rgbd(_) => Stream::Rgbd,
            Message::CameraTruth(_) => Stream::CameraTruth,
            Message::Pose(_) => Stream::Pose,
            Message::ObjectCloud(_) => Stream::ObjectCloud,
            Message::Tactile(_) => Stream::Tactile,
            Message::TouchAction(_) => Stream::TouchAction,
            Message::TouchShape(_) => Stream::TouchShape,
            Message::GateVerdict(_) => Stream::GateVerdict,
        }
    }

    /// Its header.
    pub fn header(&self) -> &Header {
        match self {
            Message::Wrench(m) => &m.header,
            Message::Grasp(m) => &m.header,
            Message::Slip(m) => &m.header,
            Message::SlipStats(m) => &m.header,
            Message::Joints(m) => &m.header,
            Message::Rgbd(m) => &m.header,
            Message::CameraTruth(m) => &m.header,
            Message::Pose(m) => &m.header,
            Message::ObjectCloud(m) => &m.header,
            Message::Tactile(m) => &m.header,
            Message::TouchAction(m) => &m.header,
            Message::TouchShape(m) => &m.header,
            Message::GateVerdict(m) => &m.header,
        }
    }
}

struct PartialFrame {
    seq: u64,
    frame: Box<RgbdFrame>,
    color: bool,
    depth: bool,
}

/// Decodes recorded channels; joins the colour and depth images of a frame.
#[derive(Default)]
pub struct Decoder {
    frame: Option<PartialFrame>,
    scratch: Vec<u8>,
    incomplete_frames: u64,
}

fn read<T: Field + Default>(v: &Value) -> Result<T, FieldError> {
    let mut t = T::default();
    t.read_json(v)?;
    Ok(t)
}

fn member<'a>(obj: &'a Map<String, Value>, name: &str) -> Result<&'a Value, FieldError> {
    obj.get(name)
        .ok_or_else(|| FieldError::new("missing").inside(name))
}

fn str_member<'a>(obj: &'a Map<String, Value>, name: &str) -> Result<&'a str, FieldError> {
    member(obj, name)?
        .as_str()
        .ok_or_else(|| FieldError::new("expected a string").inside(name))
}

fn xyz(obj: &Map<String, Value>, name: &str, dst: &mut [f64]) -> Result<(), FieldError> {
    let o = as_object(member(obj, name)?).map_err(|e| e.inside(name))?;
    for (d, axis) in dst.iter_mut().zip(["x", "y", "z", "w"]) {
        read_member(o, axis, d).map_err(|e| e.inside(name))?;
    }
    Ok(())
}

impl Decoder {
    /// A decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Frames of which only the colour or only the depth image was recorded.
    pub fn incomplete_frames(&self) -> u64 {
        self.incomplete_frames
    }

    /// Decodes one message of channel `channel` (index into [`Stream::channels`]) of `stream`.
    /// `None` for channels that only repeat what another channel carries (camera calibration,
    /// the pose as a transform) and for the first image of a frame.
    pub fn decode(
        &mut self,
        stream: Stream,
        channel: usize,
        data: &[u8],
    ) -> Result<Option<Message>, FieldError> {
        let v: Value =
            serde_json::from_slice(data).map_err(|e| FieldError::new(format!("bad JSON: {e}")))?;
        Ok(Some(match (stream, channel) {
            (Stream::Wrench, _) => Message::Wrench(read(&v)?),
            (Stream::Grasp, _) => Message::Grasp(read(&v)?),
            (Stream::Slip, _) => Message::Slip(read(&v)?),
            (Stream::SlipStats, _) => Message::SlipStats(Box::new(read(&v)?)),
            (Stream::Joints, _) => Message::Joints(read(&v)?),
            (Stream::Pose, 0) => Message::Pose(read(&v)?),
            (Stream::TouchAction, _) => Message::TouchAction(read(&v)?),
            (Stream::TouchShape, _) => Message::TouchShape(Box::new(read(&v)?)),
            (Stream::GateVerdict, _) => Message::GateVerdict(read(&v)?),
            (Stream::Rgbd, 0 | 1) => return self.image(&v, channel == 0),
            (Stream::CameraTruth, _) => {
                let obj = as_object(&v)?;
                let mut t = CameraPoseTruth::default();
                read_glance_header(obj, &mut t.header)?;
                xyz(obj, "translation", &mut t.camera_in_base.position)?;
                xyz(obj, "rotation", &mut t.camera_in_base.orientation)?;
                Message::CameraTruth(t)
            }
            (Stream::ObjectCloud, _) => Message::ObjectCloud(self.cloud(&v)?),
            (Stream::Tactile, _) => Message::Tactile(tactile(&v)?),
            (Stream::Rgbd, _) | (Stream::Pose, _) => return Ok(None),
        }))
    }

    fn image(&mut self, v: &Value, color: bool) -> Result<Option<Message>, FieldError> {
        let obj = as_object(v)?;
        let g = as_object(member(obj, "glance")?).map_err(|e| e.inside("glance"))?;
        let mut header = Header::default();
        read_member(g, "header", &mut header).map_err(|e| e.inside("glance"))?;
        if self.frame.as_ref().is_some_and(|f| f.seq != header.seq) {
            self.incomplete_frames += 1;
            self.frame = None;
        }
        let partial = self.frame.get_or_insert_with(|| PartialFrame {
            seq: header.seq,
            frame: RgbdFrame::boxed_zeroed(),
            color: false,
            depth: false,
        });
        let f = &mut partial.frame;
        f.header = header;
        read_member(g, "intrinsics", &mut f.intrinsics).map_err(|e| e.inside("glance"))?;
        read_member(g, "depth_scale", &mut f.depth_scale).map_err(|e| e.inside("glance"))?;
        let (w, h) = (f.intrinsics.width as usize, f.intrinsics.height as usize);
        if w > MAX_IMAGE_WIDTH || h > MAX_IMAGE_HEIGHT {
            return Err(FieldError::new(format!(
                "{w}×{h} image is larger than {MAX_IMAGE_WIDTH}×{MAX_IMAGE_HEIGHT}"
            ))
            .inside("glance.intrinsics"));
        }
        let data = str_member(obj, "data")?;
        if color {
            let bytes = read_base64(data, 3 * w * h, &mut self.scratch)
                .map_err(|e| FieldError::new(e).inside("data"))?;
            f.rgb[..bytes.len()].copy_from_slice(bytes);
            partial.color = true;
        } else {
            let bytes = read_base64(data, 2 * w * h, &mut self.scratch)
                .map_err(|e| FieldError::new(e).inside("data"))?;
            for (d, b) in f.depth.iter_mut().zip(bytes.chunks_exact(2)) {
                *d = u16::from_le_bytes([b[0], b[1]]);
            }
            partial.depth = true;
        }
        if partial.color && partial.depth {
            let done = self.frame.take().map(|p| Message::Rgbd(p.frame));
            return Ok(done);
        }
        Ok(None)
    }

    fn cloud(&mut self, v: &Value) -> Result<Box<ObjectCloud>, FieldError> {
        let obj = as_object(v)?;
        let g = as_object(member(obj, "glance")?).map_err(|e| e.inside("glance"))?;
        let mut c = ObjectCloud::boxed_zeroed();
        read_member(g, "header", &mut c.header).map_err(|e| e.inside("glance"))?;
        read_member(g, "after_touch", &mut c.after_touch).map_err(|e| e.inside("glance"))?;
        read_member(g, "eye", &mut c.eye).map_err(|e| e.inside("glance"))?;
        let mut stride = 0u32;
        read_member(obj, "point_stride", &mut stride)?;
        if stride != 12 {
            return Err(
                FieldError::new(format!("{stride}, glance writes 12")).inside("point_stride")
            );
        }
        let data = str_member(obj, "data")?;
        // The length follows from the base64 text: 4 characters per 3 bytes, less the padding.
        let padding = data.bytes().rev().take_while(|&b| b == b'=').count();
        let bytes_len = (data.len() / 4 * 3).checked_sub(padding).ok_or_else(|| {
            FieldError::new("bad base64 data: more padding than data").inside("data")
        })?;
        if bytes_len % 12 != 0 || bytes_len / 12 > MAX_CLOUD_POINTS {
            return Err(FieldError::new(format!(
                "{bytes_len} bytes is not a whole number of at most {MAX_CLOUD_POINTS} points"
            ))
            .inside("data"));
        }
        let bytes = read_base64(data, bytes_len, &mut self.scratch)
            .map_err(|e| FieldError::new(e).inside("data"))?;
        for (p, b) in c.points.iter_mut().zip(bytes.chunks_exact(12)) {
            for (k, x) in p.iter_mut().enumerate() {
                *x = f32::from_le_bytes([b[4 * k], b[4 * k + 1], b[4 * k + 2], b[4 * k + 3]]);
            }
        }
        c.count = (bytes_len / 12) as u32;
        Ok(c)
    }
}

fn read_glance_header(obj: &Map<String, Value>, header: &mut Header) -> Result<(), FieldError> {
    let g = as_object(member(obj, "glance")?).map_err(|e| e.inside("glance"))?;
    read_member(g, "header", header).map_err(|e| e.inside("glance"))
}

fn tactile(v: &Value) -> Result<Box<TactileContacts>, FieldError> {
    let obj = as_object(v)?;
    let mut t = Box::<TactileContacts>::default();
    read_member(obj, "header", &mut t.header)?;
    read_member(obj, "touch", &mut t.touch)?;
    read_member(obj, "count", &mut t.count)?;
    read_member(obj, "action_index", &mut t.action_index)?;
    read_member(obj, "reserved", &mut t.reserved)?;
    read_member(obj, "angle", &mut t.angle)?;
    read_member(obj, "height", &mut t.height)?;
    let cells = member(obj, "cells")?
        .as_array()
        .ok_or_else(|| FieldError::new("expected an array").inside("cells"))?;
    if cells.len() != t.count as usize {
        return Err(
            FieldError::new(format!("{} cells but count is {}", cells.len(), t.count))
                .inside("cells"),
        );
    }
    read_prefix(&mut t.cells, cells).map_err(|e| e.inside("cells"))?;
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found by the `mcap` fuzz target (fuzz/corpus/mcap/regression-cloud-padding): point data
    /// of only padding made the length computation underflow.
    #[test]
    fn regression_cloud_data_of_only_padding_is_an_error() {
        let header =
            r#"{"seq":1,"stamp_ns":2,"source_stamp_ns":3,"schema_version":1,"reserved":0}"#;
        for data in ["=", "==", "=====", "A==="] {
            let json = format!(
                r#"{{"point_stride":12,"data":"{data}","glance":{{"header":{header},"after_touch":0,"eye":[1.0,2.0,3.0]}}}}"#
            );
            let e = Decoder::new()
                .decode(Stream::ObjectCloud, 0, json.as_bytes())
                .unwrap_err();
            assert_eq!(e.path, "data", "{data}: {e}");
        }
    }
}
