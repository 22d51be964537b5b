//! Tests: a `foxglove::Sink` that keeps what each topic received (count, last message, last
//! log time), to check the channels without a socket.

use std::collections::BTreeMap;
use std::sync::Mutex;

use ::foxglove::{FoxgloveError, Metadata, RawChannel, Sink, SinkId};

#[derive(Debug, Default, Clone)]
pub struct Received {
    pub count: usize,
    pub bytes: usize,
    pub last: Vec<u8>,
    pub last_log_time_ns: u64,
}

#[derive(Debug)]
pub struct RecordingSink {
    id: SinkId,
    pub topics: Mutex<BTreeMap<String, Received>>,
}

impl RecordingSink {
    pub fn new() -> Self {
        Self {
            id: SinkId::next(),
            topics: Mutex::new(BTreeMap::new()),
        }
    }

    pub fn get(&self, topic: &str) -> Received {
        self.topics
            .lock()
            .unwrap()
            .get(topic)
            .cloned()
            .unwrap_or_default()
    }
}

impl Sink for RecordingSink {
    fn id(&self) -> SinkId {
        self.id
    }

    fn log(
        &self,
        channel: &RawChannel,
        msg: &[u8],
        metadata: &Metadata,
    ) -> Result<(), FoxgloveError> {
        let mut topics = self.topics.lock().unwrap();
        let r = topics.entry(channel.topic().to_string()).or_default();
        r.count += 1;
        r.bytes += msg.len();
        r.last = msg.to_vec();
        r.last_log_time_ns = metadata.log_time;
        Ok(())
    }
}
