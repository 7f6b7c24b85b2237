//! MCAP files of glance streams: a writer with zstd chunks and a reader that tolerates a
//! truncated or damaged file (it yields every message before the damage, then the error).

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use glance_ipc::ServicePrefix;

use super::decode::{Decoder, Message};
use super::json::FieldError;
use super::streams::{Recorded, Stream};

/// MCAP profile string of glance recordings (no ROS message definitions involved).
pub const PROFILE: &str = "";
/// Channel metadata key naming the glance stream.
pub const STREAM_KEY: &str = "glance.stream";
/// Channel metadata key naming the channel within the stream.
pub const CHANNEL_KEY: &str = "glance.channel";
/// Channel metadata key with the service prefix.
pub const PREFIX_KEY: &str = "glance.prefix";

/// Errors reading or writing a recording.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    /// The file could not be opened, read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The MCAP layer failed (a truncated or corrupt file when reading).
    #[error("{path}: MCAP {what}: {source}")]
    Mcap {
        /// The file.
        path: PathBuf,
        /// What was being done.
        what: &'static str,
        /// The cause.
        source: mcap::McapError,
    },
    /// The file is damaged where the MCAP reader cannot be trusted to notice (see
    /// [`RecordingReader::messages`]).
    #[error("{path}: byte {offset}: {message}")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// Where, in bytes from the start of the file.
        offset: usize,
        /// What is wrong.
        message: String,
    },
    /// A message's content could not be decoded.
    #[error("{path}: message {index} on {topic}: {error}")]
    Decode {
        /// The file.
        path: PathBuf,
        /// Topic of the message.
        topic: String,
        /// Index of the message in the file (0-based, over all channels).
        index: u64,
        /// What was wrong.
        error: FieldError,
    },
}

/// Messages written per stream.
pub type StreamCounts = BTreeMap<Stream, u64>;

/// Writes glance messages to an MCAP file: JSON messages, zstd-compressed chunks, a summary
/// with statistics and indexes.
pub struct RecordingWriter {
    path: PathBuf,
    prefix: String,
    mcap: mcap::Writer<BufWriter<File>>,
    channels: HashMap<(Stream, usize), u16>,
    counts: StreamCounts,
    buf: String,
}

impl RecordingWriter {
    /// Creates (or replaces) `path` for streams of the glance instance `prefix`.
    pub fn create(path: &Path, prefix: &ServicePrefix) -> Result<Self, RecordingError> {
        let file = File::create(path).map_err(|source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mcap = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile(PROFILE)
            .library(concat!("glance ", env!("CARGO_PKG_VERSION")))
            .chunk_size(Some(4 << 20))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|source| RecordingError::Mcap {
                path: path.to_path_buf(),
                what: "writing the header",
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            prefix: prefix.as_str().to_string(),
            mcap,
            channels: HashMap::new(),
            counts: StreamCounts::new(),
            buf: String::with_capacity(1 << 16),
        })
    }

    fn mcap_err(&self, what: &'static str) -> impl FnOnce(mcap::McapError) -> RecordingError {
        let path = self.path.clone();
        move |source| RecordingError::Mcap { path, what, source }
    }

    fn channel(&mut self, stream: Stream, index: usize) -> Result<u16, RecordingError> {
        if let Some(id) = self.channels.get(&(stream, index)) {
            return Ok(*id);
        }
        let spec = stream.channels()[index];
        let schema = serde_json::to_vec(&stream.schema(index)).unwrap_or_default();
        let schema_id = self
            .mcap
            .add_schema(spec.schema_name, "jsonschema", &schema)
            .map_err(self.mcap_err("adding a schema"))?;
        let mut topic = format!("/{}/{}", self.prefix, stream.service_leaf());
        if !spec.suffix.is_empty() {
            topic.push('/');
            topic.push_str(spec.suffix);
        }
        let metadata = BTreeMap::from([
            (STREAM_KEY.to_string(), stream.name().to_string()),
            (CHANNEL_KEY.to_string(), spec.suffix.to_string()),
            (PREFIX_KEY.to_string(), self.prefix.clone()),
        ]);
        let id = self
            .mcap
            .add_channel(schema_id, &topic, "json", &metadata)
            .map_err(self.mcap_err("adding a channel"))?;
        self.channels.insert((stream, index), id);
        Ok(id)
    }

