//! Recordings: arbitrary bytes read as an MCAP file through `RecordingReader` (every item of
//! `messages()` is a message or an error, and the iteration ends), or arbitrary JSON payloads
//! fed straight to `Decoder::decode` for a chosen stream and channel (most fuzz inputs would
//! never get past the MCAP layer's CRCs and zstd). Nothing may panic; every decoded message
//! belongs to the stream it was decoded for, and validating it must not panic either.
//!
//! Input: first byte even → the rest is an MCAP file. Odd → the rest is up to four payloads
//! separated by `0xFF` (never part of UTF-8 JSON), each starting with a stream byte and a
//! channel byte, all given to one decoder (so that an RGB-D frame's two images can meet).
#![no_main]

use std::path::Path;

use glance::recording::{Decoder, Message, RecordingReader, Stream};
use glance_fuzz::split_selector;
use glance_ipc::WrenchLimits;
use libfuzzer_sys::fuzz_target;

fn check(message: &Message) {
    let _ = message.header();
    // The validators are what a replay runs on each message before publishing it.
    let _ = match message {
        Message::Wrench(m) => m.validate(&WrenchLimits::default()),
        Message::Grasp(m) => m.validate(),
        Message::ObjectCloud(m) => m.validate(),
        Message::Tactile(m) => m.validate(),
        Message::GateVerdict(m) => m.validate(),
        _ => Ok(()),
    };
}

fn file(bytes: &[u8]) {
    let reader = RecordingReader::from_bytes(Path::new("fuzz.mcap"), bytes.to_vec());
    let mut messages = reader.messages();
    // Errors are what a damaged file should give; only the messages are checked further.
    for m in messages.by_ref().flatten() {
        check(&m.message);
    }
    let _ = (messages.skipped(), messages.incomplete_frames());
}

fn payloads(bytes: &[u8]) {
    let mut decoder = Decoder::new();
    for part in bytes.split(|&b| b == 0xFF).take(4) {
        let [s, c, json @ ..] = part else {
            continue;
        };
        let stream = Stream::ALL[*s as usize % Stream::ALL.len()];
        // One channel index past the stream's last, to reach the fall-through arm.
        let channel = *c as usize % (stream.channels().len() + 1);
        if let Ok(Some(message)) = decoder.decode(stream, channel, json) {
            assert_eq!(message.stream(), stream);
            check(&message);
        }
    }
    let _ = decoder.incomplete_frames();
}

fuzz_target!(|data: &[u8]| {
    let Some((selector, rest)) = split_selector(data) else {
        return;
    };
    if selector % 2 == 0 {
        file(rest);
    } else {
        payloads(rest);
    }
});
