//! Foxglove's well-known schemas (RawImage, CameraCalibration, FrameTransform, PointCloud) in
//! their JSON encoding, so a recording opens in Foxglove as it is. The schemas follow the
//! field definitions published at <https://docs.foxglove.dev/docs/visualization/message-schemas>;
//! bytes are base64 strings, as Foxglove's JSON encoding requires.
//!
//! Each message also carries a `glance` object (header and the fields a Foxglove schema has
//! no place for) that Foxglove ignores and the replay reads, so nothing recorded is lost.

use base64::Engine as _;
use base64::engine::general_purpose::STANDARD;
use serde_json::{Value, json};

use super::json::write_key;

/// Schema name of images.
pub const RAW_IMAGE: &str = "foxglove.RawImage";
/// Schema name of camera intrinsics.
pub const CAMERA_CALIBRATION: &str = "foxglove.CameraCalibration";
/// Schema name of a transform between two frames.
pub const FRAME_TRANSFORM: &str = "foxglove.FrameTransform";
/// Schema name of point clouds.
pub const POINT_CLOUD: &str = "foxglove.PointCloud";

/// Foxglove's `NumericType` value for 32-bit floats (PackedElementField.type).
pub const FLOAT32: u32 = 7;

fn time_schema() -> Value {
    json!({
        "type": "object",
        "properties": {
            "sec": {"type": "integer", "minimum": 0},
            "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}
        }
    })
}

fn xyz_schema(names: &[&str]) -> Value {
    let mut props = serde_json::Map::new();
    for n in names {
        props.insert((*n).to_string(), json!({"type": "number"}));
    }
    json!({"type": "object", "properties": props})
}

fn bytes_schema() -> Value {
    json!({"type": "string", "contentEncoding": "base64"})
}

fn with_glance(mut schema: Value, title: &str, glance: Value) -> Value {
    schema["title"] = json!(title);
    schema["$comment"] =
        json!("Foxglove well-known schema; `glance` carries glance's header and extra fields");
    schema["properties"]["glance"] = glance;
    schema
}

/// JSON Schema of `foxglove.RawImage`, with a `glance` extension described by `glance`.
pub fn raw_image_schema(glance: Value) -> Value {
    with_glance(
        json!({
            "type": "object",
            "properties": {
                "timestamp": time_schema(),
                "frame_id": {"type": "string"},
                "width": {"type": "integer", "minimum": 0},
                "height": {"type": "integer", "minimum": 0},
                "encoding": {"type": "string"},
                "step": {"type": "integer", "minimum": 0},
                "data": bytes_schema()
            }
        }),
        RAW_IMAGE,
        glance,
    )
}

/// JSON Schema of `foxglove.CameraCalibration`.
pub fn camera_calibration_schema(glance: Value) -> Value {
    let floats = |n: usize| json!({"type": "array", "items": {"type": "number"}, "minItems": n, "maxItems": n});
    with_glance(
        json!({
            "type": "object",
            "properties": {
                "timestamp": time_schema(),
                "frame_id": {"type": "string"},
                "width": {"type": "integer", "minimum": 0},
                "height": {"type": "integer", "minimum": 0},
                "distortion_model": {"type": "string"},
                "D": {"type": "array", "items": {"type": "number"}},
                "K": floats(9),
                "R": floats(9),
                "P": floats(12)
            }
        }),
        CAMERA_CALIBRATION,
        glance,
    )
}

/// JSON Schema of `foxglove.FrameTransform`.
pub fn frame_transform_schema(glance: Value) -> Value {
    with_glance(
        json!({
            "type": "object",
            "properties": {
                "timestamp": time_schema(),
                "parent_frame_id": {"type": "string"},
                "child_frame_id": {"type": "string"},
                "translation": xyz_schema(&["x", "y", "z"]),
                "rotation": xyz_schema(&["x", "y", "z", "w"])
            }
        }),
        FRAME_TRANSFORM,
        glance,
    )
}

/// JSON Schema of `foxglove.PointCloud`.
pub fn point_cloud_schema(glance: Value) -> Value {
    with_glance(
        json!({
            "type": "object",
            "properties": {
                "timestamp": time_schema(),
                "frame_id": {"type": "string"},
                "pose": {
                    "type": "object",
                    "properties": {
                        "position": xyz_schema(&["x", "y", "z"]),
                        "orientation": xyz_schema(&["x", "y", "z", "w"])
                    }
                },
                "point_stride": {"type": "integer", "minimum": 0},
                "fields": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "properties": {
                            "name": {"type": "string"},
                            "offset": {"type": "integer", "minimum": 0},
                            "type": {"type": "integer", "minimum": 0, "maximum": 8}
                        }
                    }
                },
                "data": bytes_schema()
            }
        }),
        POINT_CLOUD,
        glance,
    )
}

/// Writes `"timestamp":{"sec":…,"nsec":…}` (first key of an object).
pub fn write_timestamp(out: &mut String, stamp_ns: u64) {
    use std::fmt::Write as _;
    write_key(out, "timestamp", true);
    let _ = write!(
        out,
        "{{\"sec\":{},\"nsec\":{}}}",
        stamp_ns / 1_000_000_000,
        stamp_ns % 1_000_000_000
    );
}

/// Bytes per base64 block on the stack: a multiple of 3, so blocks concatenate without
/// padding in between.
const BLOCK: usize = 3 * 1024;

/// Appends `bytes` (produced by `fill`, up to `len` of them) as one base64 string, through a
/// stack buffer: an image never needs a second heap copy.
pub fn write_base64(out: &mut String, len: usize, mut fill: impl FnMut(usize, &mut [u8])) {
    out.reserve(len.div_ceil(3) * 4 + 2);
    out.push('"');
    let mut block = [0u8; BLOCK];
    let mut at = 0;
    while at < len {
        let n = BLOCK.min(len - at);
        fill(at, &mut block[..n]);
        STANDARD.encode_string(&block[..n], out);
        at += n;
    }
    out.push('"');
}

/// Decodes a base64 string into `scratch` (cleared first) and checks its length.
pub fn read_base64<'a>(
    s: &str,
    expected: usize,
    scratch: &'a mut Vec<u8>,
) -> Result<&'a [u8], String> {
    scratch.clear();
    STANDARD
        .decode_vec(s.as_bytes(), scratch)
        .map_err(|e| format!("bad base64 data: {e}"))?;
    if scratch.len() != expected {
        return Err(format!(
            "{} bytes of data, expected {expected}",
            scratch.len()
        ));
    }
    Ok(scratch)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_blocks_concatenate() {
        let data: Vec<u8> = (0..10_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut s = String::new();
        write_base64(&mut s, data.len(), |at, dst| {
            dst.copy_from_slice(&data[at..at + dst.len()])
        });
        assert_eq!(s, format!("\"{}\"", STANDARD.encode(&data)));
        let mut scratch = Vec::new();
        let inner = &s[1..s.len() - 1];
        assert_eq!(
            read_base64(inner, data.len(), &mut scratch).unwrap(),
            &data[..]
        );
        assert!(read_base64(inner, 10, &mut scratch).is_err());
        assert!(read_base64("not base64!", 3, &mut scratch).is_err());
    }
}