    /// Writes `msg`, received at `log_time_ns` (glance's monotonic clock), to every channel of
    /// its stream. MCAP's publish time is the message's own stamp, its sequence the low 32 bits
    /// of the header's (the full number is in the JSON).
    pub fn write<M: Recorded>(&mut self, log_time_ns: u64, msg: &M) -> Result<(), RecordingError> {
        let header = *msg.header();
        for index in 0..M::STREAM.channels().len() {
            let channel_id = self.channel(M::STREAM, index)?;
            self.buf.clear();
            msg.encode(index, &mut self.buf);
            let h = mcap::records::MessageHeader {
                channel_id,
                sequence: header.seq as u32,
                log_time: log_time_ns,
                publish_time: header.stamp_ns,
            };
            self.mcap
                .write_to_known_channel(&h, self.buf.as_bytes())
                .map_err(self.mcap_err("writing a message"))?;
        }
        *self.counts.entry(M::STREAM).or_default() += 1;
        Ok(())
    }

    /// Writes channel `channel` of a message of `stream` that was already encoded (with
    /// [`Recorded::encode`]), e.g. on another thread. Counts the message once, on channel 0.
    pub fn write_encoded(
        &mut self,
        stream: Stream,
        channel: usize,
        log_time_ns: u64,
        header: &glance_ipc::Header,
        json: &[u8],
    ) -> Result<(), RecordingError> {
        let channel_id = self.channel(stream, channel)?;
        let h = mcap::records::MessageHeader {
            channel_id,
            sequence: header.seq as u32,
            log_time: log_time_ns,
            publish_time: header.stamp_ns,
        };
        self.mcap
            .write_to_known_channel(&h, json)
            .map_err(self.mcap_err("writing a message"))?;
        if channel == 0 {
            *self.counts.entry(stream).or_default() += 1;
        }
        Ok(())
    }

    /// Messages written so far, per stream.
    pub fn counts(&self) -> &StreamCounts {
        &self.counts
    }

    /// Ends the current chunk and flushes it, so a reader (or a crash) sees everything
    /// written so far.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.mcap.flush().map_err(self.mcap_err("flushing"))
    }

    /// Writes the summary and closes the file.
    pub fn finish(mut self) -> Result<StreamCounts, RecordingError> {
        self.mcap.finish().map_err(self.mcap_err("finishing"))?;
        Ok(std::mem::take(&mut self.counts))
    }
}

/// One message read from a recording.
#[derive(Debug)]
pub struct RecordedMessage {
    /// When the recorder received it, ns (glance's monotonic clock at recording time).
    pub log_time_ns: u64,
    /// The message's own stamp, ns.
    pub publish_time_ns: u64,
    /// The message.
    pub message: Message,
}

/// A recording opened for reading (the whole file in memory).
pub struct RecordingReader {
    path: PathBuf,
    data: Vec<u8>,
}

impl RecordingReader {
    /// Reads `path`.
    pub fn open(path: &Path) -> Result<Self, RecordingError> {
        let data = std::fs::read(path).map_err(|source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Self::from_bytes(path, data))
    }

    /// A recording already in memory; `path` names it in errors.
    pub fn from_bytes(path: &Path, data: Vec<u8>) -> Self {
        Self {
            path: path.to_path_buf(),
            data,
        }
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The glance messages in file order. A damaged message is an `Err` item and reading goes
    /// on; a damaged or truncated file ends with one `Err` item after the last readable
    /// message. Channels that are not glance's are skipped.
    pub fn messages(&self) -> Messages<'_> {
        // A file that does not end cleanly (truncated) is read up to its last whole chunk;
        // chunk CRCs are checked, because zstd alone does not notice flipped bytes. Records
        // and chunks are capped (mcap's `MessageStream` caps nothing, so a damaged chunk
        // header's uncompressed size was allocated as it stood, aborting the process). Only
        // the records that messages need are parsed, see [`Messages::next_mcap`].
        let options = mcap::sans_io::LinearReaderOptions::default()
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(MAX_RECORD_BYTES);
        // The reader gets the file up to the first place it would misread, if any; that
        // place's error comes after the messages before it.
        let damage = overrunning_chunk(&self.data);
        let readable = damage.as_ref().map_or(self.data.len(), |d| d.0);
        Messages {
            path: &self.path,
            unread: &self.data[..readable],
            damage,
            reader: Some(mcap::sans_io::LinearReader::new_with_options(options)),
            channels: mcap::read::ChannelAccumulator::default(),
            decoder: Decoder::new(),
            index: 0,
            skipped: 0,
        }
    }
}

/// Largest record, or chunk before or after decompression, that a recording may hold: 16 times
/// the 4 MiB chunks [`RecordingWriter`] closes (a chunk ends after the message that takes it
/// past 4 MiB, and the largest message, a 640×480 colour image, is under 1.3 MB of JSON).
const MAX_RECORD_BYTES: usize = 64 << 20;

