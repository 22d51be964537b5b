//! The view's channels into a mission log (docs/mcap.md): a [`Telemetry`] of its own on a
//! context whose only sink is the log's, stamped in mission time from epoch 0 like the log's
//! own frames, so that Foxglove playing the file finds each message's frames at its stamp.
//! (The live view stamps in wall time: a second telemetry, not a second sink on its context.)

use std::sync::Arc;

use ::foxglove::{Context, Sink};
use drivers::{Pose2, SensorFrame};
use engine::{Engine, EngineEvent};

use super::engine_feed::EngineFeed;
use super::geometry::Clock;
use super::telemetry::{Telemetry, TimeBase};
use crate::serve::messages::{EventMsg, RoomsMsg};
use crate::serve::status::MissionStatus;

/// Mission time `t_s` is logged at `t_s` after the Unix epoch, as the log's own channels are.
pub const RECORDED_CLOCK: Clock = Clock { epoch_ns: 0 };

/// Mission seconds between two grids and two trajectories in a log: each is the whole map or
/// the whole path, and a log keeps them all (at the live view's 1 s a 3,000 m² floor's grids
/// alone would be gigabytes an hour); the pose and the scan stay at every publication.
pub const RECORDED_SLOW_PERIOD_S: f64 = 30.0;

fn recorded_telemetry(sink: Arc<dyn Sink>, head_in_robot: Pose2) -> (Arc<Context>, Telemetry) {
    let context = Context::new();
    context.add_sink(sink);
    let telemetry = Telemetry::new(&context, head_in_robot, TimeBase::Fixed(RECORDED_CLOCK))
        .with_slow_period(RECORDED_SLOW_PERIOD_S);
    (context, telemetry)
}

/// The channels of one mission's log, fed by the thread that steps the engine after every
/// step (`run --mcap`, and each mission of `serve --record`): the same messages at the same
/// mission times whatever the speed, and the last of them in the log before it closes.
#[derive(Debug)]
pub struct RecordedChannels {
    // Dropping a context takes its sinks off its channels: kept with the telemetry.
    _context: Arc<Context>,
    telemetry: Telemetry,
    feed: EngineFeed,
}

impl RecordedChannels {
    pub fn new(sink: Arc<dyn Sink>, head_in_robot: Pose2) -> Self {
        let (context, telemetry) = recorded_telemetry(sink, head_in_robot);
        Self {
            _context: context,
            telemetry,
            feed: EngineFeed::new(1),
        }
    }

    /// After a step at mission time `t_s`, with that step's frames and engine events.
    pub fn step(
        &mut self,
        engine: &Engine,
        t_s: f64,
        pan_rad: f64,
        frames: &[SensorFrame],
        events: &[EngineEvent],
    ) {
        self.feed
            .step(&mut self.telemetry, engine, t_s, pan_rad, frames, events);
    }

    /// After a step, with the events the engine queued during it: those past the first
    /// `pending_before` of its pending events (the server drains them only when it publishes).
    pub fn step_since(
        &mut self,
        engine: &Engine,
        t_s: f64,
        pan_rad: f64,
        frames: &[SensorFrame],
        pending_before: usize,
    ) {
        let events: Vec<EngineEvent> = engine
            .pending_events()
            .skip(pending_before)
            .cloned()
            .collect();
        self.step(engine, t_s, pan_rad, frames, &events);
    }

    /// An event of the server's own (a command, a hold, a fault): on `/events` at its time.
    pub fn event(&mut self, event: &EventMsg) {
        self.telemetry.event(event);
    }

    /// The server's status and its rooms, published with the next step's channels.
    pub fn set_status(&mut self, status: Arc<MissionStatus>, status_seq: u64) {
        self.feed.set_status(status, status_seq);
    }

    pub fn set_rooms(&mut self, rooms: Arc<RoomsMsg>, rooms_seq: u64) {
        self.feed.set_rooms(rooms, rooms_seq);
    }

    /// At the end of a headless mission: its rooms (segmented only then) with a last
    /// publication of everything that changed.
    pub fn finish_with_rooms(&mut self, engine: &Engine, t_s: f64, pan_rad: f64, rooms: RoomsMsg) {
        let seq = self.feed.rooms_seq() + 1;
        self.feed.set_rooms(Arc::new(rooms), seq);
        self.feed
            .publish_now(&mut self.telemetry, engine, t_s, pan_rad);
    }
}
