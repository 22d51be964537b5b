//! [`Recorder`]: the mission's side of a mission log. Each call is a clone into a batch,
//! and each batch (a step's frames, commands and decisions, at most [`BATCH_ITEMS`]) one
//! `try_send` on a queue to the writer thread (`writer.rs`), bounded at [`QUEUE_ITEMS`]
//! items: one wake-up of the writer per step rather than per frame. A full queue drops the
//! batch and counts its items, so the mission thread never waits on the disk.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use drivers::{ActuatorCommand, SensorFrame};
use serde::Serialize;

use super::messages::{CommandsMsg, DecisionMsg, WeightsMsg};
use super::writer::{self, WriterSetup};
use super::RecordingError;

/// Items queued (in batches or alone) before the writer counts as behind: about 16 s of
/// mission, a tenth of a second of a headless mission at 300x real time, and at most about
/// 50 MB of frames.
pub const QUEUE_ITEMS: usize = 16_384;
/// Items in a batch before it is sent (a step's are sent at the end of the step).
pub const BATCH_ITEMS: usize = 64;

/// A message for a channel that is not one of the log's own (the foxglove sink's).
#[derive(Debug)]
pub struct RawMessage {
    pub channel: Arc<RawChannelInfo>,
    pub log_time_ns: u64,
    pub data: Vec<u8>,
}

/// A channel the log learns from its first message.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct RawChannelInfo {
    pub topic: String,
    pub message_encoding: String,
    /// Name, encoding and data of its schema, if it has one.
    pub schema: Option<(String, String, Vec<u8>)>,
}

#[derive(Debug)]
pub(super) enum Item {
    Frame {
        seq: u64,
        frame: SensorFrame,
    },
    Commands(CommandsMsg),
    Decision(DecisionMsg),
    Weights(WeightsMsg),
    Operator(super::operator_input::OperatorInputMsg),
    Raw(RawMessage),
    /// Items of the mission thread, in order.
    Batch(Vec<Item>),
    /// The last item: end metadata and attachments, then the summary and footer.
    Close(Box<Closing>),
}

#[derive(Debug, Default)]
pub(super) struct Closing {
    pub metadata: BTreeMap<String, String>,
    pub attachments: Vec<(String, Vec<u8>)>,
}

/// What the recording has done so far; shared with the writer thread.
#[derive(Debug, Default)]
pub struct RecordingStats {
    pub queued: AtomicU64,
    /// Queued and not yet written: the queue's bound is on this.
    pub in_flight: AtomicU64,
    pub dropped: AtomicU64,
    pub written: AtomicU64,
    pub bytes: AtomicU64,
    pub chunks: AtomicU64,
    /// The writer's first error; it stops writing after one.
    pub error: Mutex<Option<String>>,
}

/// A snapshot of [`RecordingStats`], for the status and the end of a run.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct RecordingStatus {
    pub file: String,
    pub queued: u64,
    pub dropped: u64,
    pub written: u64,
    pub bytes: u64,
    pub chunks: u64,
    pub error: Option<String>,
}

/// Anything that can queue items for the writer: the recorder, the foxglove sink.
#[derive(Debug, Clone)]
pub struct Queue {
    tx: SyncSender<Item>,
    stats: Arc<RecordingStats>,
}

impl Queue {
    /// Queues `item`, or drops and counts it when the writer is behind (or gone).
    pub(super) fn offer(&self, item: Item) {
        let n = match &item {
            Item::Batch(items) => items.len() as u64,
            _ => 1,
        };
        // Two producers may both pass this check at once: the bound is then exceeded by
        // one batch, and the channel's own capacity bounds it in any case.
        if self.stats.in_flight.load(Ordering::Relaxed) + n > QUEUE_ITEMS as u64 {
            self.stats.dropped.fetch_add(n, Ordering::Relaxed);
            return;
        }
        match self.tx.try_send(item) {
            Ok(()) => {
                self.stats.queued.fetch_add(n, Ordering::Relaxed);
                self.stats.in_flight.fetch_add(n, Ordering::Relaxed);
            }
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.stats.dropped.fetch_add(n, Ordering::Relaxed);
            }
        }
    }

    /// Counts an item its producer refused to queue (too large).
    pub(super) fn count_drop(&self) {
        self.stats.dropped.fetch_add(1, Ordering::Relaxed);
    }

    pub fn raw(&self, message: RawMessage) {
        self.offer(Item::Raw(message));
    }
}

/// What the mission knows at the start: it goes into the `mission` metadata and the
/// attachments before the first frame.
#[derive(Debug, Clone, Default)]
pub struct MissionHeader {
    /// `mission` metadata: source, world, strategy, seed...
    pub metadata: BTreeMap<String, String>,
    /// (name, JSON bytes): the engine configuration, the robot, the world.
    pub attachments: Vec<(String, Vec<u8>)>,
}

