//! A mission's saved state on disk ("Continue tomorrow", docs/saved-state.md): one directory
//! with the occupancy grid for map_server (`map.pgm`, `map.yaml`), the grid's own layers and
//! the view-map as images (`layers.rs`), and `state.json` (`json.rs`). [`save`] writes it
//! atomically (`atomic.rs`); [`load`] reads it back, checking every file and field, and
//! names the file and field of whatever is wrong.

pub mod atomic;
pub mod error;
pub mod json;
pub mod layers;
pub mod listing;
pub mod netpbm;
pub mod spec;
pub mod writer;

use std::path::Path;

use drivers::{Pose2, SimConfig, SimResume};
use engine::map::geometry::{GridGeometry, MAX_GRID_CELLS};
use engine::{EngineConfig, MissionState, TrajectoryPoint};

pub use error::SavedStateError;
use json::{
    GridJson, HomeJson, MissionJson, ObjectsJson, ProgressJson, RobotJson, StateFile, TrackJson,
};

/// The files of a saved state.
pub const STATE_JSON: &str = "state.json";
pub const MAP_PGM: &str = "map.pgm";
pub const MAP_YAML: &str = "map.yaml";
pub const VIEW_PGM: &str = "view.pgm";
pub const TRODDEN_PGM: &str = "trodden.pgm";
pub const LOG_ODDS_PGM: &str = "log_odds.pgm";
pub const HITS_PPM: &str = "hits.ppm";

/// `state.json` is read only up to this size (a mission's trajectory is most of it: about
/// 60 bytes a point, a point every 0.1 m).
const MAX_STATE_JSON_BYTES: u64 = 256 << 20;
/// At most this many tracks and trajectory points are taken from a file.
const MAX_TRACKS: usize = 100_000;
const MAX_TRAJECTORY_POINTS: usize = 4_000_000;

/// A saved mission: what the engine knows, and what the mission around it needs to go on.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedMission {
    pub state: MissionState,
    /// The world as given (a built-in name or a world file's path), or the robot's name.
    pub world: String,
    pub strategy: String,
    pub seed: u64,
    pub engine_config: EngineConfig,
    /// The simulator's configuration and where its robot truly was; `None` for a real robot.
    pub sim: Option<(SimConfig, SimResume)>,
    /// Why it was saved (`json::StateFile::reason`).
    pub reason: String,
}

impl SavedMission {
    pub fn finished(&self) -> bool {
        self.state.outcome.is_some()
    }
}

/// Writes `saved` into the directory `dir`, replacing what was there only once the whole
/// new state is on disk (`atomic.rs`); the rooms go into `state.json` for other tools.
pub fn save(
    dir: &Path,
    saved: &SavedMission,
    rooms: Option<&engine::rooms::RoomMap>,
) -> Result<(), SavedStateError> {
    let files = encode(saved, rooms);
    atomic::write_dir(dir, &files)
}

