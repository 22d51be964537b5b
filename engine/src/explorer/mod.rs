//! The mission state machine: decide, go, sweep, repeat, until the camera has seen enough.

use drivers::{ActuatorCommand, CameraState, LaserScan, Pose2, RobotSpec, SensorFrame};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{EngineConfig, Planner, Weights};
use super::localization::{LocalizationMode, Localizer, MotionFilter, MotionFilterStats};
use super::objects::ObjectMap;
use crate::decision::scoring::Candidate;
use crate::map::cellflags::CellFlags;
use crate::map::grid::OccupancyGrid;
use crate::map::viewmap::ViewMap;
use crate::planning::blacklist::Blacklist;
use crate::planning::costmap::{Costmap, CostmapParams};
use crate::planning::follower::{Follower, FollowerParams};
use crate::planning::path::Path;
use crate::planning::travel::TravelMap;

#[derive(Debug, thiserror::Error)]
pub enum EngineError {
    #[error("invalid weights: {0}")]
    Weights(String),
    #[error("invalid engine config: {0}")]
    Config(String),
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
    /// Standing at (or short of) the operator's goal until it is cleared (`operator_goal.rs`);
    /// the operator's goal is driven to as `Navigating` with [`Purpose::Operator`].
    Operator,
    Finished(Outcome),
}

/// Why the robot is driving somewhere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Purpose {
    /// To an exploration goal, `goals[index]`.
    Explore(usize),
    /// To a viewing position, `visits[index]`.
    Improve(usize),
    /// To the operator's goal, or home.
    Operator,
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
    /// The pan angles panned to, in order: the whole range, or the part that still gains.
    pans_rad: [f64; 2],
    /// Heading to `pans_rad[1]` (else to `pans_rad[0]`).
    second: bool,
    stage_started_s: f64,
}

/// Around the robot, cells too close to obstacles for planning but wide enough for the
/// footprint stay passable, so that a robot that ended up there can get out.
const ESCAPE_RADIUS_M: f64 = 0.6;
/// Camera updates are skipped while neither the robot nor the head has moved this much.
const VIEW_UPDATE_MOVE_M: f64 = 0.03;
const VIEW_UPDATE_TURN_RAD: f64 = 0.02;

/// How fast the tour's turns on the spot brake (`FollowerParams::turn_braking_rad_s2`): half
/// the simulated base's angular acceleration limit (docs/worlds.md), a margin for a control
/// step's delay and for real bases that brake less hard.
const TURN_BRAKING_RAD_S2: f64 = 1.5;

/// Trajectory points are kept every this far or this much turn.
const TRAJECTORY_STEP_M: f64 = 0.1;
const TRAJECTORY_TURN_RAD: f64 = 0.3;

