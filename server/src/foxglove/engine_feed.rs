//! The same channels without a server: [`EngineFeed`] keeps a [`Live`] built from the
//! engine itself, with the mission thread's own conversions (`serve/publish.rs`), and hands
//! it to a [`Telemetry`] every [`PUBLISH_PERIOD_S`] of mission time: what the headless runner
//! (`run`) needs to log the channels (into an MCAP sink on the telemetry's context).
//! Rooms are not segmented here: the server hands its room worker's in (`set_rooms`).

use std::sync::Arc;

use drivers::{LaserScan, SensorFrame};
use engine::{Engine, EngineEvent};

use super::telemetry::{next_multiple, Telemetry};
use crate::export::semantic_map::{export_objects, grid_layers};
use crate::serve::live::Live;
use crate::serve::messages::{EventMsg, PoseMsg, RoomsMsg};
use crate::serve::publish::{decision_msg, event_message};
use crate::serve::status::MissionStatus;

/// Mission seconds between two publications: the server's 10 Hz.
pub const PUBLISH_PERIOD_S: f64 = 0.1;

#[derive(Debug, Default)]
pub struct EngineFeed {
    live: Live,
    next_publish_t_s: f64,
    next_grid_t_s: f64,
    scan: Option<Arc<LaserScan>>,
}

impl EngineFeed {
    pub fn new(mission_id: u64) -> Self {
        Self {
            live: Live {
                mission_id,
                ..Live::default()
            },
            ..Self::default()
        }
    }

    /// After one step at mission time `t_s`: `frames` (the step's, for the last scan) and
    /// `events` (the engine's, drained by the caller) are taken, and the telemetry gets a
    /// publication when one is due.
    pub fn step(
        &mut self,
        telemetry: &mut Telemetry,
        engine: &Engine,
        t_s: f64,
        pan_rad: f64,
        frames: &[SensorFrame],
        events: &[EngineEvent],
    ) {
        if let Some(scan) = frames.iter().rev().find_map(|f| match f {
            SensorFrame::Laser(scan) => Some(scan),
            _ => None,
        }) {
            self.scan = Some(Arc::new(scan.clone()));
        }
        for event in events {
            if let EngineEvent::Decided(d) = event {
                self.live.decision = Some(Arc::new(decision_msg(engine, t_s, d)));
            }
            if let Some((kind, message)) = event_message(engine, event) {
                telemetry.event(&EventMsg {
                    t: t_s,
                    kind,
                    message,
                });
            }
        }
        if t_s >= self.next_publish_t_s || engine.outcome().is_some() {
            self.next_publish_t_s = next_multiple(t_s, PUBLISH_PERIOD_S);
            self.fill(engine, t_s, pan_rad, telemetry.slow_period_s());
            telemetry.publish(&self.live);
        }
    }

    /// The server's status (`serve`; headless missions have none), logged at the next
    /// publication when `status_seq` moved.
    pub fn set_status(&mut self, status: Arc<MissionStatus>, status_seq: u64) {
        self.live.status = status;
        self.live.status_seq = status_seq;
    }

    /// The server's room segmentation (`serve`), logged at the next publication when
    /// `rooms_seq` moved.
    pub fn set_rooms(&mut self, rooms: Arc<RoomsMsg>, rooms_seq: u64) {
        self.live.rooms = rooms;
        self.live.rooms_seq = rooms_seq;
    }

    pub fn rooms_seq(&self) -> u64 {
        self.live.rooms_seq
    }

    /// A publication now, due or not.
    pub fn publish_now(
        &mut self,
        telemetry: &mut Telemetry,
        engine: &Engine,
        t_s: f64,
        pan_rad: f64,
    ) {
        self.next_publish_t_s = next_multiple(t_s, PUBLISH_PERIOD_S);
        self.fill(engine, t_s, pan_rad, telemetry.slow_period_s());
        telemetry.publish(&self.live);
    }

