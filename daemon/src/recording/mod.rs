//! Recordings of glance streams in MCAP (<https://mcap.dev>): what `glance record` writes,
//! `glance replay` and `glanced --offline` read, and Foxglove opens as it is.
//!
//! Each stream (a glance service) becomes one or more MCAP channels with topic
//! `/<prefix>/<service>[/<part>]`, JSON messages and a JSON Schema: Foxglove's well-known
//! schemas where one fits (RawImage for colour and depth, CameraCalibration, FrameTransform
//! for camera poses, PointCloud for object clouds), glance's own otherwise. Every message
//! keeps the full glance header, so a recording replays exactly. No IPC in here.

mod decode;
mod fields;
mod file;
mod foxglove;
pub mod json;
mod streams;

pub use decode::{Decoder, Message};
pub use file::{
    CHANNEL_KEY, Messages, PREFIX_KEY, RecordedMessage, RecordingError, RecordingReader,
    RecordingWriter, STREAM_KEY, StreamCounts,
};
pub use streams::{ChannelSpec, Recorded, Stream};
