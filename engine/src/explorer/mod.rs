//! The mission state machine: decide, go, sweep, repeat, until the camera has seen enough.

use drivers::{
    ActuatorCommand, CameraState, LaserScan, Pose2, RobotSpec, SensorFrame, VelocityCommand,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use super::config::{EngineConfig, SweepPolicy, Weights};
use super::localization::Localizer;
use super::objects::ObjectMap;
use crate::decision::gain::GainEvaluator;
use crate::decision::sampling::{SampledPose, Sampler, Target};
use crate::decision::scoring::{best, score_all, Candidate, CandidateSource, Dominant};
use crate::map::cellflags::CellFlags;
use crate::map::geometry::Cell;
use crate::map::grid::{Occupancy, OccupancyGrid};
use crate::map::viewmap::ViewMap;
use crate::planning::blacklist::Blacklist;
use crate::planning::costmap::{Costmap, CostmapParams, Traversal};
use crate::planning::follower::{FollowStep, Follower, FollowerParams};
use crate::planning::path::Path;
use crate::planning::travel::TravelMap;

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("invalid weights: {0}")]
    Weights(String),
    #[error("invalid engine config: {0}")]
    Config(String),
}

/// How an exploration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// The camera has seen the target fraction of the known free area.
    Complete,
    /// No candidate anywhere has anything left to gain.
    Exhausted,
    /// Too many goals in a row could not be reached.
    Stalled,
}

/// What the mission is doing now.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionPhase {
    #[default]
    /// Waiting for the first odometry and scan.
    Starting,
    Exploring,
    /// Exploration is over; revisiting uncertain objects (paper, section 4).
    Improving,
    Finished,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalOutcome {
    Pending,
    Reached,
    /// No path any more, or no progress for too long; its area is blacklisted.
    Abandoned,
    /// The goal itself turned out to be too close to an obstacle.
    Invalidated,
}

/// One chosen goal and why it was chosen.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalRecord {
    pub decided_at_s: f64,
    pub candidate: Candidate,
    pub dominant: Dominant,
    /// The weights in force for this decision (a met objective has weight 0).
    pub weights: Weights,
    /// Candidates evaluated for this decision.
    pub candidates_evaluated: usize,
    pub outcome: GoalOutcome,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct EngineStats {
    pub decisions: u64,
    pub goals_reached: u64,
    pub goals_abandoned: u64,
    pub replans: u64,
    pub safety_stops: u64,
    pub sweeps: u64,
    /// Frames with non-finite values or poses beyond `MAX_POSE_COORD_M`, and scans the map
    /// cannot grow to hold (`geometry::MAX_GRID_CELLS`): ignored.
    pub rejected_frames: u64,
}

#[derive(Debug, Clone)]
enum State {
    Starting,
    /// Turning on the spot once at the start, so that a forward-looking laser maps all
    /// around the robot before the first decision.
    Spinning {
        last_theta: f64,
        turned_rad: f64,
        started_s: f64,
    },
    Deciding,
    Navigating(Navigation),
    Sweeping(Sweep),
    /// Standing at a viewing position with the head on an object.
    Looking(Look),
    Finished(Outcome),
}

/// Why the robot is driving somewhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Purpose {
    /// To an exploration goal, `goals[index]`.
    Explore(usize),
    /// To a viewing position, `visits[index]`.
    Improve(usize),
}

#[derive(Debug, Clone)]
struct Navigation {
    follower: Follower,
    purpose: Purpose,
    /// Heading wanted at the goal.
    heading_rad: f64,
    best_remaining_m: f64,
    last_progress_s: f64,
    /// Since when the safety check has kept the robot from driving forward.
    blocked_since_s: Option<f64>,
    /// Backing off an obstacle until then.
    backing_until_s: Option<f64>,
    /// Tracking the path closely until then (the safety check stopped the robot).
    precise_until_s: f64,
}