/// The files of a saved state, by name.
pub fn encode(
    saved: &SavedMission,
    rooms: Option<&engine::rooms::RoomMap>,
) -> Vec<(&'static str, Vec<u8>)> {
    let s = &saved.state;
    let g = s.grid.geometry;
    let occ = saved.engine_config.occupancy;
    let file = StateFile {
        format: json::FORMAT.into(),
        version: json::VERSION,
        reason: saved.reason.clone(),
        saved_unix_s: std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs()),
        mission: MissionJson {
            world: saved.world.clone(),
            strategy: saved.strategy.clone(),
            seed: saved.seed,
            finished: saved.finished(),
            engine_config: saved.engine_config.clone(),
            sim_config: saved.sim.as_ref().map(|(c, _)| c.clone()),
        },
        grid: GridJson {
            width: g.width,
            height: g.height,
            resolution_m: g.resolution_m,
            origin_cells: g.origin,
            log_odds_min: occ.log_odds_min,
            log_odds_max: occ.log_odds_max,
        },
        robot: RobotJson {
            pose_in_map: s.pose_in_map,
            true_pose: saved.sim.as_ref().map(|(_, r)| r.pose),
            sim_steps: saved.sim.as_ref().map_or(0, |(_, r)| r.steps),
            distance_m: saved.sim.as_ref().map_or(0.0, |(_, r)| r.distance_m),
            collisions: saved.sim.as_ref().map_or(0, |(_, r)| r.collisions),
        },
        home: HomeJson {
            start: s.start,
            dock: s.dock,
        },
        objects: ObjectsJson {
            next_id: s.next_track_id,
            tracks: s.tracks.iter().map(TrackJson::from_track).collect(),
            tracks_at_exploration_end: s
                .tracks_at_exploration_end
                .iter()
                .map(TrackJson::from_track)
                .collect(),
            stats: s.object_stats,
        },
        zones: s.zones.clone(),
        operator: json::OperatorJson {
            room_corrections: s.room_corrections.clone(),
            suppressions: s.suppressions.clone(),
            parameters: s.parameters,
        },
        progress: ProgressJson {
            now_s: s.now_s,
            stats: s.stats,
            exploration_end: s.exploration_end,
            improvement_counts: s.improvement_counts,
            work_outcome: s.work_outcome,
            outcome: s.outcome,
        },
        trajectory: s
            .trajectory
            .iter()
            .map(|p| [p.t, p.x, p.y, p.theta])
            .collect(),
        rooms: rooms.map(|r| r.rooms.clone()).unwrap_or_default(),
        doors: rooms.map(|r| r.doors.clone()).unwrap_or_default(),
        summary: json::SummaryJson {
            camera_coverage_of_known: known_coverage(saved),
            objects: s.tracks.len(),
        },
    };
    // Serialising plain data with string keys cannot fail; an empty file would be refused
    // by `load`, naming it.
    let json = serde_json::to_vec_pretty(&file).unwrap_or_default();
    let states = StatesOf(&s.grid, &saved.engine_config);
    vec![
        (MAP_PGM, crate::export::map_server::pgm(&states)),
        (
            MAP_YAML,
            crate::export::map_server::yaml(&g, MAP_PGM).into_bytes(),
        ),
        (
            VIEW_PGM,
            layers::bools_pgm(&g, &s.seen, "camera-seen cells: 255 seen"),
        ),
        (
            TRODDEN_PGM,
            layers::bools_pgm(&g, &s.grid.trodden, "trodden cells: 255 crossed"),
        ),
        (
            LOG_ODDS_PGM,
            layers::log_odds_pgm(
                &g,
                &s.grid.log_odds,
                occ.log_odds_min,
                occ.log_odds_max,
                (occ.occupied_threshold, occ.free_threshold),
            ),
        ),
        (HITS_PPM, layers::hits_ppm(&g, &s.grid.hit_sums)),
        (STATE_JSON, json),
    ]
}

/// Seen cells over free cells of the saved map.
fn known_coverage(saved: &SavedMission) -> f64 {
    let free_below = saved.engine_config.occupancy.free_threshold;
    let s = &saved.state;
    let free = s.grid.log_odds.iter().filter(|&&l| l < free_below).count();
    let seen = s.seen.iter().filter(|&&v| v).count();
    if free > 0 {
        seen as f64 / free as f64
    } else {
        0.0
    }
}

/// `state.json` of the saved state in `dir`, read and checked for format and version only
/// (listings; [`load`] checks the rest).
pub fn read_description(dir: &Path) -> Result<StateFile, SavedStateError> {
    let json_path = atomic::readable_dir(dir).join(STATE_JSON);
    let text = drivers::input::read_text_bounded(&json_path, MAX_STATE_JSON_BYTES)
        .map_err(|e| SavedStateError::file(&json_path, e))?;
    let file: StateFile = serde_json::from_str(&text).map_err(|e| {
        SavedStateError::field(
            &json_path,
            format!("line {} column {}", e.line(), e.column()),
            e.to_string(),
        )
    })?;
    let field = |f: &str, why: String| SavedStateError::field(&json_path, f, why);
    if file.format != json::FORMAT {
        return Err(field(
            "format",
            format!("{:?}, expected {:?}", file.format, json::FORMAT),
        ));
    }
    if file.version != json::VERSION {
        return Err(field(
            "version",
            format!(
                "{}: this build reads version {} only",
                file.version,
                json::VERSION
            ),
        ));
    }
    Ok(file)
}

