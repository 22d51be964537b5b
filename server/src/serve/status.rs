//! What `GET /api/mission` and the stream's `mission` message say about the mission.

use serde::Serialize;

use super::speed::Speed;
use crate::engine::Weights;
use crate::mission::SeriesSample;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionState {
    /// No mission started yet.
    Idle,
    Exploring,
    /// Revisiting uncertain objects after exploration.
    Improving,
    Paused,
    /// Exploration and improvement done (or nothing left to gain).
    Complete,
    /// Too many goals in a row could not be reached.
    Stalled,
    /// Stopped by the operator; the map is kept.
    Stopped,
    /// The simulator or the engine failed; the map is kept.
    Failed,
}

impl MissionState {
    /// Whether a mission is under way (exploring, improving or paused).
    pub fn is_active(self) -> bool {
        matches!(self, Self::Exploring | Self::Improving | Self::Paused)
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Figures {
    pub sim_time_s: f64,
    pub path_length_m: f64,
    pub decisions: u64,
    /// Against the simulator's ground truth; `null` when there is none.
    pub laser_coverage: Option<f64>,
    pub camera_coverage: Option<f64>,
    /// The engine's own estimate: seen share of the free area it knows.
    pub camera_coverage_of_known: f64,
    pub objects: usize,
    pub collisions: u64,
}

impl Default for MissionStatus {
    /// Before any mission.
    fn default() -> Self {
        Self {
            state: MissionState::Idle,
            mission_id: 0,
            world: String::new(),
            strategy: String::new(),
            weights: crate::engine::Strategy::Combined.weights(),
            seed: 0,
            speed: Speed::Factor(1.0),
            figures: Figures::default(),
            sample: None,
            error: None,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionStatus {
    pub state: MissionState,
    /// Counts missions started by this server; 0 before the first.
    pub mission_id: u64,
    pub world: String,
    pub strategy: String,
    pub weights: Weights,
    pub seed: u64,
    pub speed: Speed,
    pub figures: Figures,
    /// The latest point of the coverage-against-distance series.
    pub sample: Option<SeriesSample>,
    /// Why the mission failed, when it did.
    pub error: Option<String>,
}