/// The mission's handle on its log.
#[derive(Debug)]
pub struct Recorder {
    queue: Queue,
    path: PathBuf,
    next_seq: u64,
    commands: u64,
    decisions: u64,
    /// Items of the current step, sent by [`Self::send_batch`].
    batch: Vec<Item>,
    thread: Option<JoinHandle<()>>,
}

impl Recorder {
    /// Creates `path`, writes the header, the `mission` metadata and the attachments, and
    /// starts the writer thread.
    pub fn create(path: &Path, header: &MissionHeader) -> Result<Self, RecordingError> {
        let stats = Arc::new(RecordingStats::default());
        let writer = writer::open(path, header)?;
        // Every batch holds at least one item: the item bound is reached first.
        let (tx, rx) = mpsc::sync_channel(QUEUE_ITEMS);
        let setup = WriterSetup {
            writer,
            stats: Arc::clone(&stats),
            path: path.to_path_buf(),
        };
        let thread = std::thread::Builder::new()
            .name("mcap-writer".into())
            .spawn(move || writer::run(setup, rx))
            .map_err(|e| RecordingError::Io(path.display().to_string(), e))?;
        Ok(Self {
            queue: Queue { tx, stats },
            path: path.to_path_buf(),
            next_seq: 0,
            commands: 0,
            decisions: 0,
            batch: Vec::new(),
            thread: Some(thread),
        })
    }

