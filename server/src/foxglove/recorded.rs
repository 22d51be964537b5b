//! The view's channels into a mission log (docs/mcap.md): a [`Telemetry`] of its own on a
//! context whose only sink is the log's, stamped in mission time from epoch 0 like the log's
//! own frames, so that Foxglove playing the file finds each message's frames at its stamp.
//! (The live view stamps in wall time: a second telemetry, not a second sink on its context.)

use std::sync::Arc;

use ::foxglove::{Context, Sink};
use drivers::{Pose2, SensorFrame};
use engine::{Engine, EngineEvent};

use super::engine_feed::EngineFeed;
use super::feed;
use super::geometry::Clock;
use super::telemetry::{Telemetry, TimeBase};
use crate::serve::AppState;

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

/// The channels of a headless mission (`run --mcap`), fed after every step.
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
}

/// The feed of a server's recorded channels: its own thread over the publication, as the
/// live view's, into `state.recording_sink` (which follows each mission's log).
#[derive(Debug)]
pub struct RecordedFeed {
    // Dropping a context takes its sinks off its channels: kept while the feed runs.
    _context: Arc<Context>,
    thread: Option<std::thread::JoinHandle<()>>,
    stop: tokio::sync::watch::Sender<bool>,
}

impl RecordedFeed {
    pub fn spawn(state: &Arc<AppState>) -> std::io::Result<Self> {
        let sink: Arc<dyn Sink> = state.recording_sink.clone();
        let (context, telemetry) = recorded_telemetry(sink, state.head_in_robot);
        let (stop, stop_rx) = tokio::sync::watch::channel(false);
        let thread = feed::spawn(
            telemetry,
            state.live.clone(),
            state.events.subscribe(),
            state.shutdown.clone(),
            stop_rx,
            feed::Resend::default(),
        )?;
        Ok(Self {
            _context: context,
            thread: Some(thread),
            stop,
        })
    }

    /// Ends the feed and waits for it.
    pub fn stop(&mut self) {
        let _ = self.stop.send(true);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for RecordedFeed {
    fn drop(&mut self) {
        self.stop();
    }
}
