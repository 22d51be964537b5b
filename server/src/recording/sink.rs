//! [`McapSink`]: a foxglove SDK sink that puts every message logged on a
//! `foxglove::Context` into the mission log, so that channels in Foxglove's own schemas
//! (the live view's) land in the same file as the mission's frames. Logging costs the
//! logging thread a map lookup, a copy and one `try_send`; the writer thread registers the
//! channel and its schema on its first message.

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use foxglove::{ChannelId, FoxgloveError, Metadata, RawChannel, Sink, SinkId};

use super::recorder::{Queue, RawChannelInfo, RawMessage};

/// Messages larger than this are dropped (and counted) rather than queued.
pub const MAX_SINK_MESSAGE_BYTES: usize = 16 * 1024 * 1024;

#[derive(Debug)]
pub struct McapSink {
    id: SinkId,
    /// The current mission's log; `None` between recorded missions (messages are then not
    /// recorded).
    queue: Mutex<Option<Queue>>,
    /// Each channel's description, built once.
    channels: Mutex<HashMap<ChannelId, Arc<RawChannelInfo>>>,
}

impl McapSink {
    /// A sink writing into the queue of a [`super::Recorder`]; add it to a context with
    /// `context.add_sink(sink)`.
    pub fn new(queue: Queue) -> Arc<Self> {
        let sink = Self::detached();
        sink.attach(Some(queue));
        sink
    }

    /// A sink that records nothing until [`Self::attach`]: added to a long-lived context
    /// once, it follows each mission's log (the server attaches every new recorder).
    pub fn detached() -> Arc<Self> {
        Arc::new(Self {
            id: SinkId::next(),
            queue: Mutex::new(None),
            channels: Mutex::new(HashMap::new()),
        })
    }

    /// From now on into `queue` (a recorder's), or nowhere.
    pub fn attach(&self, queue: Option<Queue>) {
        *self
            .queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner) = queue;
    }

    fn info(channel: &RawChannel) -> RawChannelInfo {
        RawChannelInfo {
            topic: channel.topic().to_string(),
            message_encoding: channel.message_encoding().to_string(),
            schema: channel
                .schema()
                .map(|s| (s.name.clone(), s.encoding.clone(), s.data.to_vec())),
        }
    }
}

impl Sink for McapSink {
    fn id(&self) -> SinkId {
        self.id
    }

    fn log(
        &self,
        channel: &RawChannel,
        msg: &[u8],
        metadata: &Metadata,
    ) -> Result<(), FoxgloveError> {
        // A poisoned lock only means another logger panicked; the value is still whole. Held
        // until the message is offered (a non-blocking send): `attach(None)` before a log's
        // close then waits for a message under way, which lands before the close instead of
        // after it, counted as dropped (regression: the served-missions test saw one such
        // drop under the fresh-clone CI's load).
        let attached = self
            .queue
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let Some(queue) = attached.as_ref() else {
            return Ok(());
        };
        if msg.len() > MAX_SINK_MESSAGE_BYTES {
            queue.count_drop();
            return Ok(());
        }
        let info = {
            let mut channels = self
                .channels
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            Arc::clone(
                channels
                    .entry(channel.id())
                    .or_insert_with(|| Arc::new(Self::info(channel))),
            )
        };
        queue.raw(RawMessage {
            channel: info,
            log_time_ns: metadata.log_time,
            data: msg.to_vec(),
        });
        Ok(())
    }

    fn add_channels(&self, channels: &[&Arc<RawChannel>]) -> Option<Vec<ChannelId>> {
        let mut known = self
            .channels
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        for c in channels {
            known
                .entry(c.id())
                .or_insert_with(|| Arc::new(Self::info(c)));
        }
        None
    }

    fn remove_channel(&self, channel: &RawChannel) {
        self.channels
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .remove(&channel.id());
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use foxglove::schemas::{log::Level, Log, Timestamp};
    use foxglove::Decode;

    use super::*;
    use crate::recording::reader::{self, Limits};
    use crate::recording::{MissionHeader, Recorder};

    #[test]
    fn a_contexts_log_channel_lands_in_the_file_with_its_schema() {
        let dir = std::env::temp_dir().join(format!("mcap-sink-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sink.mcap");
        let recorder = Recorder::create(&path, &MissionHeader::default()).unwrap();
        let context = foxglove::Context::new();
        let sink = McapSink::detached();
        assert!(context.add_sink(sink.clone()));
        let channel = context.channel_builder("/events").build::<Log>();
        // Before a recorder is attached, and after it is detached: nothing recorded.
        channel.log_with_time(&Log::default(), 99);
        sink.attach(Some(recorder.queue()));
        for i in 0..3u32 {
            let log = Log {
                timestamp: Some(Timestamp::new(i, 0)),
                level: Level::Info as i32,
                message: format!("event {i}"),
                name: "mission".into(),
                file: String::new(),
                line: 0,
            };
            channel.log_with_time(&log, u64::from(i) * 1_000_000_000);
        }
        sink.attach(None);
        channel.log_with_time(&Log::default(), 98);
        recorder.finish(BTreeMap::new(), Vec::new()).unwrap();

        // Read back with the mcap crate's own reader: schema, encoding, messages.
        let bytes = std::fs::read(&path).unwrap();
        let mut seen = Vec::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic != "/events" {
                continue;
            }
            let schema = m.channel.schema.as_ref().expect("a schema");
            assert_eq!(schema.name, "foxglove.Log");
            assert_eq!(schema.encoding, "protobuf");
            assert_eq!(m.channel.message_encoding, "protobuf");
            let log = Log::decode(m.data.as_ref()).expect("a Log");
            seen.push((m.log_time, log.message));
        }
        assert_eq!(
            seen,
            (0..3u64)
                .map(|i| (i * 1_000_000_000, format!("event {i}")))
                .collect::<Vec<_>>()
        );
        // Our own reader sees the channel too, and the file ended cleanly.
        let info = reader::scan(&path, &Limits::default()).unwrap();
        assert!(info.complete);
        assert_eq!(info.channel("/events").map(|c| c.messages), Some(3));
        std::fs::remove_dir_all(&dir).ok();
    }
}