/// The saved grid's cell states, for map_server's PGM.
struct StatesOf<'a>(&'a engine::GridState, &'a EngineConfig);

impl engine::map::visibility::CellStates for StatesOf<'_> {
    fn geometry(&self) -> &GridGeometry {
        &self.0.geometry
    }

    fn state_at(&self, index: usize) -> engine::Occupancy {
        let o = &self.1.occupancy;
        let l = self.0.log_odds[index];
        if l > o.occupied_threshold {
            engine::Occupancy::Occupied
        } else if l < o.free_threshold {
            engine::Occupancy::Free
        } else {
            engine::Occupancy::Unknown
        }
    }
}

/// Reads the saved state in `dir` (or, when a save was cut off between its two renames,
/// in `dir.old`: `atomic.rs`). Every file is read with a size cap and every field checked;
/// the engine checks the rest when it takes the state (`Engine::resume`).
pub fn load(dir: &Path) -> Result<SavedMission, SavedStateError> {
    let file = read_description(dir)?;
    let dir = atomic::readable_dir(dir);
    let json_path = dir.join(STATE_JSON);
    let field = |f: &str, why: String| SavedStateError::field(&json_path, f, why);
    let g = geometry(&file.grid).map_err(|why| field("grid", why))?;
    let occ = file.mission.engine_config.occupancy;
    if (file.grid.log_odds_min, file.grid.log_odds_max) != (occ.log_odds_min, occ.log_odds_max) {
        return Err(field(
            "grid.log_odds_min/max",
            "differ from mission.engine_config.occupancy's".into(),
        ));
    }
    if file.objects.tracks.len() > MAX_TRACKS
        || file.objects.tracks_at_exploration_end.len() > MAX_TRACKS
    {
        return Err(field(
            "objects.tracks",
            format!("more than {MAX_TRACKS} tracks"),
        ));
    }
    if file.trajectory.len() > MAX_TRAJECTORY_POINTS {
        return Err(field(
            "trajectory",
            format!("more than {MAX_TRAJECTORY_POINTS} points"),
        ));
    }
    if let Some(i) = file
        .trajectory
        .iter()
        .position(|p| p.iter().any(|v| !v.is_finite()))
    {
        return Err(field(&format!("trajectory[{i}]"), "not finite".into()));
    }
    let poses = [
        ("robot.pose_in_map", file.robot.pose_in_map),
        ("robot.true_pose", file.robot.true_pose),
        ("home.start", file.home.start),
        ("home.dock", file.home.dock),
    ];
    for (name, pose) in poses {
        if pose.is_some_and(|p| !p.is_finite()) {
            return Err(field(name, "not finite".into()));
        }
    }
    if !(file.progress.now_s.is_finite() && file.progress.now_s >= 0.0) {
        return Err(field(
            "progress.now_s",
            format!("{}: not a finite time", file.progress.now_s),
        ));
    }
    if !(file.robot.distance_m.is_finite() && file.robot.distance_m >= 0.0) {
        return Err(field(
            "robot.distance_m",
            format!("{}: not a finite distance", file.robot.distance_m),
        ));
    }
    let max_pixels = g.len();
    let image = |name: &str| -> Result<netpbm::Image, SavedStateError> {
        let path = dir.join(name);
        // Two bytes a sample, three samples a pixel at most, and a header.
        let cap = (max_pixels as u64) * 6 + 4096;
        let bytes = drivers::input::read_bounded(&path, cap)
            .map_err(|e| SavedStateError::file(&path, e))?;
        netpbm::decode(&bytes, max_pixels).map_err(|e| SavedStateError::file(&path, e))
    };
    let named = |name: &str| {
        let path = dir.join(name);
        move |e: String| SavedStateError::file(&path, e)
    };
    let seen = layers::bools_from(&image(VIEW_PGM)?, &g).map_err(named(VIEW_PGM))?;
    let trodden = layers::bools_from(&image(TRODDEN_PGM)?, &g).map_err(named(TRODDEN_PGM))?;
    let log_odds = layers::log_odds_from(
        &image(LOG_ODDS_PGM)?,
        &g,
        occ.log_odds_min,
        occ.log_odds_max,
    )
    .map_err(named(LOG_ODDS_PGM))?;
    let hit_sums = layers::hits_from(&image(HITS_PPM)?, &g).map_err(named(HITS_PPM))?;
    let sim = match (&file.mission.sim_config, file.robot.true_pose) {
        (Some(config), Some(pose)) => Some((
            config.clone(),
            SimResume {
                pose,
                steps: file.robot.sim_steps,
                distance_m: file.robot.distance_m,
                collisions: file.robot.collisions,
            },
        )),
        (None, None) => None,
        _ => {
            return Err(field(
                "mission.sim_config/robot.true_pose",
                "a simulated mission has both, a real robot's neither".into(),
            ))
        }
    };
    let tracks = |ts: &[TrackJson]| ts.iter().map(TrackJson::to_track).collect();
    let state = MissionState {
        grid: layers::grid_from(g, log_odds, hit_sums, trodden),
        seen,
        tracks: tracks(&file.objects.tracks),
        next_track_id: file.objects.next_id,
        object_stats: file.objects.stats,
        tracks_at_exploration_end: tracks(&file.objects.tracks_at_exploration_end),
        zones: file.zones,
        start: file.home.start,
        dock: file.home.dock,
        pose_in_map: file.robot.pose_in_map,
        now_s: file.progress.now_s,
        stats: file.progress.stats,
        exploration_end: file.progress.exploration_end,
        improvement_counts: file.progress.improvement_counts,
        work_outcome: file.progress.work_outcome,
        outcome: file.progress.outcome,
        trajectory: file
            .trajectory
            .iter()
            .map(|p| TrajectoryPoint {
                t: p[0],
                x: p[1],
                y: p[2],
                theta: p[3],
            })
            .collect(),
        // Checked by the engine when it takes them (`Engine::on_known_map`).
        room_corrections: file.operator.room_corrections,
        suppressions: file.operator.suppressions,
        parameters: file.operator.parameters,
    };
    Ok(SavedMission {
        state,
        world: file.mission.world,
        strategy: file.mission.strategy,
        seed: file.mission.seed,
        engine_config: file.mission.engine_config,
        sim,
        reason: file.reason,
    })
}

