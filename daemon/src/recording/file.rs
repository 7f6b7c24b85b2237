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
        Ok(Self {
            path: path.to_path_buf(),
            data,
        })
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
        // chunk CRCs are checked, because zstd alone does not notice flipped bytes.
        let options = mcap::read::Options::IgnoreEndMagic | mcap::read::Options::ValidateChunkCrcs;
        let stream = mcap::MessageStream::new_with_options(&self.data, options).map_err(|source| {
            RecordingError::Mcap {
                path: self.path.clone(),
                what: "reading the header",
                source,
            }
        });
        Messages {
            path: &self.path,
            stream: Some(stream),
            decoder: Decoder::new(),
            index: 0,
            skipped: 0,
        }
    }
}

/// Iterator over a recording's messages, see [`RecordingReader::messages`].
pub struct Messages<'a> {
    path: &'a Path,
    stream: Option<Result<mcap::MessageStream<'a>, RecordingError>>,
    decoder: Decoder,
    index: u64,
    skipped: u64,
}

impl Messages<'_> {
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
            let stream = match self.stream.as_mut()? {
                Ok(s) => s,
                Err(_) => {
                    return self.stream.take().and_then(|r| r.err()).map(Err);
                }
            };
            let m = match stream.next()? {
                Ok(m) => m,
                Err(source) => {
                    self.stream = None;
                    return Some(Err(RecordingError::Mcap {
                        path: self.path.to_path_buf(),
                        what: "reading",
                        source,
                    }));
                }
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
