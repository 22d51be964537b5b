//! How the rosbridge link and its topics stand, kept by the client thread and read by
//! [`RobotDriver::health`](crate::RobotDriver::health). Devices: `rosbridge` (the WebSocket),
//! `laser` (the scan topic), `base` (the odometry topic or TF) and, with a pan topic, `head`.

use crate::health::{DeviceHealth, DriverHealth, LinkState};

/// Which of our subscriptions a message belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopicKind {
    Scan,
    Odom,
    Pan,
    /// `/tf_static`, for the scanner's mount: latched, sent once, so never silent.
    StaticTf,
}

impl TopicKind {
    pub fn device(self) -> &'static str {
        match self {
            Self::Scan => "laser",
            Self::Odom => "base",
            Self::Pan => "head",
            Self::StaticTf => "laser",
        }
    }
}

#[derive(Debug, Clone)]
struct TopicState {
    kind: TopicKind,
    health: DeviceHealth,
    topic: String,
    /// Driver time of the last good message, or of the (re)connection before the first.
    last_good_s: f64,
}

#[derive(Debug, Clone)]
pub struct LinkReport {
    url: String,
    connected: bool,
    silence_timeout_s: f64,
    rosbridge: DeviceHealth,
    /// In the order given, which is the order of the devices in `health()`.
    topics: Vec<TopicState>,
    /// Frames dropped because the engine did not poll and the bounded queue was full.
    pub dropped_frames: u64,
    /// Frames that were not rosbridge JSON, and messages that did not decode.
    pub malformed: u64,
    /// Messages cut into fragments that could not be put back together (a piece lost,
    /// late, lying, or over the bounds of `fragments.rs`).
    pub dropped_fragmented: u64,
    /// Binary frames (BSON or CBOR), which we cannot read.
    pub binary_frames: u64,
}

fn connecting(device: &str) -> DeviceHealth {
    DeviceHealth {
        state: LinkState::Connecting,
        ..DeviceHealth::up(device)
    }
}

impl LinkReport {
    pub fn new<'a>(
        url: &str,
        topics: impl IntoIterator<Item = (TopicKind, &'a str)>,
        silence_timeout_s: f64,
    ) -> Self {
        let topics = topics
            .into_iter()
            .map(|(kind, topic)| TopicState {
                kind,
                health: connecting(kind.device()),
                topic: topic.into(),
                last_good_s: 0.0,
            })
            .collect();
        Self {
            url: url.into(),
            connected: false,
            silence_timeout_s,
            rosbridge: connecting("rosbridge"),
            topics,
            dropped_frames: 0,
            malformed: 0,
            dropped_fragmented: 0,
            binary_frames: 0,
        }
    }

    fn topic_mut(&mut self, kind: TopicKind) -> Option<&mut TopicState> {
        self.topics.iter_mut().find(|t| t.kind == kind)
    }

    /// Attempt `attempt` to connect is next; `error` is why the last one failed or dropped.
    pub fn connecting(&mut self, attempt: u32, error: Option<String>) {
        self.connected = false;
        self.rosbridge.state = LinkState::Connecting;
        self.rosbridge.reconnect_attempts = attempt;
        if let Some(e) = error {
            self.rosbridge.faults += 1;
            self.rosbridge.last_error = Some(format!("rosbridge {}: {e}", self.url));
        }
        for t in &mut self.topics {
            t.health.state = LinkState::Connecting;
        }
    }

    pub fn connected(&mut self, now_s: f64) {
        self.connected = true;
        self.rosbridge.state = LinkState::Up;
        self.rosbridge.reconnect_attempts = 0;
        for t in &mut self.topics {
            t.last_good_s = now_s;
        }
    }

    pub fn message(&mut self, kind: TopicKind, now_s: f64) {
        if let Some(t) = self.topic_mut(kind) {
            t.last_good_s = now_s;
            t.health.state = LinkState::Up;
        }
    }

    /// A message on our topic that did not decode (`error` names the field).
    /// Whether it differs from the topic's last error (worth a log line, where a repeat at
    /// the topic's rate is not).
    pub fn decode_error(&mut self, kind: TopicKind, error: &str) -> bool {
        self.malformed += 1;
        let Some(t) = self.topic_mut(kind) else {
            return true;
        };
        t.health.faults += 1;
        let text = format!("{}: {error}", t.topic);
        let new = t.health.last_error.as_deref() != Some(text.as_str());
        t.health.last_error = Some(text);
        new
    }

    /// A frame that was not a rosbridge operation.
    pub fn protocol_error(&mut self, error: &str) {
        self.malformed += 1;
        self.rosbridge.faults += 1;
        self.rosbridge.last_error = Some(format!("rosbridge {}: bad frame: {error}", self.url));
    }