fn geometry(g: &GridJson) -> Result<GridGeometry, String> {
    let cells = g
        .width
        .checked_mul(g.height)
        .filter(|&n| n <= MAX_GRID_CELLS);
    if cells.is_none() || g.width == 0 || g.height == 0 {
        return Err(format!(
            "{} x {} cells: at least 1 x 1, at most {MAX_GRID_CELLS} cells",
            g.width, g.height
        ));
    }
    if !(g.resolution_m.is_finite() && g.resolution_m > 0.0) {
        return Err(format!(
            "resolution_m {}: not a positive number",
            g.resolution_m
        ));
    }
    let far = 1i64 << 40;
    if g.origin_cells.iter().any(|c| c.abs() > far) {
        return Err(format!("origin_cells {:?}: too far out", g.origin_cells));
    }
    Ok(GridGeometry {
        resolution_m: g.resolution_m,
        origin: g.origin_cells,
        width: g.width,
        height: g.height,
    })
}

/// The pose the robot is told it stands at (`--start-pose x,y,theta`).
pub fn parse_pose(text: &str) -> Option<Pose2> {
    let v: Vec<f64> = text
        .split(',')
        .map(|p| p.trim().parse().ok())
        .collect::<Option<_>>()?;
    match v[..] {
        [x, y, theta] if x.is_finite() && y.is_finite() && theta.is_finite() => {
            Some(Pose2::new(x, y, theta))
        }
        _ => None,
    }
}

#[cfg(test)]
mod tests;
