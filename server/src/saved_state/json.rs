//! `state.json`, the saved state's description (docs/saved-state.md): the format and its
//! version, the mission it belongs to, the grid's geometry (its layers are the images beside
//! it), the objects, zones, home, the robot's pose, the clock and the counts. Its own types,
//! so that the file's names are chosen here and not by the engine's structs.

use drivers::{Pose2, SimConfig};
use engine::objects::{MissesByBin, ObjectStats};
use engine::rooms::{Door, Room};
use engine::{EngineConfig, EngineStats, ExplorationEnd, ImprovementCounts, Outcome};
use serde::{Deserialize, Serialize};

/// `state.json`'s `format`: what the file is.
pub const FORMAT: &str = "mission-control saved state";
/// `state.json`'s `version`; a reader refuses any other.
pub const VERSION: u32 = 1;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StateFile {
    pub format: String,
    pub version: u32,
    /// Why it was saved: `periodic`, `paused`, `stopped`, `end` (a `run`'s end), `shutdown`.
    pub reason: String,
    /// Wall clock when saved, Unix seconds (informative).
    pub saved_unix_s: u64,
    pub mission: MissionJson,
    pub grid: GridJson,
    pub robot: RobotJson,
    pub home: HomeJson,
    pub objects: ObjectsJson,
    pub zones: Vec<engine::map::zones::Zone>,
    pub progress: ProgressJson,
    /// The robot's path as `[t_s, x_m, y_m, theta_rad]`, in the map.
    pub trajectory: Vec<[f64; 4]>,
    /// The rooms and doors of the saved map (informative: a continued mission segments its
    /// map again).
    #[serde(default)]
    pub rooms: Vec<Room>,
    #[serde(default)]
    pub doors: Vec<Door>,
    /// Figures of the saved map, for a listing that does not open the images.
    #[serde(default)]
    pub summary: SummaryJson,
    /// The operator's corrections of the map and parameters (docs/operator.md); absent in
    /// files written before they were saved.
    #[serde(default)]
    pub operator: OperatorJson,
}

/// What the operator changed that a continued mission keeps.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OperatorJson {
    /// Room names, merges and splits, in order (each a map point or line, metres).
    #[serde(default)]
    pub room_corrections: Vec<engine::rooms::RoomCorrection>,
    /// Where deleted objects' labels may not start a track again yet.
    #[serde(default)]
    pub suppressions: Vec<engine::objects::corrections::Suppression>,
    /// The parameters in force (`null`: the configuration's).
    #[serde(default)]
    pub parameters: Option<engine::parameters::Parameters>,
}

#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SummaryJson {
    /// Seen cells over free cells of the saved map.
    pub camera_coverage_of_known: f64,
    pub objects: usize,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionJson {
    /// The world as given (`pacom`, a world file's path), or the robot file's name.
    pub world: String,
    pub strategy: String,
    /// The mission seed every generator derives from.
    pub seed: u64,
    /// Whether the mission was finished when saved (nothing left to continue).
    pub finished: bool,
    pub engine_config: EngineConfig,
    /// The simulator's configuration; `null` for a real robot.
    pub sim_config: Option<SimConfig>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridJson {
    pub width: usize,
    pub height: usize,
    pub resolution_m: f64,
    /// World cell index of the bottom-left cell: its corner is at `origin_cells * resolution_m`.
    pub origin_cells: [i64; 2],
    pub log_odds_min: f32,
    pub log_odds_max: f32,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotJson {
    /// The engine's estimate, in the map; `null` before the first frame.
    pub pose_in_map: Option<Pose2>,
    /// The simulated robot's true pose (the simulator starts there again); `null` for a real
    /// robot. Never given to the engine.
    pub true_pose: Option<Pose2>,
    /// Simulator steps so far (the clock), the distance driven and the collisions.
    pub sim_steps: u64,
    pub distance_m: f64,
    pub collisions: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HomeJson {
    pub start: Option<Pose2>,
    pub dock: Option<Pose2>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectsJson {
    pub next_id: u64,
    pub tracks: Vec<TrackJson>,
    pub tracks_at_exploration_end: Vec<TrackJson>,
    pub stats: ObjectStats,
}

/// One object track: its Kalman filter (mean and covariance, metres, map frame), the map
/// frame's own uncertainty at it, and the evidence for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackJson {
    pub id: u64,
    pub label: String,
    pub mean: [f64; 2],
    pub covariance: [[f64; 2]; 2],
    pub frame_covariance: [[f64; 2]; 2],
    pub hits: u32,
    /// Misses by camera rate bin (4) and distance bin (3): engine `objects/detection_rate.rs`.
    pub misses_by_bin: [[u32; 3]; 4],
    pub first_seen_s: f64,
    pub last_seen_s: f64,
    pub best_confidence: f64,
    pub visits: u32,
    /// Confirmed by the operator (docs/operator.md, "Correcting the map"): never disproved.
    #[serde(default)]
    pub confirmed: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProgressJson {
    /// Mission time when saved.
    pub now_s: f64,
    pub stats: EngineStats,
    pub exploration_end: Option<ExplorationEnd>,
    pub improvement_counts: ImprovementCounts,
    pub work_outcome: Option<Outcome>,
    pub outcome: Option<Outcome>,
}

impl TrackJson {
    pub fn from_track(t: &engine::objects::Track) -> Self {
        let m = |c: &nalgebra::Matrix2<f64>| [[c[(0, 0)], c[(0, 1)]], [c[(1, 0)], c[(1, 1)]]];
        Self {
            id: t.id,
            label: t.label.clone(),
            mean: [t.filter.mean.x, t.filter.mean.y],
            covariance: m(&t.filter.covariance),
            frame_covariance: m(&t.frame_covariance),
            hits: t.hits,
            misses_by_bin: t.misses_by_bin.counts(),
            first_seen_s: t.first_seen_s,
            last_seen_s: t.last_seen_s,
            best_confidence: t.best_confidence,
            visits: t.visits,
            confirmed: t.confirmed,
        }
    }

    /// The track (the engine checks its values when it takes it); no image crop.
    pub fn to_track(&self) -> engine::objects::Track {
        let m = |c: &[[f64; 2]; 2]| nalgebra::Matrix2::new(c[0][0], c[0][1], c[1][0], c[1][1]);
        engine::objects::Track {
            id: self.id,
            label: self.label.clone(),
            filter: engine::objects::kalman::PositionFilter {
                mean: nalgebra::Point2::new(self.mean[0], self.mean[1]),
                covariance: m(&self.covariance),
            },
            frame_covariance: m(&self.frame_covariance),
            hits: self.hits,
            misses_by_bin: MissesByBin::from_counts(self.misses_by_bin),
            first_seen_s: self.first_seen_s,
            last_seen_s: self.last_seen_s,
            best_confidence: self.best_confidence,
            image: None,
            visits: self.visits,
            confirmed: self.confirmed,
        }
    }
}
