//! [`Telemetry`]: the mission as Foxglove channels on one `foxglove::Context`, whatever
//! listens to it (the live WebSocket server, an MCAP writer). Fed with what the server
//! publishes (a [`Live`] and the event broadcast), it logs each part when it changed: the
//! grids and the trajectory at most once per [`SLOW_PERIOD_S`] of mission time, the pose and
//! frames with every publication, the rest when their sequence numbers move.

use std::sync::Arc;

use ::foxglove::schemas::scene_entity_deletion::Type as DeletionType;
use ::foxglove::schemas::{
    FrameTransforms, Grid, LaserScan, Log, PointCloud, PoseInFrame, SceneEntityDeletion,
    SceneUpdate,
};
use ::foxglove::{Channel, Context};
use drivers::Pose2;

use super::decision::{candidates_update, frontiers_cloud};
use super::frames::{frame_transforms, laser_scan, robot_pose};
use super::geometry::{colour, Clock};
use super::grid::{grid_message, Layer};
use super::lines::{lines_update, polyline};
use super::log::{event_log, status_log};
use super::objects::objects_update;
use super::operator::operator_update;
use super::rooms::rooms_update;
use crate::serve::live::Live;
use crate::serve::messages::EventMsg;

/// Mission seconds between two grids (and two trajectories): the map changes cell by cell,
/// a viewer needs it about once a second.
pub const SLOW_PERIOD_S: f64 = 1.0;

/// The first multiple of `period_s` after `t_s`: when the next one is due, so that a
/// period is kept on average whatever the rate of the calls.
pub fn next_multiple(t_s: f64, period_s: f64) -> f64 {
    // The nudge keeps a `t_s` that is a multiple up to rounding (0.3 / 0.1 = 2.999...) from
    // being due again at once.
    ((t_s / period_s + 1e-9).floor() + 1.0) * period_s
}

/// Every topic, its schema, and when it is logged (docs/foxglove.md).
pub const TOPICS: &[(&str, &str)] = &[
    ("/map", "foxglove.Grid"),
    ("/view_map", "foxglove.Grid"),
    ("/scan", "foxglove.LaserScan"),
    ("/tf", "foxglove.FrameTransforms"),
    ("/robot/pose", "foxglove.PoseInFrame"),
    ("/trajectory", "foxglove.SceneUpdate"),
    ("/path", "foxglove.SceneUpdate"),
    ("/objects", "foxglove.SceneUpdate"),
    ("/decision", "foxglove.SceneUpdate"),
    ("/frontiers", "foxglove.PointCloud"),
    ("/rooms", "foxglove.SceneUpdate"),
    ("/operator", "foxglove.SceneUpdate"),
    ("/events", "foxglove.Log"),
    ("/mission/status", "foxglove.Log"),
];

/// How mission time maps onto the messages' stamps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeBase {
    /// Each mission starts at the wall clock's now (the live view).
    Wall,
    /// Mission time after a fixed epoch (a recording that must not depend on when it ran).
    Fixed(Clock),
}

#[cfg(test)]
#[test]
fn the_next_multiple_is_strictly_later() {
    for k in 0..1000 {
        let t_s = f64::from(k) * 0.05;
        let next = next_multiple(t_s, 0.1);
        assert!(
            next > t_s + 0.04 && next <= t_s + 0.1 + 1e-9,
            "{t_s} -> {next}"
        );
    }
}

#[derive(Debug)]
struct Channels {
    map: Channel<Grid>,
    view_map: Channel<Grid>,
    scan: Channel<LaserScan>,
    tf: Channel<FrameTransforms>,
    pose: Channel<PoseInFrame>,
    trajectory: Channel<SceneUpdate>,
    path: Channel<SceneUpdate>,
    objects: Channel<SceneUpdate>,
    decision: Channel<SceneUpdate>,
    frontiers: Channel<PointCloud>,
    rooms: Channel<SceneUpdate>,
    operator: Channel<SceneUpdate>,
    events: Channel<Log>,
    status: Channel<Log>,
}

impl Channels {
    fn new(context: &Arc<Context>) -> Self {
        let at = |topic: &str| context.channel_builder(topic);
        Self {
            map: at("/map").build(),
            view_map: at("/view_map").build(),
            scan: at("/scan").build(),
            tf: at("/tf").build(),
            pose: at("/robot/pose").build(),
            trajectory: at("/trajectory").build(),
            path: at("/path").build(),
            objects: at("/objects").build(),
            decision: at("/decision").build(),
            frontiers: at("/frontiers").build(),
            rooms: at("/rooms").build(),
            operator: at("/operator").build(),
            events: at("/events").build(),
            status: at("/mission/status").build(),
        }
    }
}