#[derive(Debug, Clone, Copy)]
struct Sweep {
    /// Heading to pan_min first, then to pan_max.
    to_max: bool,
    stage_started_s: f64,
}

/// Around the robot, cells too close to obstacles for planning but wide enough for the
/// footprint stay passable, so that a robot that ended up there can get out.
const ESCAPE_RADIUS_M: f64 = 0.6;
/// Camera updates are skipped while neither the robot nor the head has moved this much.
const VIEW_UPDATE_MOVE_M: f64 = 0.03;
const VIEW_UPDATE_TURN_RAD: f64 = 0.02;

#[derive(Debug, Clone)]
pub struct Engine {
    config: EngineConfig,
    spec: RobotSpec,
    costmap_params: CostmapParams,
    follower_params: FollowerParams,
    grid: OccupancyGrid,
    view: ViewMap,
    blacklist: Blacklist,
    /// What each cell is for the decision: rebuilt at each, kept for its buffers.
    cells: CellFlags,
    /// Rebuilt at every decision and replan; kept so that their buffers are reused.
    costmap: Costmap,
    travel: TravelMap,
    rng: ChaCha8Rng,
    pose: Option<Pose2>,
    now_s: f64,
    pan_rad: f64,
    last_view_update: Option<(Pose2, f64)>,
    scans: u64,
    state: State,
    goals: Vec<GoalRecord>,
    last_candidates: Vec<Candidate>,
    stats: EngineStats,
    consecutive_failures: usize,
    /// Free distance in front of the footprint along the robot's heading, from the latest scan.
    clear_ahead_m: f64,
    path_check_needed: bool,
    objects: ObjectMap,
    /// When and how exploration ended, once it has.
    exploration_end: Option<ExplorationEnd>,
    visits: Vec<ImprovementVisit>,
    improvement_counts: ImprovementCounts,
    /// The object tracks as exploration ended, before the improvement phase touched them.
    tracks_at_exploration_end: Vec<super::objects::Track>,
    trajectory: Vec<TrajectoryPoint>,
    /// Odometry's correction: every pose below is `pose_in_map`, never a raw odometry pose.
    localizer: Localizer,
    /// The frontier regions of the latest decision, as it used them.
    decision_frontiers: Vec<crate::map::components::Component>,
    events: EventQueue,
}

/// The end of the exploration phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExplorationEnd {
    pub outcome: Outcome,
    pub t_s: f64,
}

/// A pose of the robot's trajectory (its own estimate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrajectoryPoint {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

/// Trajectory points are kept every this far or this much turn.
const TRAJECTORY_STEP_M: f64 = 0.1;
const TRAJECTORY_TURN_RAD: f64 = 0.3;

impl Engine {
    pub fn new(config: EngineConfig, spec: RobotSpec) -> Result<Self, EngineError> {
        config.weights.validate().map_err(EngineError::Weights)?;
        config.objects.validate().map_err(EngineError::Config)?;
        config.improvement.validate().map_err(EngineError::Config)?;
        config.rooms.validate().map_err(EngineError::Config)?;
        config
            .localization
            .validate()
            .map_err(EngineError::Config)?;
        if config.candidates == 0 {
            return Err(EngineError::Config("candidates must be at least 1".into()));
        }
        if !(config.camera_coverage_goal > 0.0 && config.camera_coverage_goal <= 1.0) {
            return Err(EngineError::Config(format!(
                "camera_coverage_goal must be in (0, 1], got {}",
                config.camera_coverage_goal
            )));
        }
        let costmap_params = config
            .costmap
            .unwrap_or_else(|| CostmapParams::for_robot(spec.radius_m));
        let follower_params = FollowerParams {
            max_linear_m_s: spec.max_linear_m_s,
            max_angular_rad_s: spec.max_angular_rad_s,
            lookahead_m: config.lookahead_m,
            goal_tolerance_m: config.goal_tolerance_m,
            heading_tolerance_rad: config.heading_tolerance_rad,
            turn_in_place_rad: 0.8,
        };
        let grid = OccupancyGrid::new(config.occupancy);
        let view = ViewMap::new(*grid.geometry());
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        let objects = ObjectMap::new(config.objects);
        let localizer = Localizer::new(config.localization);
        Ok(Self {
            config,
            spec,
            costmap_params,
            follower_params,
            grid,
            view,
            blacklist: Blacklist::default(),
            cells: CellFlags::default(),
            costmap: Costmap::new(costmap_params),
            travel: TravelMap::new(),
            rng,
            pose: None,
            now_s: 0.0,
            pan_rad: 0.0,
            last_view_update: None,
            scans: 0,
            state: State::Starting,
            goals: Vec::new(),
            last_candidates: Vec::new(),
            stats: EngineStats::default(),
            consecutive_failures: 0,
            clear_ahead_m: f64::INFINITY,
            path_check_needed: false,
            objects,
            exploration_end: None,
            visits: Vec::new(),
            improvement_counts: ImprovementCounts::default(),
            tracks_at_exploration_end: Vec::new(),
            trajectory: Vec::new(),
            localizer,
            decision_frontiers: Vec::new(),
            events: EventQueue::default(),
        })
    }

