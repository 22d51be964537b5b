//! Reading a mission log front to back with the mcap crate's streaming reader, bounded: no
//! record (and no chunk, compressed or not) over [`Limits::max_record_bytes`], at most
//! [`Limits::max_channels`] channels and [`Limits::max_messages`] messages. A chunk's
//! messages are handed out only once its CRC checked, so a file cut off mid-chunk (a killed
//! process) reads up to its last complete chunk and says where it stopped.

use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::Read;
use std::ops::ControlFlow;
use std::path::Path;

use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::RecordingError;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest record, and largest chunk before and after decompression.
    pub max_record_bytes: usize,
    pub max_channels: usize,
    pub max_messages: u64,
    /// Attachments and metadata records kept in memory, each.
    pub max_kept: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_record_bytes: 64 * 1024 * 1024,
            max_channels: 4096,
            max_messages: 100_000_000,
            max_kept: 64,
        }
    }
}

/// A channel as the file declares it, and what was read of it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub message_encoding: String,
    /// Name and encoding of its schema; `None` for schema id 0 (no schema).
    pub schema: Option<(String, String)>,
    pub messages: u64,
    pub first_ns: Option<u64>,
    pub last_ns: Option<u64>,
}

/// What a file holds, as far as it reads.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FileInfo {
    pub bytes: u64,
    /// The footer was read: the file was closed by its writer.
    pub complete: bool,
    /// Why reading stopped before the footer, when it did.
    pub stopped: Option<String>,
    /// Chunks whose messages were read.
    pub chunks: u64,
    pub messages: u64,
    pub channels: Vec<ChannelInfo>,
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Name and size of each attachment.
    pub attachments: Vec<(String, u64)>,
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
}

impl FileInfo {
    pub fn channel(&self, topic: &str) -> Option<&ChannelInfo> {
        self.channels.iter().find(|c| c.topic == topic)
    }

    pub fn metadata(&self, name: &str) -> Option<&BTreeMap<String, String>> {
        self.metadata
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, m)| m)
    }

    pub fn duration_s(&self) -> f64 {
        match (self.start_ns, self.end_ns) {
            (Some(a), Some(b)) if b >= a => (b - a) as f64 * 1e-9,
            _ => 0.0,
        }
    }
}

/// What a reader does with the file's contents; each returns `Break` to stop early.
pub trait Visitor {
    fn message(
        &mut self,
        _channel: &ChannelInfo,
        _log_time_ns: u64,
        _data: &[u8],
    ) -> ControlFlow<()> {
        ControlFlow::Continue(())
    }
    fn attachment(&mut self, _name: &str, _data: &[u8]) {}
    fn metadata(&mut self, _name: &str, _metadata: &BTreeMap<String, String>) {}
}

/// Counts only (`mcap-info`).
#[derive(Debug)]
struct Counting;
impl Visitor for Counting {}

/// Reads the whole file for its counts, schemas, metadata and attachments' names.
pub fn scan(path: &Path, limits: &Limits) -> Result<FileInfo, RecordingError> {
    read(path, limits, &mut Counting)
}

/// Reads `path` front to back, handing each message and attachment to `visitor`.
/// `Err` when the file cannot be opened or is not an MCAP file at all; a file that goes
/// bad later reads up to there (`FileInfo::stopped`).
pub fn read(
    path: &Path,
    limits: &Limits,
    visitor: &mut dyn Visitor,
) -> Result<FileInfo, RecordingError> {
    let label = path.display().to_string();
    let mut file = File::open(path).map_err(|e| RecordingError::Io(label.clone(), e))?;
    let bytes = file
        .metadata()
        .map_err(|e| RecordingError::Io(label.clone(), e))?
        .len();
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(limits.max_record_bytes),
    );
    let mut info = FileInfo {
        bytes,
        ..FileInfo::default()
    };
    let mut schemas: HashMap<u16, (String, String)> = HashMap::new();
    let mut channels: HashMap<u16, usize> = HashMap::new();
    // Whether the last record was outside a chunk: the next message starts a new chunk.
    let mut outside_chunk = true;
    let mut chunk_counted = false;
    let mut in_summary = false;
    let mut records = 0u64;
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(e) => e,
            Err(e) => {
                if records == 0 {
                    return Err(RecordingError::NotMcap(label, e.to_string()));
                }
                info.stopped = Some(describe(&e));
                break;
            }
        };
        let (opcode, data) = match event {
            LinearReadEvent::ReadRequest(need) => {
                // The reader asks for what the next record needs, bounded by the limit above.
                let want = need.clamp(1, 1 << 20);
                let n = match file.read(reader.insert(want)) {
                    Ok(n) => n,
                    Err(e) => return Err(RecordingError::Io(label, e)),
                };
                reader.notify_read(n);
                continue;
            }
            LinearReadEvent::Record { opcode, data } => (opcode, data),
        };
        records += 1;
        let record = match mcap::parse_record(opcode, data) {
            Ok(r) => r,
            Err(e) => {
                info.stopped = Some(format!("bad record (opcode {opcode:#04x}): {e}"));
                break;
            }
        };
        match record {
            Record::Header(_) => {}
            Record::Schema { header, .. } => {
                if !in_summary && outside_chunk {
                    outside_chunk = false;
                    chunk_counted = false;
                }
                if schemas.len() < limits.max_channels {
                    schemas.insert(header.id, (header.name, header.encoding));
                }
            }
            Record::Channel(c) => {
                if !in_summary && outside_chunk {
                    outside_chunk = false;
                    chunk_counted = false;
                }
                if channels.contains_key(&c.id) {
                    continue;
                }
                if channels.len() >= limits.max_channels {
                    info.stopped = Some(format!("more than {} channels", limits.max_channels));
                    break;
                }
                channels.insert(c.id, info.channels.len());
                info.channels.push(ChannelInfo {
                    id: c.id,
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    schema: schemas.get(&c.schema_id).cloned(),
                    messages: 0,
                    first_ns: None,
                    last_ns: None,
                });
            }
            Record::Message { header, data } => {
                if outside_chunk {
                    outside_chunk = false;
                    chunk_counted = false;
                }
                if !chunk_counted {
                    info.chunks += 1;
                    chunk_counted = true;
                }
                let Some(&index) = channels.get(&header.channel_id) else {
                    info.stopped = Some(format!(
                        "a message on channel {} that the file never declared",
                        header.channel_id
                    ));
                    break;
                };
                if info.messages >= limits.max_messages {
                    info.stopped = Some(format!("more than {} messages", limits.max_messages));
                    break;
                }
                info.messages += 1;
                let t = header.log_time;
                info.start_ns = Some(info.start_ns.map_or(t, |s| s.min(t)));
                info.end_ns = Some(info.end_ns.map_or(t, |e| e.max(t)));
                let channel = &mut info.channels[index];
                channel.messages += 1;
                channel.first_ns = Some(channel.first_ns.map_or(t, |s| s.min(t)));
                channel.last_ns = Some(channel.last_ns.map_or(t, |e| e.max(t)));
                if visitor.message(channel, t, &data).is_break() {
                    return Ok(info);
                }
            }
            Record::Attachment { header, data, .. } => {
                outside_chunk = true;
                if info.attachments.len() < limits.max_kept {
                    info.attachments
                        .push((header.name.clone(), data.len() as u64));
                    visitor.attachment(&header.name, &data);
                }
            }
            Record::Metadata(m) => {
                outside_chunk = true;
                if info.metadata.len() < limits.max_kept && !in_summary {
                    visitor.metadata(&m.name, &m.metadata);
                    info.metadata.push((m.name, m.metadata));
                }
            }
            Record::DataEnd(_) => {
                in_summary = true;
                outside_chunk = true;
            }
            Record::Footer(_) => {
                info.complete = true;
            }
            _ => outside_chunk = true,
        }
    }
    Ok(info)
}