    /// The parts of the publication, as `Mission::publish_into` makes them; the grid only
    /// as often as the telemetry logs it (building it reads every cell).
    fn fill(&mut self, engine: &Engine, t_s: f64, pan_rad: f64, grid_period_s: f64) {
        let live = &mut self.live;
        live.version += 1;
        live.export.stamp_s = t_s;
        live.export.phase = engine.phase();
        if let Some(p) = engine.pose() {
            live.pose = Some(PoseMsg {
                t: t_s,
                x: p.x,
                y: p.y,
                theta: p.theta,
                pan_rad,
            });
        }
        live.map_from_odom = engine.localization().map_from_odom();
        live.scan.clone_from(&self.scan);
        if t_s >= self.next_grid_t_s || engine.outcome().is_some() {
            self.next_grid_t_s = next_multiple(t_s, grid_period_s);
            let (occupancy, view) = grid_layers(engine);
            live.grid =
                Arc::new(
                    live.grid
                        .next(*engine.grid().geometry(), occupancy, view, live.version),
                );
        }
        let trajectory = engine.trajectory();
        if engine.map_moves() != live.trail_seq || trajectory.len() != live.trail.len() {
            live.trail_seq = engine.map_moves();
            live.trail = Arc::new(trajectory.iter().map(|p| [p.x, p.y]).collect());
        }
        let path: Vec<[f64; 2]> = engine
            .current_path()
            .map(|p| p.points().iter().map(|q| [q.x, q.y]).collect())
            .unwrap_or_default();
        if path != *live.path {
            live.path = Arc::new(path);
            live.path_seq += 1;
        }
        let objects = export_objects(engine.objects());
        if objects != *live.objects {
            live.objects = Arc::new(objects);
            live.objects_seq += 1;
        }
        let marks = super::operator::OperatorMarks::of(engine);
        if marks != *live.operator {
            live.operator = Arc::new(marks);
            live.operator_seq += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use ::foxglove::schemas::{FrameTransforms, Grid, LaserScan as FoxScan};
    use ::foxglove::Context;
    use prost::Message as _;

    use super::*;
    use crate::foxglove::geometry::Clock;
    use crate::foxglove::test_sink::RecordingSink;
    use crate::foxglove::{TimeBase, TOPICS};
    use crate::runner::{MissionSpec, Stepper};

    /// A minute of a pacom mission without a server: every channel gets its messages at its
    /// rate, stamped in mission time after the fixed epoch. With `--nocapture` it prints the
    /// bytes each channel logged (docs/foxglove.md, "Rates and sizes").
    #[test]
    fn a_headless_mission_logs_every_channel_at_its_rate() {
        let world = drivers::World::builtin("pacom").unwrap().unwrap();
        let spec = MissionSpec::new(world, engine::Strategy::Combined, 1);
        let mut stepper = Stepper::new(&spec).unwrap();
        let context = Context::new();
        let sink = Arc::new(RecordingSink::new());
        context.add_sink(sink.clone());
        let head = drivers::RobotDriver::spec(&stepper.sim)
            .camera
            .head_in_robot;
        let clock = Clock {
            epoch_ns: 1_000_000_000_000,
        };
        let mut telemetry = Telemetry::new(&context, head, TimeBase::Fixed(clock));
        let mut feed = EngineFeed::new(1);
        while stepper.sim.time_s() < 60.0 {
            stepper.step().unwrap();
            let events: Vec<_> = stepper.engine.drain_events().collect();
            let t_s = stepper.sim.time_s();
            let pan = stepper.sim.pan_rad();
            feed.step(
                &mut telemetry,
                &stepper.engine,
                t_s,
                pan,
                stepper.last_frames(),
                &events,
            );
        }
        let count = |topic: &str| sink.get(topic).count;
        // 10 Hz of mission time for the pose and frames, 1 Hz for the grids.
        assert!((595..=602).contains(&count("/tf")), "{}", count("/tf"));
        assert_eq!(count("/robot/pose"), count("/tf"));
        assert!((59..=61).contains(&count("/map")), "{}", count("/map"));
        assert_eq!(count("/view_map"), count("/map"));
        assert!(count("/scan") >= 500, "{}", count("/scan"));
        for topic in [
            "/trajectory",
            "/events",
            "/mission/status",
            "/decision",
            "/frontiers",
        ] {
            assert!(count(topic) >= 1, "{topic}: nothing logged");
        }
        assert!(TOPICS.iter().all(|(t, _)| !t.is_empty()));

        let mut total = 0;
        for (topic, r) in sink.topics.lock().unwrap().iter() {
            total += r.bytes;
            eprintln!("{topic}: {} messages, {} bytes", r.count, r.bytes);
        }
        eprintln!("all channels: {total} bytes in 60 s of mission");
        let tf = sink.get("/tf");
        let t_ns = tf.last_log_time_ns - clock.epoch_ns;
        assert!((t_ns as f64 * 1e-9 - 60.0).abs() < 0.2, "{t_ns}");
        let frames = FrameTransforms::decode(tf.last.as_slice()).unwrap();
        assert_eq!(frames.transforms.len(), 3);
        let grid = Grid::decode(sink.get("/map").last.as_slice()).unwrap();
        let g = stepper.engine.grid().geometry();
        assert_eq!(grid.column_count as usize, g.width);
        assert_eq!(
            grid.data.len(),
            g.width * g.height * crate::foxglove::grid::CELL_STRIDE
        );
        let scan = FoxScan::decode(sink.get("/scan").last.as_slice()).unwrap();
        assert!(scan.ranges.iter().any(|r| r.is_finite()));
    }
}