    /// A `status` message from the server (a refused subscription, a bad publish).
    pub fn server_status(&mut self, level: &str, msg: &str, id: Option<&str>) {
        if level == "error" {
            self.rosbridge.faults += 1;
        }
        let id = id.map(|i| format!(" ({i})")).unwrap_or_default();
        self.rosbridge.last_error = Some(format!("rosbridge {}: {level}: {msg}{id}", self.url));
    }

    /// A message sent in fragments was dropped (`why` names it).
    pub fn fragment_dropped(&mut self, why: &str) {
        self.dropped_fragmented += 1;
        self.rosbridge.faults += 1;
        self.rosbridge.last_error = Some(format!(
            "rosbridge {}: fragmented message dropped ({} so far): {why}",
            self.url, self.dropped_fragmented
        ));
    }

    /// A binary frame: the server is in BSON mode or sends CBOR, which this driver does not
    /// read.
    pub fn binary_frame(&mut self, len: usize) {
        self.binary_frames += 1;
        self.malformed += 1;
        self.rosbridge.faults += 1;
        self.rosbridge.last_error = Some(format!(
            "rosbridge {}: binary frame of {len} bytes refused ({} so far): BSON or CBOR is \
             not supported, run rosbridge_server with JSON (bson_only_mode false)",
            self.url, self.binary_frames
        ));
    }

    /// The scan guard changed its limit ("12 of 20 readings ahead unknown: ..."), noted on
    /// the scan topic.
    pub fn scan_note(&mut self, text: &str) {
        if let Some(t) = self.topic_mut(TopicKind::Scan) {
            t.health.faults += 1;
            t.health.last_error = Some(format!("{}: {text}", t.topic));
        }
    }

    pub fn dropped_frame(&mut self) {
        self.dropped_frames += 1;
        self.rosbridge.last_error = Some(format!(
            "rosbridge {}: {} frames dropped, the driver is not polled often enough",
            self.url, self.dropped_frames
        ));
    }

    /// Marks topics silent for longer than the timeout (one fault per silence).
    pub fn tick(&mut self, now_s: f64) {
        if !self.connected {
            return;
        }
        let timeout_s = self.silence_timeout_s;
        for t in &mut self.topics {
            let silent_s = now_s - t.last_good_s;
            if silent_s > timeout_s && t.health.state != LinkState::Silent {
                t.health.state = LinkState::Silent;
                t.health.faults += 1;
                t.health.last_error = Some(format!("{}: silent for {silent_s:.1} s", t.topic));
            }
        }
    }

    pub fn health(&self) -> DriverHealth {
        let topics = self.topics.iter().map(|t| t.health.clone());
        DriverHealth {
            devices: std::iter::once(self.rosbridge.clone())
                .chain(topics)
                .collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOPICS: [(TopicKind, &str); 2] = [(TopicKind::Scan, "/scan"), (TopicKind::Odom, "/odom")];

    fn states(r: &LinkReport) -> Vec<LinkState> {
        r.health().devices.iter().map(|d| d.state).collect()
    }

    #[test]
    fn connect_data_silence_and_return() {
        use LinkState::*;
        let mut r = LinkReport::new("ws://h:9090", TOPICS, 1.0);
        assert_eq!(states(&r), vec![Connecting; 3]);
        r.connecting(2, Some("connection refused".into()));
        let h = r.health();
        assert_eq!(h.devices[0].reconnect_attempts, 2);
        assert!(h.devices[0]
            .last_error
            .as_deref()
            .unwrap()
            .contains("ws://h:9090"));
        r.connected(10.0);
        r.message(TopicKind::Scan, 10.1);
        r.message(TopicKind::Odom, 10.1);
        assert!(r.health().is_ok());
        r.message(TopicKind::Odom, 11.0);
        r.tick(11.5);
        assert_eq!(states(&r), vec![Up, Silent, Up]);
        let laser = &r.health().devices[1];
        assert!(laser
            .last_error
            .as_deref()
            .unwrap()
            .starts_with("/scan: silent"));
        r.tick(12.0);
        assert_eq!(r.health().devices[1].faults, 1);
        r.message(TopicKind::Scan, 12.1);
        assert!(r.health().is_ok());
    }

    #[test]
    fn decode_errors_name_the_topic() {
        let mut r = LinkReport::new("ws://h:9090", TOPICS, 1.0);
        r.decode_error(
            TopicKind::Odom,
            "nav_msgs/Odometry: field `pose` is missing",
        );
        let base = &r.health().devices[2];
        assert_eq!(
            base.last_error.as_deref(),
            Some("/odom: nav_msgs/Odometry: field `pose` is missing")
        );
        assert_eq!((base.faults, r.malformed), (1, 1));
    }
}
