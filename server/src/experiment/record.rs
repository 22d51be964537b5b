//! What the experiment's CSV, summary and plots read from a result JSON. Every run's figures
//! are read back from the JSON text written for it, in a run and in `experiment merge` alike,
//! so that merged shards give the same files as one run, to the last digit.

use drivers::Pose2;
use serde::Deserialize;

use crate::runner::{DecisionTimes, MissionOutcome, SeriesSample};

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Record {
    pub world: String,
    pub strategy: String,
    pub planner: String,
    pub seed: u64,
    pub outcome: MissionOutcome,
    pub sim_time_s: f64,
    pub path_length_m: f64,
    pub decisions: u64,
    pub collisions: u64,
    pub laser_coverage: f64,
    pub camera_coverage: f64,
    pub free_area_m2: f64,
    /// Absent from results written before the reachable floor was measured.
    #[serde(default)]
    pub laser_coverage_reachable: f64,
    #[serde(default)]
    pub camera_coverage_reachable: f64,
    #[serde(default)]
    pub reachable_area_m2: f64,
    pub wall_time_s: f64,
    pub decision_ms: DecisionTimes,
    pub series: Vec<SeriesSample>,
    pub goals: Vec<GoalRecord>,
    pub objects: ObjectsRecord,
    pub rooms: RoomsRecord,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dominant {
    Vision,
    Frontier,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct GoalRecord {
    pub pose: Pose2,
    pub dominant: Dominant,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ObjectsRecord {
    #[serde(flatten)]
    pub after: ScoresRecord,
    pub before_improvement: ScoresRecord,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct ScoresRecord {
    pub recall: f64,
    pub precision: f64,
    pub mean_error_m: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
pub struct RoomsRecord {
    pub detected: usize,
    pub truth_count: Option<usize>,
    pub match_fraction: Option<f64>,
}

impl Record {
    /// Reads a result JSON; the error says what is wrong (callers name the file).
    pub fn parse(json: &str) -> Result<Self, String> {
        serde_json::from_str(json).map_err(|e| format!("not a mission result JSON: {e}"))
    }
}
