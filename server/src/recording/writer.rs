//! The writer thread: items from the bounded queue into the MCAP file, zstd chunks of at
//! most [`CHUNK_BYTES`], each chunk closed and flushed to the file at least every
//! [`FLUSH_PERIOD`], so that a process killed mid-mission leaves a file that reads back up
//! to its last chunk (docs/mcap.md, "Crash safety").

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mcap::records::MessageHeader;

use super::channels::{self, ChannelDef};
use super::messages::{encode_frame, FrameKind};
use super::recorder::{Closing, Item, MissionHeader, RawChannelInfo, RecordingStats};
use super::RecordingError;

/// Target size of a chunk before compression.
pub const CHUNK_BYTES: u64 = 256 * 1024;
/// An open chunk is closed and written out at least this often.
pub const FLUSH_PERIOD: Duration = Duration::from_secs(1);
/// Channels of other producers (the foxglove sink) the log takes; later ones are dropped.
pub const MAX_RAW_CHANNELS: usize = 256;

type McapWriter = mcap::Writer<BufWriter<File>>;

#[derive(Debug)]
pub(super) struct WriterSetup {
    pub writer: Writer,
    pub stats: Arc<RecordingStats>,
    pub path: PathBuf,
}

/// The open file, with the log's own channels registered.
pub(super) struct Writer {
    mcap: McapWriter,
    own: HashMap<&'static str, u16>,
    raw: HashMap<RawChannelInfo, u16>,
    sequence: u32,
    unflushed_bytes: u64,
}

impl std::fmt::Debug for Writer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Writer")
            .field("channels", &(self.own.len() + self.raw.len()))
            .finish_non_exhaustive()
    }
}

fn ns(t_s: f64) -> u64 {
    // Mission time is never negative; a bad stamp logs at 0 rather than wrapping.
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round().min(u64::MAX as f64) as u64
    } else {
        0
    }
}

fn wall_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos().min(u128::from(u64::MAX)) as u64)
}

/// Creates the file and writes what comes before the first message.
pub(super) fn open(path: &Path, header: &MissionHeader) -> Result<Writer, RecordingError> {
    let label = path.display().to_string();
    let io = |e: std::io::Error| RecordingError::Io(label.clone(), e);
    let mc = |e: mcap::McapError| RecordingError::Mcap(label.clone(), e);
    let file = File::create(path).map_err(io)?;
    let options = mcap::WriteOptions::new()
        .compression(Some(mcap::Compression::Zstd))
        .profile(channels::PROFILE)
        .library(channels::LIBRARY)
        .chunk_size(Some(CHUNK_BYTES))
        // Compression on this thread only: the machine's cores are the mission's.
        .compression_threads(0)
        .compression_level(1);
    let mut mcap = options.create(BufWriter::new(file)).map_err(mc)?;
    let mut own = HashMap::new();
    for def in channels::all() {
        own.insert(def.topic, register(&mut mcap, &def).map_err(mc)?);
    }
    let mut metadata = header.metadata.clone();
    metadata.insert("format".into(), channels::LIBRARY.into());
    metadata.insert("format_version".into(), channels::FORMAT_VERSION.into());
    metadata.insert("recorded_at_unix_ns".into(), wall_ns().to_string());
    mcap.write_metadata(&mcap::records::Metadata {
        name: channels::META_MISSION.into(),
        metadata,
    })
    .map_err(mc)?;
    for (name, data) in &header.attachments {
        attach(&mut mcap, name, data).map_err(mc)?;
    }
    // The header, metadata and attachments are on disk before the mission starts.
    mcap.flush().map_err(mc)?;
    Ok(Writer {
        mcap,
        own,
        raw: HashMap::new(),
        sequence: 0,
        unflushed_bytes: 0,
    })
}

fn register(mcap: &mut McapWriter, def: &ChannelDef) -> mcap::McapResult<u16> {
    let schema = mcap.add_schema(
        def.schema_name,
        channels::SCHEMA_ENCODING,
        def.schema.as_bytes(),
    )?;
    mcap.add_channel(
        schema,
        def.topic,
        channels::MESSAGE_ENCODING,
        &BTreeMap::new(),
    )
}

fn attach(mcap: &mut McapWriter, name: &str, data: &[u8]) -> mcap::McapResult<()> {
    let now = wall_ns();
    mcap.attach(&mcap::Attachment {
        log_time: now,
        create_time: now,
        name: name.into(),
        media_type: channels::JSON_MEDIA_TYPE.into(),
        data: std::borrow::Cow::Borrowed(data),
    })
}

impl Writer {
    fn message(&mut self, channel_id: u16, log_time: u64, data: &[u8]) -> mcap::McapResult<()> {
        self.sequence = self.sequence.wrapping_add(1);
        self.unflushed_bytes += data.len() as u64;
        self.mcap.write_to_known_channel(
            &MessageHeader {
                channel_id,
                sequence: self.sequence,
                log_time,
                publish_time: log_time,
            },
            data,
        )
    }

    fn own(&mut self, topic: &'static str, log_time: u64, data: &[u8]) -> mcap::McapResult<()> {
        // Every own topic was registered in `open`.
        let id = self.own.get(topic).copied().unwrap_or_default();
        self.message(id, log_time, data)
    }