/// The first uncompressed chunk (compression `""`) whose records overrun it, as the offset of
/// the bad record and what is wrong. mcap 0.26 subtracts each record's length from what is
/// left of such a chunk without checking it: past zero, that is a panic where overflow checks
/// are on and a misread file where not. Only the records' framing is walked (opcode u8,
/// length u64, body), nothing is copied; anything else that is malformed is left to the
/// reader, and so is the summary after the data end record.
fn overrunning_chunk(data: &[u8]) -> Option<(usize, String)> {
    const CHUNK: u8 = 0x06;
    const DATA_END: u8 = 0x0F;
    let u64_at = |at: usize| -> Option<u64> {
        let bytes = data.get(at..at.checked_add(8)?)?;
        Some(u64::from_le_bytes(bytes.try_into().ok()?))
    };
    let mut at = 8; // after the magic
    loop {
        let opcode = *data.get(at)?;
        if opcode == DATA_END {
            return None;
        }
        let body = at.checked_add(9)?;
        let end = body.checked_add(usize::try_from(u64_at(at + 1)?).ok()?)?;
        if opcode == CHUNK {
            // Start time, end time, uncompressed size (u64 each), CRC (u32), compression (u32
            // length and text), records length (u64), records.
            let name = data.get(body.checked_add(28)?..body.checked_add(32)?)?;
            let name_len = u32::from_le_bytes(name.try_into().ok()?) as usize;
            let size_at = body.checked_add(32)?.checked_add(name_len)?;
            let mut left = u64_at(size_at)?;
            let mut r = size_at.checked_add(8)?;
            if name_len == 0 && usize::try_from(left).ok()?.checked_add(r)? <= end {
                while left > 0 {
                    let bad = |what: String| {
                        Some((r, format!("uncompressed chunk at byte {at}: {what}")))
                    };
                    // A file that ends inside the chunk is the reader's to report.
                    if data.len() < r.checked_add(9)? {
                        return None;
                    }
                    if left < 9 {
                        return bad(format!("{left} bytes left, too few for a record"));
                    }
                    let len = u64_at(r + 1)?;
                    if len > left - 9 {
                        return bad(format!("a record of {len} bytes, {} left", left - 9));
                    }
                    left -= 9 + len;
                    r = r.checked_add(9 + len as usize)?;
                }
            }
        }
        at = end;
    }
}

/// Iterator over a recording's messages, see [`RecordingReader::messages`].
pub struct Messages<'a> {
    path: &'a Path,
    /// The part of the file not handed to `reader` yet.
    unread: &'a [u8],
    /// Where the file stops being readable ([`overrunning_chunk`]), reported at the end.
    damage: Option<(usize, String)>,
    /// `None` once the file is read or has failed.
    reader: Option<mcap::sans_io::LinearReader>,
    /// Schemas and channels read so far.
    channels: mcap::read::ChannelAccumulator<'static>,
    decoder: Decoder,
    index: u64,
    skipped: u64,
}