    pub fn config(&self) -> &EngineConfig {
        &self.config
    }

    /// Changes the score's weights from the next decision on (an operator retuning a mission).
    pub fn set_weights(&mut self, weights: Weights) -> Result<(), EngineError> {
        weights.validate().map_err(EngineError::Weights)?;
        self.config.weights = weights;
        Ok(())
    }

    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    pub fn view_map(&self) -> &ViewMap {
        &self.view
    }

    /// The robot's pose in the map (odometry corrected by scan matching).
    pub fn pose(&self) -> Option<Pose2> {
        self.pose
    }

    /// Scan matching: the correction, the pose covariance, counts and failed matches.
    pub fn localization(&self) -> &Localizer {
        &self.localizer
    }

    pub fn goals(&self) -> &[GoalRecord] {
        &self.goals
    }

    /// Candidates of the latest decision, scored.
    pub fn last_candidates(&self) -> &[Candidate] {
        &self.last_candidates
    }

    pub fn blacklist(&self) -> &Blacklist {
        &self.blacklist
    }

    pub fn stats(&self) -> EngineStats {
        self.stats
    }

    /// What happened since the last drain, oldest first; the queue is empty afterwards.
    pub fn drain_events(&mut self) -> impl Iterator<Item = EngineEvent> + '_ {
        self.events.drain()
    }

    pub fn pending_event_count(&self) -> usize {
        self.events.len()
    }

    /// What happened since the last drain, without draining.
    pub fn pending_events(&self) -> impl Iterator<Item = &EngineEvent> {
        self.events.pending()
    }

    /// Events lost because the caller did not drain in time (bounded queue).
    pub fn events_dropped(&self) -> u64 {
        self.events.dropped()
    }

    /// The path being followed, if any.
    pub fn current_path(&self) -> Option<&Path> {
        match &self.state {
            State::Navigating(n) => Some(n.follower.path()),
            _ => None,
        }
    }

    pub fn phase(&self) -> MissionPhase {
        match self.state {
            State::Starting => MissionPhase::Starting,
            State::Finished(_) => MissionPhase::Finished,
            _ if self.exploration_end.is_some() => MissionPhase::Improving,
            _ => MissionPhase::Exploring,
        }
    }

    /// The semantic map's objects.
    pub fn objects(&self) -> &ObjectMap {
        &self.objects
    }

    /// How exploration ended, once it has (the improvement phase may still be running).
    pub fn exploration_end(&self) -> Option<ExplorationEnd> {
        self.exploration_end
    }

    /// The object tracks as they were when exploration ended (empty before then).
    pub fn tracks_at_exploration_end(&self) -> &[super::objects::Track] {
        &self.tracks_at_exploration_end
    }

    /// Tracks the improvement phase removed without visiting them.
    pub fn improvement_counts(&self) -> ImprovementCounts {
        self.improvement_counts
    }

    /// The improvement phase's visits so far.
    pub fn improvement_visits(&self) -> &[ImprovementVisit] {
        &self.visits
    }

    /// The free space of the current map split into rooms and doors.
    pub fn rooms(&self) -> Result<super::rooms::RoomMap, EngineError> {
        super::rooms::segment_rooms(&self.grid, &self.config.rooms).map_err(EngineError::Config)
    }

    /// The robot's path so far, every [`TRAJECTORY_STEP_M`].
    pub fn trajectory(&self) -> &[TrajectoryPoint] {
        &self.trajectory
    }

    pub fn outcome(&self) -> Option<Outcome> {
        match self.state {
            State::Finished(o) => Some(o),
            _ => None,
        }
    }

    /// (seen, free) cells: the camera's coverage of the known free area.
    pub fn camera_coverage_counts(&self) -> (usize, usize) {
        self.view.coverage_of(&self.grid)
    }

    /// Feeds one frame; returns the commands to send now (possibly none).
    pub fn handle(&mut self, frame: &SensorFrame) -> Vec<ActuatorCommand> {
        if !frame_is_finite(frame) {
            self.stats.rejected_frames += 1;
            return Vec::new();
        }
        self.now_s = self.now_s.max(frame.stamp_s());
        let phase_before = self.phase();
        let commands = self.handle_valid(frame);
        let phase = self.phase();
        if phase != phase_before {
            let t_s = self.now_s;
            self.events.push(EngineEvent::PhaseChanged { t_s, phase });
            if let Some(outcome) = self.outcome() {
                self.events
                    .push(EngineEvent::MissionFinished { t_s, outcome });
            }
        }
        commands
    }

    fn handle_valid(&mut self, frame: &SensorFrame) -> Vec<ActuatorCommand> {
        match frame {
            SensorFrame::Laser(scan) => {
                self.integrate_scan(scan);
                Vec::new()
            }
            SensorFrame::Camera(camera) => {
                self.observe_camera(camera);
                Vec::new()
            }
            SensorFrame::Detections(detections) => {
                self.observe_detections(detections);
                Vec::new()
            }
            SensorFrame::Odometry(odom) => {
                self.localizer.observe_odometry(&odom.pose);
                let pose = self.localizer.pose_in_map(&odom.pose);
                self.pose = Some(pose);
                self.record_trajectory(odom.stamp_s, pose);
                self.tick()
            }
        }
    }

    fn integrate_scan(&mut self, scan: &LaserScan) {
        // Matched against the map as it was before this scan, then integrated where it fits.
        let pose = self.localizer.localize(scan, &self.grid);
        if let Some(failure) = self.localizer.take_failure_run_started() {
            self.events.push(EngineEvent::LocalizationFailed {
                t_s: self.now_s,
                failure,
            });
        }
        let footprint = if self.scans == 0 {
            self.grid
                .clear_footprint(pose.position(), self.spec.radius_m)
        } else {
            Ok(())
        };
        // A scan the map cannot grow to hold (past MAX_GRID_CELLS) is a bad frame: counted,
        // and the map stays as it was.
        if footprint
            .and_then(|()| self.grid.integrate_scan(scan, &pose))
            .is_err()
        {
            self.stats.rejected_frames += 1;
            return;
        }
        self.view.fit(self.grid.geometry());
        self.scans += 1;
        self.clear_ahead_m = clear_ahead_m(scan, self.spec.radius_m + SAFETY_MARGIN_M);
        self.path_check_needed = true;
    }

    fn observe_camera(&mut self, camera: &CameraState) {
        self.pan_rad = camera.pan_rad;
        if self.scans == 0 {
            return;
        }
        let pose = self.localizer.pose_in_map(&camera.odom_pose);
        if let Some((last, last_pan)) = self.last_view_update {
            let moved = last.distance_to(&pose) >= VIEW_UPDATE_MOVE_M
                || drivers::wrap_angle(last.theta - pose.theta).abs() >= VIEW_UPDATE_TURN_RAD
                || (last_pan - camera.pan_rad).abs() >= VIEW_UPDATE_TURN_RAD;
            if !moved {
                return;
            }
        }
        let fan = ViewMap::camera_fan(&self.spec.camera, &pose, camera.pan_rad);
        self.view.observe(&self.grid, &fan);
        self.last_view_update = Some((pose, camera.pan_rad));
    }

    fn record_trajectory(&mut self, t: f64, pose: Pose2) {
        let far = self.trajectory.last().is_none_or(|p| {
            (p.x - pose.x).hypot(p.y - pose.y) >= TRAJECTORY_STEP_M
                || drivers::wrap_angle(p.theta - pose.theta).abs() >= TRAJECTORY_TURN_RAD
        });
        if far {
            self.trajectory.push(TrajectoryPoint {
                t,
                x: pose.x,
                y: pose.y,
                theta: pose.theta,
            });
        }
    }

    fn tick(&mut self) -> Vec<ActuatorCommand> {
        let Some(pose) = self.pose else {
            return Vec::new();
        };
        let state = std::mem::replace(&mut self.state, State::Deciding);
        let (next, commands) = match state {
            State::Starting if self.scans == 0 => (State::Starting, Vec::new()),
            State::Starting if self.config.initial_spin => {
                self.spin(pose.theta, 0.0, self.now_s, &pose)
            }
            State::Spinning {
                last_theta,
                turned_rad,
                started_s,
            } => {
                let turned = turned_rad + drivers::wrap_angle(pose.theta - last_theta).abs();
                self.spin(pose.theta, turned, started_s, &pose)
            }
            State::Starting | State::Deciding => self.decide_and_go(&pose),
            State::Navigating(nav) => self.navigate(nav, &pose),
            State::Sweeping(sweep) => self.sweep(sweep, &pose),
            State::Looking(look) => self.look(look, &pose),
            State::Finished(o) => (State::Finished(o), Vec::new()),
        };
        self.state = next;
        commands
    }

    fn spin(
        &mut self,
        theta: f64,
        turned_rad: f64,
        started_s: f64,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        // A base that does not turn (fault) must not hold the mission.
        let limit_s = 3.0 * std::f64::consts::TAU / self.spec.max_angular_rad_s.max(0.1);
        if turned_rad >= std::f64::consts::TAU || self.now_s - started_s > limit_s {
            let (state, mut commands) = self.decide_and_go(pose);
            commands.insert(0, ActuatorCommand::Velocity(VelocityCommand::STOP));
            return (state, commands);
        }
        let v = VelocityCommand {
            linear_m_s: 0.0,
            angular_rad_s: self.spec.max_angular_rad_s,
        };
        (
            State::Spinning {
                last_theta: theta,
                turned_rad,
                started_s,
            },
            vec![ActuatorCommand::Velocity(v)],
        )
    }

    fn finish(&mut self, outcome: Outcome) -> (State, Vec<ActuatorCommand>) {
        self.last_candidates.clear();
        (
            State::Finished(outcome),
            vec![ActuatorCommand::Stop, ActuatorCommand::Pan { pan_rad: 0.0 }],
        )
    }

    fn start_sweep(&mut self, goal_index: usize) -> (State, Vec<ActuatorCommand>) {
        // The baselines differ from the paper's method in goal selection only: they sweep at
        // every goal as it does.
        let looking =
            self.goals[goal_index].weights.lambda_obj > 0.0 || self.config.selection.is_baseline();
        let sweep = match self.config.sweep {
            SweepPolicy::Always => true,
            SweepPolicy::WhenLooking => looking,
            SweepPolicy::Never => false,
        };
        if !sweep {
            return (
                State::Deciding,
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        }
        self.stats.sweeps += 1;
        self.events
            .push(EngineEvent::SweepStarted { t_s: self.now_s });
        let sweep = Sweep {
            to_max: false,
            stage_started_s: self.now_s,
        };
        (
            State::Sweeping(sweep),
            vec![
                ActuatorCommand::Velocity(VelocityCommand::STOP),
                ActuatorCommand::Pan {
                    pan_rad: self.spec.camera.pan_min_rad,
                },
            ],
        )
    }

    fn sweep(&mut self, mut sweep: Sweep, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        let camera = &self.spec.camera;
        let target = if sweep.to_max {
            camera.pan_max_rad
        } else {
            camera.pan_min_rad
        };
        // A head that never reports reaching its target (hardware fault) must not hold the
        // mission: give each stage twice its nominal time plus a margin.
        let nominal_s = (camera.pan_max_rad - camera.pan_min_rad) / camera.pan_rate_rad_s.max(1e-3);
        let timed_out = self.now_s - sweep.stage_started_s > 2.0 * nominal_s + 2.0;
        let there = (self.pan_rad - target).abs() < 0.01;
        if !(there || timed_out) {
            return (
                State::Sweeping(sweep),
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        }
        if !sweep.to_max {
            sweep.to_max = true;
            sweep.stage_started_s = self.now_s;
            let cmd = ActuatorCommand::Pan {
                pan_rad: camera.pan_max_rad,
            };
            return (State::Sweeping(sweep), vec![cmd]);
        }
        self.events.push(EngineEvent::SweepDone { t_s: self.now_s });
        // Look ahead again while driving to the next goal.
        let (state, mut commands) = self.decide_and_go(pose);
        commands.insert(0, ActuatorCommand::Pan { pan_rad: 0.0 });
        (state, commands)
    }
}

/// Largest |x| or |y| of a pose in a frame, metres: beyond it no map could hold the robot
/// (`geometry::MAX_GRID_CELLS`), and such a pose is a corrupt frame, not a journey.
pub const MAX_POSE_COORD_M: f64 = 1e5;

fn pose_ok(p: &Pose2) -> bool {
    p.is_finite() && p.x.abs() <= MAX_POSE_COORD_M && p.y.abs() <= MAX_POSE_COORD_M
}

fn frame_is_finite(frame: &SensorFrame) -> bool {
    match frame {
        SensorFrame::Odometry(o) => {
            o.stamp_s.is_finite()
                && pose_ok(&o.pose)
                && o.linear_m_s.is_finite()
                && o.angular_rad_s.is_finite()
        }
        SensorFrame::Laser(l) => {
            l.stamp_s.is_finite()
                && pose_ok(&l.odom_pose)
                && pose_ok(&l.laser_in_robot)
                && l.angle_min_rad.is_finite()
                && l.angle_increment_rad.is_finite()
                && l.range_max_m.is_finite()
                && l.range_max_m > 0.0
                && l.range_max_m <= 100.0
                && l.ranges_m.len() <= 100_000
        }
        SensorFrame::Camera(c) => {
            c.stamp_s.is_finite()
                && c.pan_rad.is_finite()
                && c.tilt_rad.is_finite()
                && pose_ok(&c.odom_pose)
        }
        // Each detection is checked (and counted) by the object map.
        SensorFrame::Detections(d) => {
            d.stamp_s.is_finite() && d.pan_rad.is_finite() && pose_ok(&d.odom_pose)
        }
    }
}

mod baseline;
mod deciding;
mod events;
pub use events::{Decision, EngineEvent, EventQueue, TrackRemoval, MAX_PENDING_EVENTS};
mod improving;
mod navigation;
use improving::Look;
pub use improving::{ImprovementCounts, ImprovementVisit, VisitOutcome};
use navigation::{clear_ahead_m, SAFETY_MARGIN_M};
#[cfg(test)]
mod tests;