    /// Writes one item; `Ok(false)` when the item was not writable (bad JSON), counted.
    fn item(&mut self, item: Item) -> Result<bool, String> {
        let json = |r: serde_json::Result<Vec<u8>>| r.map_err(|e| e.to_string());
        match item {
            Item::Frame { seq, frame } => {
                let topic = channels::frame_channel(FrameKind::of(&frame)).topic;
                let data = json(encode_frame(seq, &frame))?;
                self.own(topic, ns(frame.stamp_s()), &data)
                    .map_err(|e| e.to_string())?;
            }
            Item::Commands(c) => {
                let data = json(serde_json::to_vec(&c))?;
                self.own(channels::COMMANDS, ns(c.t_s), &data)
                    .map_err(|e| e.to_string())?;
            }
            Item::Decision(d) => {
                let data = json(serde_json::to_vec(&d))?;
                self.own(channels::DECISIONS, ns(d.t_s), &data)
                    .map_err(|e| e.to_string())?;
            }
            Item::Weights(w) => {
                let data = json(serde_json::to_vec(&w))?;
                self.own(channels::WEIGHTS, ns(w.t_s), &data)
                    .map_err(|e| e.to_string())?;
            }
            Item::Operator(o) => {
                let data = json(serde_json::to_vec(&o))?;
                self.own(channels::OPERATOR, ns(o.t_s), &data)
                    .map_err(|e| e.to_string())?;
            }
            Item::Raw(m) => {
                let id = match self.raw.get(m.channel.as_ref()) {
                    Some(id) => *id,
                    None if self.raw.len() >= MAX_RAW_CHANNELS => return Ok(false),
                    None => {
                        let id = self.add_raw(&m.channel).map_err(|e| e.to_string())?;
                        self.raw.insert(m.channel.as_ref().clone(), id);
                        id
                    }
                };
                self.message(id, m.log_time_ns, &m.data)
                    .map_err(|e| e.to_string())?;
            }
            // Batches are unpacked by the loop, and do not nest; `Close` ends it.
            Item::Batch(_) | Item::Close(_) => {}
        }
        Ok(true)
    }

    fn add_raw(&mut self, c: &RawChannelInfo) -> mcap::McapResult<u16> {
        let schema = match &c.schema {
            Some((name, encoding, data)) => self.mcap.add_schema(name, encoding, data)?,
            // Schema id 0: a channel without a schema (MCAP spec).
            None => 0,
        };
        self.mcap
            .add_channel(schema, &c.topic, &c.message_encoding, &BTreeMap::new())
    }

    fn close(mut self, closing: Closing, stats: &RecordingStats) -> mcap::McapResult<()> {
        let mut metadata = closing.metadata;
        metadata.insert(
            "dropped".into(),
            stats.dropped.load(Ordering::Relaxed).to_string(),
        );
        metadata.insert(
            "written".into(),
            stats.written.load(Ordering::Relaxed).to_string(),
        );
        self.mcap.write_metadata(&mcap::records::Metadata {
            name: channels::META_END.into(),
            metadata,
        })?;
        for (name, data) in &closing.attachments {
            attach(&mut self.mcap, name, data)?;
        }
        self.mcap.finish()?;
        self.mcap.into_inner().flush()?;
        Ok(())
    }
}

/// The thread's loop: until `Close`, or until every sender is gone.
pub(super) fn run(setup: WriterSetup, rx: Receiver<Item>) {
    let WriterSetup {
        mut writer,
        stats,
        path,
    } = setup;
    let mut last_flush = Instant::now();
    let mut failed = false;
    let fail = |stats: &RecordingStats, message: String| {
        tracing::warn!(file = %path.display(), "mission log: {message}; recording stops");
        if let Ok(mut e) = stats.error.lock() {
            e.get_or_insert(message);
        }
    };
    let closing = loop {
        let item = match rx.recv_timeout(FLUSH_PERIOD) {
            Ok(Item::Close(c)) => break Some(*c),
            Ok(item) => Some(item),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => break None,
        };
        if failed {
            // After an I/O error the file is left as it is; the queue is drained and counted.
            let n = match &item {
                Some(Item::Batch(items)) => items.len() as u64,
                Some(_) => 1,
                None => 0,
            };
            stats.in_flight.fetch_sub(n, Ordering::Relaxed);
            stats.dropped.fetch_add(n, Ordering::Relaxed);
            continue;
        }
        let items = match item {
            Some(Item::Batch(items)) => items,
            Some(item) => vec![item],
            None => Vec::new(),
        };
        stats
            .in_flight
            .fetch_sub(items.len() as u64, Ordering::Relaxed);
        for item in items {
            match writer.item(item) {
                Ok(true) => {
                    stats.written.fetch_add(1, Ordering::Relaxed);
                }
                Ok(false) => {
                    stats.dropped.fetch_add(1, Ordering::Relaxed);
                }
                Err(e) => {
                    failed = true;
                    fail(&stats, e);
                    break;
                }
            }
        }
        if failed {
            continue;
        }
        if writer.unflushed_bytes > 0
            && (writer.unflushed_bytes >= CHUNK_BYTES || last_flush.elapsed() >= FLUSH_PERIOD)
        {
            if let Err(e) = writer.mcap.flush() {
                failed = true;
                fail(&stats, e.to_string());
                continue;
            }
            stats.chunks.fetch_add(1, Ordering::Relaxed);
            writer.unflushed_bytes = 0;
            last_flush = Instant::now();
            stats.bytes.store(
                std::fs::metadata(&path).map_or(0, |m| m.len()),
                Ordering::Relaxed,
            );
        }
    };
    if failed {
        return;
    }
    let closing = closing.unwrap_or_else(|| {
        let mut c = Closing::default();
        c.metadata
            .insert("closed".into(), "every producer gone".into());
        c
    });
    if let Err(e) = writer.close(closing, &stats) {
        fail(&stats, e.to_string());
    }
    stats.bytes.store(
        std::fs::metadata(&path).map_or(0, |m| m.len()),
        Ordering::Relaxed,
    );
}