    /// A handle for other producers (the foxglove sink) on the same queue.
    pub fn queue(&self) -> Queue {
        self.queue.clone()
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Records a frame the engine is about to handle; returns its sequence number.
    pub fn frame(&mut self, frame: &SensorFrame) -> u64 {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.push(Item::Frame {
            seq,
            frame: frame.clone(),
        });
        seq
    }

    fn push(&mut self, item: Item) {
        self.batch.push(item);
        if self.batch.len() >= BATCH_ITEMS {
            self.send_batch();
        }
    }

    /// Sends what this step recorded (the end of `pump_recorded`).
    pub fn send_batch(&mut self) {
        if !self.batch.is_empty() {
            let batch = std::mem::take(&mut self.batch);
            self.queue.offer(Item::Batch(batch));
        }
    }

    /// Records the commands frame `seq` made (nothing when there were none).
    pub fn commands(&mut self, seq: u64, t_s: f64, commands: &[ActuatorCommand]) {
        if commands.is_empty() {
            return;
        }
        self.commands += 1;
        self.push(Item::Commands(CommandsMsg {
            seq,
            t_s,
            commands: commands.to_vec(),
        }));
    }

    pub fn decision(&mut self, seq: u64, decision: &engine::Decision) {
        self.decisions += 1;
        self.push(Item::Decision(DecisionMsg::new(seq, decision)));
    }

    /// The operator set `weights` at mission time `t_s`: the engine uses them from the next
    /// frame on. Sent at once (the step's batch may already be gone).
    pub fn weights(&mut self, t_s: f64, weights: engine::Weights) {
        self.push(Item::Weights(WeightsMsg {
            seq: self.next_seq,
            t_s,
            weights,
        }));
        self.send_batch();
    }

    /// The operator changed `input` at mission time `t_s`: in force from the next frame on.
    /// Sent at once, as the weights are.
    pub fn operator_input(&mut self, t_s: f64, input: super::operator_input::OperatorInput) {
        self.push(Item::Operator(super::operator_input::OperatorInputMsg {
            seq: self.next_seq,
            t_s,
            input,
        }));
        self.send_batch();
    }

    /// Frames, command messages and decisions recorded (queued or dropped).
    pub fn counts(&self) -> (u64, u64, u64) {
        (self.next_seq, self.commands, self.decisions)
    }

    pub fn status(&self) -> RecordingStatus {
        status_of(&self.path.display().to_string(), &self.queue.stats)
    }

    /// Writes the end metadata (with the drop count) and attachments, the summary and the
    /// footer, and waits for the writer. The one blocking call: the mission is over.
    pub fn finish(
        mut self,
        mut metadata: BTreeMap<String, String>,
        attachments: Vec<(String, Vec<u8>)>,
    ) -> Result<RecordingStatus, RecordingError> {
        let (frames, commands, decisions) = self.counts();
        metadata.insert("frames".into(), frames.to_string());
        metadata.insert("command_messages".into(), commands.to_string());
        metadata.insert("decisions".into(), decisions.to_string());
        self.close(Closing {
            metadata,
            attachments,
        });
        let status = self.status();
        match &status.error {
            Some(e) => Err(RecordingError::Writer(status.file.clone(), e.clone())),
            None => Ok(status),
        }
    }

    fn close(&mut self, closing: Closing) {
        let Some(thread) = self.thread.take() else {
            return;
        };
        self.send_batch();
        // Blocking send: waits only for the writer to take what is queued.
        if self.queue.tx.send(Item::Close(Box::new(closing))).is_ok() {
            let _ = thread.join();
        }
    }
}

impl Drop for Recorder {
    /// A recorder dropped without `finish` still closes its file, without waiting: a full
    /// queue leaves the file as it is (readable up to its last chunk).
    fn drop(&mut self) {
        if self.thread.take().is_none() {
            return;
        }
        self.send_batch();
        let mut metadata = BTreeMap::new();
        metadata.insert("closed".into(), "without a mission end".into());
        let closing = Closing {
            metadata,
            attachments: Vec::new(),
        };
        if self
            .queue
            .tx
            .try_send(Item::Close(Box::new(closing)))
            .is_err()
        {
            self.queue.count_drop();
        }
    }
}

/// A recording being closed on its own thread: its figures, read as they settle.
#[derive(Debug, Clone)]
pub struct Closed {
    file: String,
    stats: Arc<RecordingStats>,
}

impl Closed {
    pub fn status(&self) -> RecordingStatus {
        status_of(&self.file, &self.stats)
    }
}

impl Recorder {
    /// [`Self::finish`] on a thread of its own, so that the caller (the server's mission
    /// thread, which also owns the emergency stop) never waits on the disk.
    /// The thread is returned for whoever must wait for the file (a shutdown).
    pub fn finish_detached(
        self,
        metadata: BTreeMap<String, String>,
    ) -> (Closed, Option<JoinHandle<()>>) {
        let closed = Closed {
            file: self.path.display().to_string(),
            stats: Arc::clone(&self.queue.stats),
        };
        let spawned =
            std::thread::Builder::new()
                .name("mcap-close".into())
                .spawn(move || match self.finish(metadata, Vec::new()) {
                    Ok(s) => {
                        tracing::info!(file = %s.file, dropped = s.dropped, "mission log closed")
                    }
                    Err(e) => tracing::warn!("mission log: {e}"),
                });
        // Without a thread the recorder was dropped: closed without the end metadata.
        let thread = spawned
            .map_err(|e| tracing::warn!("mission log {}: closing: {e}", closed.file))
            .ok();
        (closed, thread)
    }
}

fn status_of(file: &str, s: &RecordingStats) -> RecordingStatus {
    RecordingStatus {
        file: file.to_string(),
        queued: s.queued.load(Ordering::Relaxed),
        dropped: s.dropped.load(Ordering::Relaxed),
        written: s.written.load(Ordering::Relaxed),
        bytes: s.bytes.load(Ordering::Relaxed),
        chunks: s.chunks.load(Ordering::Relaxed),
        error: s.error.lock().ok().and_then(|e| e.clone()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_queue_drops_and_counts_without_blocking() {
        let (tx, rx) = mpsc::sync_channel(2);
        let queue = Queue {
            tx,
            stats: Arc::new(RecordingStats::default()),
        };
        let frame = SensorFrame::Odometry(drivers::Odometry {
            stamp_s: 0.0,
            pose: drivers::Pose2::default(),
            linear_m_s: 0.0,
            angular_rad_s: 0.0,
        });
        for seq in 0..5 {
            queue.offer(Item::Frame {
                seq,
                frame: frame.clone(),
            });
        }
        assert_eq!(queue.stats.queued.load(Ordering::Relaxed), 2);
        assert_eq!(queue.stats.dropped.load(Ordering::Relaxed), 3);
        // A dropped batch counts each of its items.
        let batch = (5..9)
            .map(|seq| Item::Frame {
                seq,
                frame: frame.clone(),
            })
            .collect();
        queue.offer(Item::Batch(batch));
        assert_eq!(queue.stats.dropped.load(Ordering::Relaxed), 7);
        drop(rx);
        queue.offer(Item::Frame {
            seq: 9,
            frame: frame.clone(),
        });
        assert_eq!(queue.stats.dropped.load(Ordering::Relaxed), 8);
        // The bound is on items in flight, whatever the batches.
        let (tx, _rx) = mpsc::sync_channel(QUEUE_ITEMS);
        let queue = Queue {
            tx,
            stats: Arc::new(RecordingStats::default()),
        };
        let batch = |n: u64| {
            Item::Batch(
                (0..n)
                    .map(|seq| Item::Frame {
                        seq,
                        frame: frame.clone(),
                    })
                    .collect(),
            )
        };
        queue.offer(batch(QUEUE_ITEMS as u64 - 10));
        queue.offer(batch(11));
        queue.offer(batch(10));
        assert_eq!(queue.stats.dropped.load(Ordering::Relaxed), 11);
        assert_eq!(
            queue.stats.in_flight.load(Ordering::Relaxed),
            QUEUE_ITEMS as u64
        );
    }
}