/// What was last logged of each part, so that only changes go out.
#[derive(Debug, Clone, Default)]
struct Seen {
    mission_id: Option<u64>,
    /// The grid's geometry sequence and its newest tile version, and when the next may go.
    grid: Option<(u64, u64)>,
    grid_next_t_s: f64,
    trajectory: Option<(u64, usize)>,
    trajectory_next_t_s: f64,
    pose_t_s: Option<f64>,
    scan_stamp_s: Option<f64>,
    path_seq: Option<u64>,
    objects_seq: Option<u64>,
    object_ids: Vec<u64>,
    decision_seq: Option<u64>,
    rooms_seq: Option<u64>,
    operator_seq: Option<u64>,
    status_seq: Option<u64>,
}

/// The mission's Foxglove channels (see the module's documentation).
#[derive(Debug)]
pub struct Telemetry {
    channels: Channels,
    time_base: TimeBase,
    clock: Clock,
    head_in_robot: Pose2,
    /// Mission seconds between two grids and two trajectories (each a whole map or the
    /// whole path): [`SLOW_PERIOD_S`] live, longer into a log, which keeps every one.
    slow_period_s: f64,
    seen: Seen,
    /// Events the broadcast dropped before this reader took them (it lagged).
    pub events_lagged: u64,
}

impl Telemetry {
    /// Channels on `context` for a robot whose camera is mounted at `head_in_robot`.
    pub fn new(context: &Arc<Context>, head_in_robot: Pose2, time_base: TimeBase) -> Self {
        let clock = match time_base {
            TimeBase::Wall => Clock::now_at(0.0),
            TimeBase::Fixed(clock) => clock,
        };
        Self {
            channels: Channels::new(context),
            time_base,
            clock,
            head_in_robot,
            slow_period_s: SLOW_PERIOD_S,
            seen: Seen::default(),
            events_lagged: 0,
        }
    }

    /// Grids and trajectories at most once per `period_s` of mission time (not below
    /// [`SLOW_PERIOD_S`]).
    pub fn with_slow_period(mut self, period_s: f64) -> Self {
        self.slow_period_s = period_s.max(SLOW_PERIOD_S);
        self
    }