fn describe(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::UnexpectedEof => {
            "the file ends mid-record (cut off: not closed by its writer)".into()
        }
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{MissionHeader, Recorder};
    use drivers::{LaserScan, Pose2, SensorFrame};

    fn laser(i: u64) -> SensorFrame {
        SensorFrame::Laser(LaserScan {
            stamp_s: i as f64 * 0.1,
            pose_in_odom: Pose2::new(i as f64 * 0.01, 0.0, 0.0),
            laser_in_robot: Pose2::default(),
            angle_min_rad: -1.5,
            angle_increment_rad: 0.01,
            range_min_m: 0.02,
            range_max_m: 8.0,
            // Varied ranges, so that chunks do not compress to nothing.
            ranges_m: (0..361)
                .map(|b| ((i * 7919 + b * 104_729) % 8000) as f32 / 1000.0)
                .collect(),
        })
    }

    fn recorded(dir: &Path, frames: u64) -> std::path::PathBuf {
        let path = dir.join("frames.mcap");
        let mut r = Recorder::create(&path, &MissionHeader::default()).unwrap();
        for i in 0..frames {
            r.frame(&laser(i));
        }
        r.finish(BTreeMap::new(), Vec::new()).unwrap();
        path
    }

    #[test]
    fn a_file_cut_anywhere_reads_up_to_its_last_complete_chunk() {
        let dir = std::env::temp_dir().join(format!("mcap-cut-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = recorded(&dir, 1500);
        let full = super::scan(&path, &Limits::default()).unwrap();
        assert!(full.complete && full.stopped.is_none());
        assert_eq!(
            full.channel(crate::recording::channels::LASER)
                .unwrap()
                .messages,
            1500
        );
        assert!(full.chunks >= 3, "{} chunks", full.chunks);
        let bytes = std::fs::read(&path).unwrap();
        let cut = dir.join("cut.mcap");
        let mut last = 0;
        for k in 1..40 {
            let len = bytes.len() * k / 40;
            std::fs::write(&cut, &bytes[..len]).unwrap();
            match super::scan(&cut, &Limits::default()) {
                Ok(info) => {
                    assert!(!info.complete, "cut at {len}");
                    assert!(info.stopped.is_some(), "cut at {len}");
                    // Whole chunks only: never more than the full file (a cut in the summary keeps
                    // every message), never fewer than a shorter cut.
                    assert!(
                        info.messages >= last && info.messages <= 1500,
                        "cut at {len}"
                    );
                    assert!(info.chunks <= full.chunks);
                    last = info.messages;
                }
                // Cut inside the header: not readable at all.
                Err(e) => assert!(len < 64, "cut at {len}: {e}"),
            }
        }
        assert!(last > 1000, "{last}");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_hostile_record_length_is_refused_without_allocating_it() {
        let dir = std::env::temp_dir().join(format!("mcap-hostile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = recorded(&dir, 10);
        let mut bytes = std::fs::read(&path).unwrap();
        // After the magic and the header record: a record claiming 2^62 bytes.
        let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
        let at = 8 + 9 + header_len;
        bytes[at] = mcap::records::op::METADATA;
        bytes[at + 1..at + 9].copy_from_slice(&(1u64 << 62).to_le_bytes());
        let bad = dir.join("hostile.mcap");
        std::fs::write(&bad, &bytes).unwrap();
        let info = super::scan(&bad, &Limits::default()).unwrap();
        assert_eq!(info.messages, 0);
        assert!(
            info.stopped
                .as_deref()
                .is_some_and(|s| s.contains("too large") || s.contains("length")),
            "{:?}",
            info.stopped
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
