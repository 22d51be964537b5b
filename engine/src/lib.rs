//! The exploration engine (paper, sections 3-4), sans-IO: it takes timestamped sensor frames
//! and returns actuator commands and events. It never sleeps, spawns, reads files or sockets,
//! and never looks at a clock: time is the frames' stamps. The crate does not depend on tokio,
//! axum, wgpu, OpenCV or serde_json, so the compiler keeps it that way.
//!
//! Its parts:
//! - [`explorer`]: [`Engine`], the mission state machine (decide, go, sweep, improve).
//! - [`map`]: the layers (occupancy grid, view-map, per-cell flags) and the kernels over them.
//! - [`planning`]: costmap, travel distances, the distances between the tour's regions, paths,
//!   the path follower, the blacklist.
//! - [`decision`]: frontiers, candidate sampling, gains and scoring, improvement viewpoints;
//!   the global layer above them: the remaining work as regions and the tour through them.
//! - [`objects`]: the Kalman-filtered object tracks; [`rooms`]: rooms and doors from the grid;
//!   [`localization`]: scan matching against the map.
//! - [`config`]: every tunable; [`parameters`]: those an operator tunes mid-mission; [`seed`]: one mission seed split into streams.
//!
//! Data flow per frame (see [`explorer`]): laser scans go into the occupancy grid (after
//! localisation corrects odometry), camera states into the view-map; at each odometry frame
//! the state machine either decides, follows its path, or sweeps the camera.

pub mod config;
pub mod decision;
pub mod explorer;
pub mod localization;
pub mod map;
pub mod objects;
pub mod parameters;
pub mod planning;
pub mod rooms;
pub mod seed;
pub mod slam;
#[cfg(any(test, feature = "test-support"))]
pub mod testgrid;

pub use config::{EngineConfig, GoalSelection, Planner, Strategy, SweepPolicy, Weights};
pub use decision::scoring::{Candidate, CandidateSource, Dominant};
pub use explorer::{
    Correction, CorrectionRecord, Decision, Engine, EngineError, EngineEvent, EngineStats,
    ExplorationEnd, GoToError, GoalKind, GoalOutcome, GoalRecord, GoalStatus, GridState,
    ImprovementCounts, ImprovementVisit, MapCorrectionError, MissionPhase, MissionState,
    OperatorGoal, Outcome, PoseOnMap, ReturnLeg, SetPoseError, TrackRemoval, TrajectoryPoint,
    VisitOutcome,
};
pub use map::grid::{Occupancy, OccupancyGrid};
pub use map::viewmap::ViewMap;
