//! What the engine reports about a mission: how it ended, its phase, its goals and counts.

use serde::{Deserialize, Serialize};

use crate::config::Weights;
use crate::decision::scoring::{Candidate, Dominant};

/// How an exploration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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
    /// Exploration waits: the robot drives to the operator's goal or stands there.
    OperatorGoal,
    /// The mission's work is done; the robot drives home before it is finished.
    ReturningHome,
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
    /// The operator sent the robot elsewhere on the way.
    Interrupted,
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

#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct EngineStats {
    pub decisions: u64,
    pub goals_reached: u64,
    pub goals_abandoned: u64,
    pub replans: u64,
    pub safety_stops: u64,
    /// Times a safety stop held the robot where it had passed before, and the trodden marks
    /// ahead of it were forgotten (map/trodden.rs).
    pub trodden_forgotten: u64,
    /// Times the forgotten trodden marks were given back, because without them the robot was
    /// shut in (explorer/navigation.rs).
    pub trodden_restored: u64,
    /// Tour decisions made again on the whole exact travel map: the goal chosen on the
    /// coarse travel costs had no exact path, or nothing was chosen (explorer/touring.rs).
    pub coarse_misses: u64,
    pub sweeps: u64,
    /// Frames with non-finite values or poses beyond `MAX_POSE_COORD_M`, and scans the map
    /// cannot grow to hold (`geometry::MAX_GRID_CELLS`): ignored.
    pub rejected_frames: u64,
}

/// The end of the exploration phase.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExplorationEnd {
    pub outcome: Outcome,
    pub t_s: f64,
}

/// A pose of the robot's trajectory (its own estimate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}