    pub fn slow_period_s(&self) -> f64 {
        self.slow_period_s
    }

    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// Logs what changed in `live` since the last call.
    pub fn publish(&mut self, live: &Live) {
        let t_s = live.export.stamp_s;
        if self.seen.mission_id != Some(live.mission_id) {
            // A new mission: everything again, on a clock that starts now.
            let object_ids = std::mem::take(&mut self.seen.object_ids);
            self.seen = Seen {
                mission_id: Some(live.mission_id),
                object_ids,
                ..Seen::default()
            };
            if self.time_base == TimeBase::Wall {
                self.clock = Clock::now_at(t_s);
            }
            self.clear_decision_and_rooms(t_s);
        }
        let stamp = self.clock.stamp(t_s);
        let log_time = self.clock.nanos(t_s);
        let c = &self.channels;
        let seen = &mut self.seen;
        if seen.status_seq != Some(live.status_seq) && c.status.has_sinks() {
            seen.status_seq = Some(live.status_seq);
            c.status
                .log_with_time(&status_log(&live.status, stamp), log_time);
        }
        if let Some(pose) = &live.pose {
            if seen.pose_t_s != Some(pose.t) {
                seen.pose_t_s = Some(pose.t);
                let in_map = Pose2::new(pose.x, pose.y, pose.theta);
                c.pose.log_with_time(&robot_pose(&in_map, stamp), log_time);
                let frames = frame_transforms(
                    &live.map_from_odom,
                    &in_map,
                    &self.head_in_robot,
                    pose.pan_rad,
                    stamp,
                );
                c.tf.log_with_time(&frames, log_time);
            }
        }
        if let Some(scan) = &live.scan {
            if seen.scan_stamp_s != Some(scan.stamp_s) && c.scan.has_sinks() {
                seen.scan_stamp_s = Some(scan.stamp_s);
                c.scan.log_with_time(&laser_scan(scan, stamp), log_time);
            }
        }
        let grid = &live.grid;
        let grid_key = (
            grid.geometry_seq,
            grid.versions.iter().flatten().copied().max().unwrap_or(0),
        );
        let grid_due =
            seen.grid.is_none() || seen.grid != Some(grid_key) && t_s >= seen.grid_next_t_s;
        if grid_due && (c.map.has_sinks() || c.view_map.has_sinks()) && grid.geometry.width > 0 {
            seen.grid = Some(grid_key);
            seen.grid_next_t_s = next_multiple(t_s, self.slow_period_s);
            if c.map.has_sinks() {
                c.map
                    .log_with_time(&grid_message(grid, Layer::Occupancy, stamp), log_time);
            }
            if c.view_map.has_sinks() {
                c.view_map
                    .log_with_time(&grid_message(grid, Layer::Viewed, stamp), log_time);
            }
        }
        let trajectory_key = (live.trail_seq, live.trail.len());
        let trajectory_due = seen.trajectory.is_none()
            || seen.trajectory != Some(trajectory_key)
                && (t_s >= seen.trajectory_next_t_s
                    || seen
                        .trajectory
                        .is_some_and(|(seq, _)| seq != live.trail_seq));
        if trajectory_due && c.trajectory.has_sinks() {
            seen.trajectory = Some(trajectory_key);
            seen.trajectory_next_t_s = next_multiple(t_s, self.slow_period_s);
            let line = polyline(&live.trail, 0.02, 2.0, colour([250, 120, 40], 1.0));
            c.trajectory
                .log_with_time(&lines_update("trajectory", vec![line], stamp), log_time);
        }
        if seen.path_seq != Some(live.path_seq) && c.path.has_sinks() {
            seen.path_seq = Some(live.path_seq);
            let line = polyline(&live.path, 0.03, 3.0, colour([60, 220, 120], 1.0));
            c.path
                .log_with_time(&lines_update("path", vec![line], stamp), log_time);
        }
        if seen.objects_seq != Some(live.objects_seq) && c.objects.has_sinks() {
            seen.objects_seq = Some(live.objects_seq);
            let update = objects_update(&live.objects, &seen.object_ids, stamp);
            seen.object_ids = live.objects.iter().map(|o| o.id).collect();
            c.objects.log_with_time(&update, log_time);
        }
        if let Some(decision) = &live.decision {
            if seen.decision_seq != Some(decision.seq)
                && (c.decision.has_sinks() || c.frontiers.has_sinks())
            {
                seen.decision_seq = Some(decision.seq);
                c.decision
                    .log_with_time(&candidates_update(decision, stamp), log_time);
                c.frontiers
                    .log_with_time(&frontiers_cloud(&decision.frontiers, stamp), log_time);
            }
        }
        if seen.rooms_seq != Some(live.rooms_seq) && c.rooms.has_sinks() {
            seen.rooms_seq = Some(live.rooms_seq);
            c.rooms
                .log_with_time(&rooms_update(&live.rooms, stamp), log_time);
        }
        if seen.operator_seq != Some(live.operator_seq) && c.operator.has_sinks() {
            seen.operator_seq = Some(live.operator_seq);
            c.operator
                .log_with_time(&operator_update(&live.operator, stamp), log_time);
        }
    }

    /// Logs everything in `live` again, changed or not: a viewer that subscribed since the
    /// last change (the protocol keeps no last message) gets the map of a paused or ended
    /// mission too.
    pub fn republish(&mut self, live: &Live) {
        let keep = Seen {
            mission_id: self.seen.mission_id,
            object_ids: std::mem::take(&mut self.seen.object_ids),
            ..Seen::default()
        };
        self.seen = keep;
        self.publish(live);
    }

    /// A new mission has made no decision and found no rooms yet: the last mission's go.
    fn clear_decision_and_rooms(&self, t_s: f64) {
        let stamp = self.clock.stamp(t_s);
        let log_time = self.clock.nanos(t_s);
        let clear = SceneUpdate {
            deletions: vec![SceneEntityDeletion {
                timestamp: Some(stamp),
                r#type: DeletionType::All as i32,
                id: String::new(),
            }],
            entities: Vec::new(),
        };
        self.channels.decision.log_with_time(&clear, log_time);
        self.channels.rooms.log_with_time(&clear, log_time);
        let empty = frontiers_cloud(&[], stamp);
        self.channels.frontiers.log_with_time(&empty, log_time);
    }

    /// Logs one of the mission's events.
    pub fn event(&mut self, event: &EventMsg) {
        let stamp = self.clock.stamp(event.t);
        self.channels
            .events
            .log_with_time(&event_log(event, stamp), self.clock.nanos(event.t));
    }
}