impl Engine {
    pub fn new(config: EngineConfig, spec: RobotSpec) -> Result<Self, EngineError> {
        config.weights.validate().map_err(EngineError::Weights)?;
        config.objects.validate().map_err(EngineError::Config)?;
        config.improvement.validate().map_err(EngineError::Config)?;
        config.rooms.validate().map_err(EngineError::Config)?;
        config.tour.validate().map_err(EngineError::Config)?;
        config
            .localization
            .validate()
            .map_err(EngineError::Config)?;
        config.slam.validate().map_err(EngineError::Config)?;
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
            turn_braking_rad_s2: (config.planner == Planner::Tour
                && !config.selection.is_baseline())
            .then_some(TURN_BRAKING_RAD_S2),
        };
        let limits = crate::parameters::ParameterLimits::of(&spec);
        let grid = OccupancyGrid::new(config.occupancy);
        let view = ViewMap::new(*grid.geometry());
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        let objects = ObjectMap::new(config.objects);
        let localizer = Localizer::new(config.localization);
        let slam = (config.localization.mode == super::localization::LocalizationMode::Slam)
            .then(|| slam_mapping::SlamMapping::new(&config));
        Ok(Self {
            setup: Setup {
                config,
                spec,
                costmap_params,
                follower_params,
                limits,
            },
            map: MapState {
                grid,
                view,
                blacklist: Blacklist::default(),
                keepouts: Vec::new(),
                zones: Vec::new(),
                zones_version: 0,
                zones_changed: false,
                zone_cells: Default::default(),
                forgotten_trodden: Vec::new(),
                objects,
                localizer,
                motion_filter: MotionFilter::new(),
                scans: 0,
                last_view_update: None,
                tour: Default::default(),
                frontier_looks: Default::default(),
                slam,
            },
            scratch: Scratch {
                cells: CellFlags::default(),
                costmap: Costmap::new(costmap_params),
                travel: TravelMap::new(),
                rng,
                last_candidates: Vec::new(),
                decision_frontiers: Vec::new(),
                global: Default::default(),
                last_tour: Vec::new(),
            },
            now: Now {
                pose: None,
                now_s: 0.0,
                pan_rad: 0.0,
                clear_ahead_m: f64::INFINITY,
                scan_target_rad: 0.0,
                scan_started_s: f64::NEG_INFINITY,
                gaze_pan_rad: f64::NAN,
                gaze_sent_s: f64::NEG_INFINITY,
                doubt_gaze: Default::default(),
                path_check_needed: false,
                anchor: None,
                resume_finish: None,
            },
            state: State::Starting,
            record: Record {
                goals: Vec::new(),
                stats: EngineStats::default(),
                consecutive_failures: 0,
                exploration_end: None,
                visits: Vec::new(),
                improvement_counts: ImprovementCounts::default(),
                tracks_at_exploration_end: Vec::new(),
                trajectory: Vec::new(),
                passing_looks: std::collections::BTreeMap::new(),
            },
            events: EventQueue::default(),
            operator: Default::default(),
            corrections: Default::default(),
        })
    }

    pub fn config(&self) -> &EngineConfig {
        &self.setup.config
    }

    /// Changes the score's weights from the next decision on (an operator retuning a mission).
    pub fn set_weights(&mut self, weights: Weights) -> Result<(), EngineError> {
        weights.validate().map_err(EngineError::Weights)?;
        self.setup.config.weights = weights;
        Ok(())
    }

    pub fn grid(&self) -> &OccupancyGrid {
        &self.map.grid
    }

    pub fn view_map(&self) -> &ViewMap {
        &self.map.view
    }

    /// The robot's pose in the map (odometry corrected by scan matching).
    pub fn pose(&self) -> Option<Pose2> {
        self.now.pose
    }

    /// Scan matching: the correction, the pose covariance, counts and failed matches.
    /// The SLAM's counts and the map's rebuilds, under `localization.mode = slam`.
    pub fn slam_stats(&self) -> Option<(crate::slam::SlamStats, u64)> {
        self.map
            .slam
            .as_ref()
            .map(|m| (m.slam().stats(), m.rebuilds))
    }

    /// How many times an optimisation moved what is placed in the map (the trajectory, the
    /// goals, the objects) since the start: a reader that copies them copies them again when
    /// it changes. 0 without SLAM.
    pub fn map_moves(&self) -> u64 {
        self.map.slam.as_ref().map_or(0, |m| m.moves)
    }

    pub fn localization(&self) -> &Localizer {
        &self.map.localizer
    }

    /// Scans the motion filter let through to the matcher and scans it placed by odometry
    /// (both zero with odometry alone, which matches nothing).
    pub fn motion_filter_stats(&self) -> MotionFilterStats {
        self.map.motion_filter.stats()
    }

    pub fn goals(&self) -> &[GoalRecord] {
        &self.record.goals
    }

    /// Candidates of the latest decision, scored.
    pub fn last_candidates(&self) -> &[Candidate] {
        &self.scratch.last_candidates
    }

    pub fn blacklist(&self) -> &Blacklist {
        &self.map.blacklist
    }

    pub fn stats(&self) -> EngineStats {
        self.record.stats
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
            _ if self.operator.work_outcome.is_some() => MissionPhase::ReturningHome,
            _ if self.operator.goal.is_some() => MissionPhase::OperatorGoal,
            _ if self.record.exploration_end.is_some() => MissionPhase::Improving,
            _ => MissionPhase::Exploring,
        }
    }

    /// The semantic map's objects.
    pub fn objects(&self) -> &ObjectMap {
        &self.map.objects
    }

    /// How exploration ended, once it has (the improvement phase may still be running).
    pub fn exploration_end(&self) -> Option<ExplorationEnd> {
        self.record.exploration_end
    }

    /// The object tracks as they were when exploration ended (empty before then).
    pub fn tracks_at_exploration_end(&self) -> &[super::objects::Track] {
        &self.record.tracks_at_exploration_end
    }

    /// Tracks the improvement phase removed without visiting them.
    pub fn improvement_counts(&self) -> ImprovementCounts {
        self.record.improvement_counts
    }

    /// The improvement phase's visits so far.
    pub fn improvement_visits(&self) -> &[ImprovementVisit] {
        &self.record.visits
    }

    /// The free space of the current map split into rooms and doors.
    pub fn rooms(&self) -> Result<super::rooms::RoomMap, EngineError> {
        super::rooms::segment_rooms_corrected(
            &self.map.grid,
            &self.setup.config.rooms,
            &self.corrections.rooms,
        )
        .map_err(EngineError::Config)
    }

    /// The robot's path so far, every [`TRAJECTORY_STEP_M`].
    pub fn trajectory(&self) -> &[TrajectoryPoint] {
        &self.record.trajectory
    }

    pub fn outcome(&self) -> Option<Outcome> {
        match self.state {
            State::Finished(o) => Some(o),
            _ => None,
        }
    }

    /// (seen, free) cells: the camera's coverage of the known free area.
    pub fn camera_coverage_counts(&self) -> (usize, usize) {
        self.map.view.coverage_of(&self.map.grid)
    }

    /// Feeds one frame; returns the commands to send now (possibly none).
    pub fn handle(&mut self, frame: &SensorFrame) -> Vec<ActuatorCommand> {
        if !frame_is_finite(frame) {
            self.record.stats.rejected_frames += 1;
            return Vec::new();
        }
        self.now.now_s = self.now.now_s.max(frame.stamp_s());
        if self.anchoring(frame) {
            // Where the robot stands is not known yet: nothing goes into the map.
            return Vec::new();
        }
        let phase_before = self.phase();
        let commands = self.handle_valid(frame);
        let phase = self.phase();
        if phase != phase_before {
            let t_s = self.now.now_s;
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
                self.map.localizer.observe_odometry(&odom.pose);
                let pose = self.map.localizer.pose_in_map(&odom.pose);
                self.now.pose = Some(pose);
                self.remember_start(pose);
                self.record_trajectory(odom.stamp_s, pose);
                self.tick()
            }
        }
    }

    fn integrate_scan(&mut self, scan: &LaserScan) {
        if self.map.slam.is_some() {
            self.integrate_scan_with_slam(scan);
            return;
        }
        // Matching is most of a mission's time and odometry drifts by millimetres between
        // matches (`localization/motion_filter.rs`): only the scans the motion filter lets
        // through are matched, against the map as it was before them, and integrated where
        // they fit. The others are not mapped: placed by odometry, the many of them between
        // two matches outweigh the matched ones in the cells' hit points and smear the walls
        // the matcher relies on (pacom, house and office, seeds 1-3: mapping all of them, the
        // ATE was 0.032 m against 0.018 m matching every scan; mapping them out to 1.5 m,
        // 0.019 m against 0.014 m mapping none), while the matched ones, at most 0.3 m apart,
        // keep clearing the free space around the robot. The stale-safety rule still reads
        // every scan: the robot stops for what it has just seen, matched or not.
        let localizer = &mut self.map.localizer;
        let due = localizer.params().mode == LocalizationMode::Odometry
            || self
                .map
                .motion_filter
                .admit(localizer.params(), scan.stamp_s, &scan.pose_in_odom);
        if !due {
            localizer.place_by_odometry(scan);
            self.scan_for_safety(scan);
            return;
        }
        let pose = localizer.localize(scan, &self.map.grid);
        if let Some(failure) = self.map.localizer.take_failure_run_started() {
            self.events.push(EngineEvent::LocalizationFailed {
                t_s: self.now.now_s,
                failure,
            });
        }
        self.place_scan(scan, &pose);
    }

    /// Integrates `scan` at `pose` (in the map) and updates what depends on the latest scan.
    fn place_scan(&mut self, scan: &LaserScan, pose: &Pose2) {
        let footprint = if self.map.scans == 0 {
            self.map
                .grid
                .clear_footprint(pose.position(), self.setup.spec.radius_m)
        } else {
            Ok(())
        };
        // A scan the map cannot grow to hold (past MAX_GRID_CELLS) is a bad frame: counted,
        // and the map stays as it was.
        if footprint
            .and_then(|()| self.map.grid.integrate_scan(scan, pose))
            .is_err()
        {
            self.record.stats.rejected_frames += 1;
            return;
        }
        self.map.grid.tread(pose.position());
        self.map.view.fit(self.map.grid.geometry());
        self.map.scans += 1;
        self.scan_for_safety(scan);
    }

    /// The latest scan's free distance ahead, and a path check against the map at the next
    /// tick: from every scan, matched or not.
    fn scan_for_safety(&mut self, scan: &LaserScan) {
        self.now.clear_ahead_m = clear_ahead_m(scan, self.setup.spec.radius_m + SAFETY_MARGIN_M);
        self.now.path_check_needed = true;
    }

    fn observe_camera(&mut self, camera: &CameraState) {
        self.now.pan_rad = camera.pan_rad;
        if self.map.scans == 0 {
            return;
        }
        let pose = self.map.localizer.pose_in_map(&camera.pose_in_odom);
        if let Some((last, last_pan)) = self.map.last_view_update {
            let moved = last.distance_to(&pose) >= VIEW_UPDATE_MOVE_M
                || drivers::wrap_angle(last.theta - pose.theta).abs() >= VIEW_UPDATE_TURN_RAD
                || (last_pan - camera.pan_rad).abs() >= VIEW_UPDATE_TURN_RAD;
            if !moved {
                return;
            }
        }
        let fan = ViewMap::camera_fan(&self.setup.spec.camera, &pose, camera.pan_rad);
        self.map.view.observe(&self.map.grid, &fan);
        self.map.last_view_update = Some((pose, camera.pan_rad));
    }

    fn record_trajectory(&mut self, t: f64, pose: Pose2) {
        let far = self.record.trajectory.last().is_none_or(|p| {
            (p.x - pose.x).hypot(p.y - pose.y) >= TRAJECTORY_STEP_M
                || drivers::wrap_angle(p.theta - pose.theta).abs() >= TRAJECTORY_TURN_RAD
        });
        if far {
            self.record.trajectory.push(TrajectoryPoint {
                t,
                x: pose.x,
                y: pose.y,
                theta: pose.theta,
            });
        }
    }

    fn tick(&mut self) -> Vec<ActuatorCommand> {
        let Some(pose) = self.now.pose else {
            return Vec::new();
        };
        let state = std::mem::replace(&mut self.state, State::Deciding);
        let (next, commands) = match state {
            State::Starting if self.map.scans == 0 => (State::Starting, Vec::new()),
            State::Starting if self.setup.config.initial_spin => {
                self.spin(pose.theta, 0.0, self.now.now_s, &pose)
            }
            State::Spinning {
                last_theta,
                turned_rad,
                started_s,
            } => {
                let turned = turned_rad + drivers::wrap_angle(pose.theta - last_theta).abs();
                self.spin(pose.theta, turned, started_s, &pose)
            }
            State::Starting | State::Deciding => self.next_goal(&pose),
            State::Navigating(nav) => {
                let (state, mut commands) = self.navigate(nav, &pose);
                match state {
                    State::Navigating(Navigation {
                        purpose: Purpose::Explore(_),
                        ..
                    }) => {
                        commands.extend(self.head_while_exploring(&pose));
                        (state, commands)
                    }
                    State::Navigating(Navigation {
                        purpose: Purpose::Improve(visit),
                        ..
                    }) => match self.settled_on_the_way(visit, &pose) {
                        Some(next) => next,
                        None => {
                            commands.extend(self.gaze_while_driving(visit, &pose));
                            (state, commands)
                        }
                    },
                    _ => (state, commands),
                }
            }
            State::Sweeping(sweep) => self.sweep(sweep, &pose),
            State::Looking(look) => self.look(look, &pose),
            State::Operator => self.operator_wait(&pose),
            State::Finished(o) => (State::Finished(o), Vec::new()),
        };
        self.state = next;
        commands
    }
}

