//! The exploration engine (paper, sections 3-4), sans-IO: it takes timestamped sensor frames
//! and returns actuator commands. It never sleeps, spawns, reads files or sockets, and never
//! looks at a clock: time is the frames' stamps. Tokio, axum and wgpu never appear here.
//!
//! Data flow per frame (see `explorer`): laser scans go into the occupancy [`grid`], camera
//! states into the [`viewmap`]; at each odometry frame the mission state machine either
//! decides (costmap, travel distances, frontiers, unseen areas, sampling, scoring), follows
//! its path, or sweeps the camera.

pub mod blacklist;
pub mod bucket_queue;
pub mod cellflags;
pub mod components;
pub mod config;
pub mod costmap;
pub mod distance;
pub mod explorer;
pub mod follower;
pub mod frontier;
pub mod gain;
pub mod geometry;
pub mod grid;
pub mod improve;
pub mod integral;
pub mod localization;
pub mod objects;
pub mod path;
pub mod raycast;
pub mod rooms;
pub mod sampling;
pub mod scoring;
pub mod seed;
#[cfg(any(test, feature = "test-support"))]
pub mod testgrid;
pub mod travel;
pub mod viewmap;
pub mod visibility;

pub use config::{EngineConfig, GoalSelection, Strategy, SweepPolicy, Weights};
pub use explorer::{
    Engine, EngineError, EngineStats, ExplorationEnd, GoalOutcome, GoalRecord, ImprovementVisit,
    MissionPhase, Outcome, TrajectoryPoint, VisitOutcome,
};
pub use grid::{Occupancy, OccupancyGrid};
pub use scoring::{Candidate, CandidateSource, Dominant};
pub use viewmap::ViewMap;
