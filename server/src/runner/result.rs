//! The result JSON of a headless mission. Field names are part of the product's interface
//! (documented in docs/result-json.md); timing fields are the only ones that vary between
//! two runs with the same seed and arguments.

use drivers::Pose2;
use serde::{Deserialize, Serialize};

use super::objects_score::ObjectScores;
use engine::objects::ObjectStats;
use engine::{
    CandidateSource, Dominant, EngineStats, GoalOutcome, Outcome, Planner, SweepPolicy, Weights,
};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionOutcome {
    Complete,
    Exhausted,
    Stalled,
    Timeout,
}

impl MissionOutcome {
    pub fn name(self) -> &'static str {
        match self {
            Self::Complete => "complete",
            Self::Exhausted => "exhausted",
            Self::Stalled => "stalled",
            Self::Timeout => "timeout",
        }
    }

    /// In words, for the mission report.
    pub fn label(self) -> &'static str {
        match self {
            Self::Complete => "Complete",
            Self::Exhausted => "Ended: nothing left to explore",
            Self::Stalled => "Stalled: goals could not be reached",
            Self::Timeout => "Timed out",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DecisionTimes {
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl DecisionTimes {
    pub fn from_ms(mut samples: Vec<f64>) -> Self {
        if samples.is_empty() {
            return Self {
                median: 0.0,
                p95: 0.0,
                max: 0.0,
            };
        }
        samples.sort_by(f64::total_cmp);
        let at = |q: f64| samples[((samples.len() - 1) as f64 * q).round() as usize];
        Self {
            median: at(0.5),
            p95: at(0.95),
            max: at(1.0),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SeriesSample {
    pub t: f64,
    pub distance_m: f64,
    pub laser_coverage: f64,
    pub camera_coverage: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalSummary {
    pub t: f64,
    pub pose: Pose2,
    pub s_obj: f64,
    pub s_map: f64,
    pub s_dist: f64,
    pub score: f64,
    pub obj_cells: usize,
    pub map_cells: usize,
    pub travel_m: f64,
    pub dominant: Dominant,
    pub source: CandidateSource,
    pub outcome: GoalOutcome,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionResult {
    pub world: String,
    pub strategy: String,
    /// How the sampling strategies chose their goals: `paper` or `tour` (baselines record the
    /// config's planner, which they do not use).
    pub planner: Planner,
    pub lambdas: Weights,
    /// When the camera was swept at reached goals.
    pub sweep: SweepPolicy,
    pub seed: u64,
    pub outcome: MissionOutcome,
    pub sim_time_s: f64,
    pub path_length_m: f64,
    pub decisions: u64,
    pub collisions: u64,
    pub laser_coverage: f64,
    pub camera_coverage: f64,
    /// The engine's own estimate: camera-seen share of the free area it knows.
    pub camera_coverage_of_known: f64,
    pub free_area_m2: f64,
    /// The same coverages of the floor the robot can reach (`runner::reachable`): its
    /// footprint can cover it, driving from the start; and that floor's area.
    pub laser_coverage_reachable: f64,
    pub camera_coverage_reachable: f64,
    pub reachable_area_m2: f64,
    pub wall_time_s: f64,
    pub decision_ms: DecisionTimes,
    pub engine: EngineStats,
    pub series: Vec<SeriesSample>,
    pub goals: Vec<GoalSummary>,
    pub objects: ObjectsReport,
    pub improvement: ImprovementSummary,
    pub rooms: super::rooms_score::RoomScores,
    /// Scan matching against ground truth: trajectory error, map accuracy, failed matches.
    pub localization: super::localization_score::LocalizationReport,
    /// The operator's zones (runner/zones.rs); absent without any, so results of missions
    /// without zones are what they were.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zones: Option<super::zones::ZonesReport>,
    /// The drive home after the mission's work (`EngineConfig::return_home`); every figure
    /// above is the mission's as its work ended. `null` with `--no-return-home` and after a
    /// timeout (the work did not end).
    pub return_home: Option<super::return_leg::ReturnHomeReport>,
}

/// The objects of the final map against the ground truth, and the same before the
/// improvement phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectsReport {
    #[serde(flatten)]
    pub after: ObjectScores,
    pub before_improvement: ObjectScores,
    pub stats: ObjectStats,
}

/// What the uncertainty-reduction phase did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImprovementSummary {
    /// Simulated time at which exploration ended (`null` if it never did).
    pub started_at_s: Option<f64>,
    pub exploration_outcome: Option<Outcome>,
    pub path_length_m: f64,
    pub sim_time_s: f64,
    pub visits: usize,
    pub confirmed: usize,
    pub removed: usize,
    pub not_visible: usize,
    /// Looked at, expected in the images, neither seen nor disproved.
    pub undecided: usize,
    pub unreachable: usize,
    /// Removed without a look of their own: the images had already disproved them.
    pub pruned: u32,
    /// Removed at the end: still fewer detections than `improvement.min_hits`.
    pub unconfirmed_dropped: u32,
}

impl MissionResult {
    /// The one-line summary printed by `mission-control run`.
    pub fn summary_line(&self) -> String {
        let speedup = if self.wall_time_s > 0.0 {
            self.sim_time_s / self.wall_time_s
        } else {
            0.0
        };
        format!(
            "{} {} seed {}: {} after {:.1} s simulated ({:.2} s wall, {:.0}x real time), path {:.1} m, \
             {} decisions, laser coverage {:.1} %, camera coverage {:.1} %, {} collisions, median decision {:.2} ms",
            self.world,
            self.strategy,
            self.seed,
            self.outcome.name(),
            self.sim_time_s,
            self.wall_time_s,
            speedup,
            self.path_length_m,
            self.decisions,
            100.0 * self.laser_coverage,
            100.0 * self.camera_coverage,
            self.collisions,
            self.decision_ms.median,
        ) + &format!(
            ", objects {}/{} found, {} false (recall {:.2}, precision {:.2}, mean error {}), rooms {}{}, \
             ATE {:.3} m RMS ({}; odometry {:.3} m), map accuracy {:.2}/{:.2}",
            self.objects.after.true_positives,
            self.objects.after.truth_count,
            self.objects.after.false_positives,
            self.objects.after.recall,
            self.objects.after.precision,
            self.objects
                .after
                .mean_error_m
                .map_or("-".to_string(), |e| format!("{:.3} m", e)),
            self.rooms.detected,
            self.rooms
                .truth_count
                .map_or(String::new(), |n| format!(" of {n}")),
            self.localization.ate.rms_m,
            self.localization.mode.name(),
            self.localization.odometry_ate.rms_m,
            self.localization.map_accuracy.occupied_near_true_wall,
            self.localization.map_accuracy.true_walls_matched,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decision_time_quantiles() {
        let t = DecisionTimes::from_ms((1..=100).map(f64::from).collect());
        assert_eq!(t.max, 100.0);
        assert!((t.median - 50.0).abs() <= 1.0);
        assert!((t.p95 - 95.0).abs() <= 1.0);
        assert_eq!(DecisionTimes::from_ms(vec![]).max, 0.0);
    }
}