mod baseline;
mod corrections;
mod doubt_gaze;
mod homing;
mod locating;
mod operator_goal;
pub use operator_goal::{GoToError, GoalKind, GoalStatus, OperatorGoal, ReturnLeg};
mod frames;
mod mission_state;
pub use locating::{PoseOnMap, SetPoseError};
pub use mission_state::{GridState, MissionState};
mod parts;
mod records;
mod slam_mapping;
mod sweeping;
mod touring;
mod tuning;
mod visit_tour;
mod zoning;
use frames::frame_is_finite;
pub use frames::MAX_POSE_COORD_M;
pub use parts::Engine;
use parts::{MapState, Now, Record, Scratch, Setup};
pub use records::{
    EngineStats, ExplorationEnd, GoalOutcome, GoalRecord, MissionPhase, Outcome, TrajectoryPoint,
};

mod deciding;
mod events;
pub use corrections::{Correction, CorrectionRecord, MapCorrectionError, MAX_CORRECTIONS};
pub use events::{Decision, EngineEvent, EventQueue, TrackRemoval, MAX_PENDING_EVENTS};
mod gazing;
mod improving;
mod looking;
mod navigation;
pub use improving::{ImprovementCounts, ImprovementVisit, VisitOutcome};
use looking::Look;
use navigation::{clear_ahead_m, SAFETY_MARGIN_M};
#[cfg(test)]
mod corrections_tests;
#[cfg(test)]
mod improvement_tests;
#[cfg(test)]
mod operator_tests;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod zoning_tests;