impl Messages<'_> {
    /// The next MCAP message, feeding `reader` from `unread`; `None` at the end, after which
    /// `reader` is gone. Schemas and channels are checked as mcap's `MessageStream` does
    /// (schema ID 0 is invalid, a redefinition must match, a channel's schema and a
    /// message's channel must come first); no other record is parsed: mcap 0.26 panics
    /// parsing a damaged attachment, and glance needs none of them. Reading ends at the data
    /// end record (the summary after it only repeats schemas and channels; one inside a
    /// chunk, which the format forbids, ends it too).
    fn next_mcap(&mut self) -> Option<Result<mcap::Message<'static>, RecordingError>> {
        use mcap::records::{Record, op};
        use mcap::sans_io::LinearReadEvent;
        let Some(reader) = self.reader.as_mut() else {
            return self.damaged();
        };
        let next = loop {
            let (opcode, data) = match reader.next_event() {
                None => break None,
                Some(Err(e)) => break Some(Err(e)),
                Some(Ok(LinearReadEvent::ReadRequest(need))) => {
                    // Never more than the file has left (a damaged length asks for more).
                    let n = need.min(self.unread.len());
                    reader.insert(n).copy_from_slice(&self.unread[..n]);
                    reader.notify_read(n);
                    self.unread = &self.unread[n..];
                    continue;
                }
                Some(Ok(LinearReadEvent::Record { opcode, data })) => (opcode, data),
            };
            let record = match opcode {
                op::DATA_END => break None,
                op::SCHEMA | op::CHANNEL | op::MESSAGE => mcap::parse_record(opcode, data),
                _ => continue,
            };
            let checked = match record {
                Ok(Record::Schema { header, data }) => self
                    .channels
                    .add_schema(header, std::borrow::Cow::Owned(data.into_owned())),
                Ok(Record::Channel(channel)) => self.channels.add_channel(channel),
                Ok(Record::Message { header, data }) => {
                    break Some(match self.channels.get(header.channel_id) {
                        Some(channel) => Ok(mcap::Message {
                            channel,
                            sequence: header.sequence,
                            log_time: header.log_time,
                            publish_time: header.publish_time,
                            data: std::borrow::Cow::Owned(data.into_owned()),
                        }),
                        None => Err(mcap::McapError::UnknownChannel(
                            header.sequence,
                            header.channel_id,
                        )),
                    });
                }
                Ok(_) => Ok(()),
                Err(e) => Err(e),
            };
            if let Err(e) = checked {
                break Some(Err(e));
            }
        };
        match next {
            Some(Ok(m)) => Some(Ok(m)),
            Some(Err(source)) => {
                self.reader = None;
                // Running out where the file was cut off is the damage's error.
                if self.unread.is_empty() && self.damage.is_some() {
                    return self.damaged();
                }
                self.damage = None;
                Some(Err(RecordingError::Mcap {
                    path: self.path.to_path_buf(),
                    what: "reading",
                    source,
                }))
            }
            None => {
                self.reader = None;
                self.damaged()
            }
        }
    }

    /// The damage's error, once.
    fn damaged(&mut self) -> Option<Result<mcap::Message<'static>, RecordingError>> {
        let (offset, message) = self.damage.take()?;
        Some(Err(RecordingError::Damaged {
            path: self.path.to_path_buf(),
            offset,
            message,
        }))
    }

    /// Messages on channels that are not glance's.
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// RGB-D frames of which only one image was in the file.
    pub fn incomplete_frames(&self) -> u64 {
        self.decoder.incomplete_frames()
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<RecordedMessage, RecordingError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let m = match self.next_mcap()? {
                Ok(m) => m,
                Err(e) => return Some(Err(e)),
            };
            let index = self.index;
            self.index += 1;
            let meta = &m.channel.metadata;
            let Some(stream_kind) = meta.get(STREAM_KEY).and_then(|s| Stream::parse(s)) else {
                self.skipped += 1;
                continue;
            };
            let suffix = meta.get(CHANNEL_KEY).map(String::as_str).unwrap_or("");
            let Some(channel) = stream_kind
                .channels()
                .iter()
                .position(|c| c.suffix == suffix)
            else {
                self.skipped += 1;
                continue;
            };
            match self.decoder.decode(stream_kind, channel, &m.data) {
                Ok(Some(message)) => {
                    return Some(Ok(RecordedMessage {
                        log_time_ns: m.log_time,
                        publish_time_ns: m.publish_time,
                        message,
                    }));
                }
                Ok(None) => continue,
                Err(error) => {
                    return Some(Err(RecordingError::Decode {
                        path: self.path.to_path_buf(),
                        topic: m.channel.topic.clone(),
                        index,
                        error,
                    }));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use glance_ipc::{Header, WrenchSample};

    use super::*;

    /// A recording of `n` wrench samples, as bytes.
    fn recording(n: u64) -> Vec<u8> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("w.mcap");
        let mut w = RecordingWriter::create(&path, &ServicePrefix::new("t").unwrap()).unwrap();
        for seq in 0..n {
            let sample = WrenchSample {
                header: Header::new(seq, seq, seq),
                ..Default::default()
            };
            w.write(seq, &sample).unwrap();
        }
        w.finish().unwrap();
        std::fs::read(&path).unwrap()
    }

    /// Offset of the body of the first top-level record with `opcode` (MCAP: 8 magic bytes,
    /// then records of opcode u8, body length u64, body).
    fn record_body(data: &[u8], opcode: u8) -> usize {
        let mut at = 8;
        loop {
            let len = u64::from_le_bytes(data[at + 1..at + 9].try_into().unwrap()) as usize;
            if data[at] == opcode {
                return at + 9;
            }
            at += 9 + len;
        }
    }

    fn read_all(data: Vec<u8>) -> Vec<Result<RecordedMessage, RecordingError>> {
        RecordingReader::from_bytes(Path::new("bad.mcap"), data)
            .messages()
            .collect()
    }

    /// Found by the `mcap` fuzz target (fuzz/corpus/mcap/regression-huge-chunk): a chunk
    /// header claiming 4 EB uncompressed was allocated as it stood, which aborts the process.
    #[test]
    fn regression_huge_chunk_or_record_length_is_an_error_naming_the_file() {
        let good = recording(3);
        assert_eq!(read_all(good.clone()).len(), 3);
        // Chunk: start and end time, then the uncompressed size.
        let mut data = good.clone();
        let at = record_body(&data, 0x06) + 16;
        data[at..at + 8].copy_from_slice(&(1u64 << 62).to_le_bytes());
        let items = read_all(data);
        let e = items.last().unwrap().as_ref().unwrap_err().to_string();
        assert!(e.starts_with("bad.mcap: MCAP reading:"), "{e}");
        // A record (the header) whose length is beyond the file.
        let mut data = good;
        data[9..17].copy_from_slice(&(1u64 << 62).to_le_bytes());
        let items = read_all(data);
        assert_eq!(items.len(), 1);
        let e = items[0].as_ref().unwrap_err().to_string();
        assert!(e.starts_with("bad.mcap: MCAP reading:"), "{e}");
    }

    /// Found by the `mcap` fuzz target (fuzz/corpus/mcap/regression-uncompressed-chunk-overrun):
    /// a record longer than the rest of its uncompressed chunk made mcap subtract past zero.
    #[test]
    fn regression_record_overrunning_an_uncompressed_chunk_is_an_error_at_its_byte() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("u.mcap");
        let file = std::io::BufWriter::new(File::create(&path).unwrap());
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(file)
            .unwrap();
        let channel = w
            .add_channel(0, "/other", "json", &BTreeMap::new())
            .unwrap();
        for sequence in 0..2 {
            let h = mcap::records::MessageHeader {
                channel_id: channel,
                sequence,
                log_time: 1,
                publish_time: 1,
            };
            w.write_to_known_channel(&h, b"{}").unwrap();
        }
        w.finish().unwrap();
        drop(w);
        let good = std::fs::read(&path).unwrap();
        let reader = RecordingReader::from_bytes(Path::new("u.mcap"), good.clone());
        let mut messages = reader.messages();
        assert!(messages.by_ref().next().is_none());
        assert_eq!(messages.skipped(), 2);
        // The chunk's first record: after the chunk header with an empty compression name.
        let first = record_body(&good, 0x06) + 32 + 8;
        let left = u64::from_le_bytes(good[first - 8..first].try_into().unwrap());
        // One byte more than the chunk has (the file has more after it), and far more.
        for len in [left - 8, 1 << 62] {
            let mut data = good.clone();
            data[first + 1..first + 9].copy_from_slice(&len.to_le_bytes());
            let items = read_all(data);
            assert_eq!(items.len(), 1);
            let e = items[0].as_ref().unwrap_err().to_string();
            assert!(
                e.starts_with(&format!(
                    "bad.mcap: byte {first}: uncompressed chunk at byte"
                )),
                "{e}"
            );
        }
        // 5 more bytes at the end of the chunk's records: too few for another record.
        let mut data = good.clone();
        let end = first + left as usize;
        data.splice(end..end, [0; 5]);
        data[first - 8..first].copy_from_slice(&(left + 5).to_le_bytes());
        let chunk = record_body(&good, 0x06);
        let chunk_len = u64::from_le_bytes(good[chunk - 8..chunk].try_into().unwrap());
        data[chunk - 8..chunk].copy_from_slice(&(chunk_len + 5).to_le_bytes());
        let e = read_all(data.clone())
            .pop()
            .unwrap()
            .unwrap_err()
            .to_string();
        assert!(e.starts_with(&format!("bad.mcap: byte {end}: ")), "{e}");
        // … and the file ends there: the reader's error, not a slice past the end.
        data.truncate(end + 4);
        let e = read_all(data).pop().unwrap().unwrap_err().to_string();
        assert!(e.starts_with("bad.mcap: MCAP reading:"), "{e}");
    }

    /// Found by the `mcap` fuzz target (fuzz/corpus/mcap/regression-short-attachment): mcap
    /// 0.26 slices a too short attachment record out of range (a panic). glance needs no
    /// attachments, so it does not parse them.
    #[test]
    fn regression_short_attachment_is_skipped() {
        let good = recording(3);
        let header = record_body(&good, 0x01);
        let header_len = u64::from_le_bytes(good[header - 8..header].try_into().unwrap());
        let at = header + header_len as usize;
        // Two times, an empty name and media type, a data length: 32 bytes, then no CRC.
        let mut attachment = vec![0x09];
        attachment.extend_from_slice(&33u64.to_le_bytes());
        attachment.extend_from_slice(&[0; 33]);
        let mut data = good;
        data.splice(at..at, attachment);
        let items = read_all(data);
        assert_eq!(items.len(), 3);
        assert!(items.iter().all(Result::is_ok));
    }
}
