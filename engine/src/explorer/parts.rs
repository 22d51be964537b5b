//! The parts of [`Engine`]: each `impl` file touches the ones it needs.

use drivers::{Pose2, RobotSpec};
use rand_chacha::ChaCha8Rng;

use super::{
    EngineStats, EventQueue, ExplorationEnd, GoalRecord, ImprovementCounts, ImprovementVisit,
    State, TrajectoryPoint,
};
use crate::config::EngineConfig;
use crate::decision::scoring::Candidate;
use crate::localization::{Localizer, MotionFilter};
use crate::map::cellflags::CellFlags;
use crate::map::grid::OccupancyGrid;
use crate::map::viewmap::ViewMap;
use crate::objects::ObjectMap;
use crate::planning::blacklist::Blacklist;
use crate::planning::costmap::{Costmap, CostmapParams};
use crate::planning::follower::FollowerParams;
use crate::planning::travel::TravelMap;

/// The engine: what it was set up with, what it knows, where the robot is now, what it is
/// doing, and what it has done. Each part is a struct of its own, so that a reader (and the
/// borrow checker) sees which part a step touches.
#[derive(Debug, Clone)]
pub struct Engine {
    pub(super) setup: Setup,
    pub(super) map: MapState,
    pub(super) scratch: Scratch,
    pub(super) now: Now,
    pub(super) state: State,
    pub(super) record: Record,
    pub(super) events: EventQueue,
    /// The operator's goal, home, and the return at the end (`operator_goal.rs`, `homing.rs`).
    pub(super) operator: super::operator_goal::OperatorState,
    /// The operator's corrections of the map (`corrections.rs`).
    pub(super) corrections: super::corrections::Corrections,
}

/// Fixed for the mission (the weights aside, which an operator may retune).
#[derive(Debug, Clone)]
pub(super) struct Setup {
    pub(super) config: EngineConfig,
    pub(super) spec: RobotSpec,
    pub(super) costmap_params: CostmapParams,
    pub(super) follower_params: FollowerParams,
    /// What the robot allows the operator's parameters (`parameters.rs`): the spec as built.
    pub(super) limits: crate::parameters::ParameterLimits,
}

/// What the engine knows of the building: the semantic map and the localisation in it.
#[derive(Debug, Clone)]
pub(super) struct MapState {
    pub(super) grid: OccupancyGrid,
    pub(super) view: ViewMap,
    pub(super) blacklist: Blacklist,
    /// Gaps a path closed in front of the robot (planning/keepout.rs), under the tour.
    pub(super) keepouts: Vec<crate::planning::keepout::Keepout>,
    /// The operator's zones (map/zones.rs), their version (bumped at every change) and their
    /// cells on the grid as of the latest decision.
    pub(super) zones: Vec<crate::map::zones::Zone>,
    pub(super) zones_version: u64,
    /// Set by a change of zones, taken by the next navigation step.
    pub(super) zones_changed: bool,
    pub(super) zone_cells: crate::map::zones::ZoneCells,
    /// Trodden cells forgotten where the laser stop held the robot, to give back if it
    /// would end shut in without them.
    pub(super) forgotten_trodden: Vec<nalgebra::Point2<f64>>,
    pub(super) objects: ObjectMap,
    /// Odometry's correction: every pose in the engine is `pose_in_map`, never a raw
    /// odometry pose.
    pub(super) localizer: Localizer,
    /// Which scans `localizer` matches; the others it places by odometry.
    pub(super) motion_filter: MotionFilter,
    pub(super) scans: u64,
    pub(super) last_view_update: Option<(Pose2, f64)>,
    /// The global tour through the remaining regions, kept between decisions.
    pub(super) tour: crate::decision::tour::Tour,
    /// Looks at frontier cells from reached goals, for the tour's dormant frontiers.
    pub(super) frontier_looks: crate::decision::dormant::FrontierLooks,
    /// The SLAM and the map's rebuilds, under `localization.mode = slam`.
    pub(super) slam: Option<super::slam_mapping::SlamMapping>,
}

/// Rebuilt at every decision and replan; kept between them for their buffers (and the
/// random stream, which must flow from the one seed).
#[derive(Debug, Clone)]
pub(super) struct Scratch {
    /// What each cell is for the decision.
    pub(super) cells: CellFlags,
    pub(super) costmap: Costmap,
    pub(super) travel: TravelMap,
    pub(super) rng: ChaCha8Rng,
    /// Candidates of the latest decision, scored.
    pub(super) last_candidates: Vec<Candidate>,
    /// The frontier regions of the latest decision, as it used them.
    pub(super) decision_frontiers: Vec<crate::map::components::Component>,
    /// The tour's region centroids in order, as the latest decision left them (metres, map).
    pub(super) last_tour: Vec<[f64; 2]>,
    /// The global tour's coarse travel and distances between regions.
    pub(super) global: super::touring::GlobalScratch,
}

/// The robot as of the latest frame.
#[derive(Debug, Clone)]
pub(super) struct Now {
    pub(super) pose: Option<Pose2>,
    pub(super) now_s: f64,
    pub(super) pan_rad: f64,
    /// Free distance in front of the footprint along the robot's heading, from the latest scan.
    pub(super) clear_ahead_m: f64,
    pub(super) path_check_needed: bool,
    /// The pan the head scans towards while the robot drives (`SweepPolicy::WhereGaining`),
    /// and since when.
    pub(super) scan_target_rad: f64,
    pub(super) scan_started_s: f64,
    /// The pan last sent to hold the head on an object while driving, and when
    /// (`gazing.rs`); NaN when none.
    pub(super) gaze_pan_rad: f64,
    pub(super) gaze_sent_s: f64,
    /// The sighting in doubt the head rests on while exploring (`doubt_gaze.rs`).
    pub(super) doubt_gaze: super::doubt_gaze::DoubtGaze,
    /// What is still to learn of where the robot stands in the map, at the start of a
    /// continued mission or of one on a known map (`locating.rs`): the frame that answers
    /// sets `map_from_odom`.
    pub(super) anchor: Option<super::locating::Anchor>,
    /// A continued mission saved while driving home at its end: the return starts again.
    pub(super) resume_finish: Option<super::Outcome>,
}

/// What the mission has done so far: its goals, visits, trajectory and counts.
#[derive(Debug, Clone)]
pub(super) struct Record {
    pub(super) goals: Vec<GoalRecord>,
    pub(super) stats: EngineStats,
    pub(super) consecutive_failures: usize,
    /// When and how exploration ended, once it has.
    pub(super) exploration_end: Option<ExplorationEnd>,
    pub(super) visits: Vec<ImprovementVisit>,
    pub(super) improvement_counts: ImprovementCounts,
    /// The object tracks as exploration ended, before the improvement phase touched them.
    pub(super) tracks_at_exploration_end: Vec<crate::objects::Track>,
    pub(super) trajectory: Vec<TrajectoryPoint>,
    /// How often each object was looked at from other objects' stops (`looking.rs`).
    pub(super) passing_looks: std::collections::BTreeMap<crate::objects::TrackId, u32>,
}
