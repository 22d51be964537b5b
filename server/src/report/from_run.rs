//! The report of a headless mission (`run --report DIR`): the result JSON's figures, the
//! final map's rooms and objects, the run's event lines and the picture, written as
//! DIR/report.html with the picture beside it as DIR/map.png.

use std::path::{Path, PathBuf};

use super::events::EventLog;
use super::{Coverage, Figures, GoalCounts, Heading, Picture, Reachable, Report, ReturnHome};
use crate::export::semantic_map::{export_objects, ObjectExport};
use crate::runner::MissionResult;
use crate::snapshot::MapSnapshot;
use engine::rooms::RoomMap;
use engine::Engine;

/// The report's file in DIR.
pub const HTML_FILE: &str = "report.html";
/// The picture beside it.
pub const PNG_FILE: &str = "map.png";

/// What the report needs of the engine at the mission's end (after the return home).
#[derive(Debug, Clone)]
pub struct RunEnd {
    pub rooms: RoomMap,
    pub objects: Vec<ObjectExport>,
    pub home_m: Option<[f64; 2]>,
    /// The final map for the picture.
    pub snapshot: MapSnapshot,
}

impl RunEnd {
    pub fn from_engine(engine: &Engine, rooms: &RoomMap) -> Self {
        Self {
            rooms: rooms.clone(),
            objects: export_objects(engine.objects()),
            home_m: engine.home().map(|h| [h.x, h.y]),
            snapshot: MapSnapshot::from_engine(engine, rooms),
        }
    }
}

/// The report of `result`, whose mission ended as `end`.
pub fn report(result: &MissionResult, end: &RunEnd, events: EventLog, picture: Picture) -> Report {
    Report {
        heading: Heading {
            world: result.world.clone(),
            strategy: result.strategy.clone(),
            planner: Some(result.planner.name().to_string()),
            seed: result.seed,
            state: result.outcome.label().to_string(),
            source: "headless run".into(),
            robot: "simulator".into(),
        },
        figures: Figures {
            mission_time_s: result.sim_time_s,
            path_length_m: result.path_length_m,
            decisions: result.decisions,
            collisions: result.collisions,
            wall_time_s: Some(result.wall_time_s),
            improvement: Some(result.improvement.clone()),
        },
        coverage: Coverage {
            laser: Some(result.laser_coverage),
            camera: Some(result.camera_coverage),
            camera_of_known: result.camera_coverage_of_known,
            free_area_m2: Some(result.free_area_m2),
            reachable: Some(Reachable {
                laser: result.laser_coverage_reachable,
                camera: result.camera_coverage_reachable,
                area_m2: result.reachable_area_m2,
            }),
        },
        return_home: ReturnHome {
            home_m: end.home_m,
            measured: result.return_home,
            status: result
                .return_home
                .is_none()
                .then(|| "not driven (--no-return-home, or the mission timed out)".to_string()),
        },
        rooms: end.rooms.rooms.clone(),
        doors: end.rooms.doors.len(),
        objects: super::rooms::place(&end.objects, &end.rooms),
        goals: GoalCounts::new(
            result.goals.iter().map(|g| g.outcome),
            result.improvement.visits,
        ),
        events: events.into_list(),
        picture,
    }
}

/// Writes DIR/report.html (and DIR/map.png when there is a picture), making DIR if needed;
/// returns the HTML file's path.
pub fn write_dir(dir: &Path, report: &Report) -> anyhow::Result<PathBuf> {
    use anyhow::Context;
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    if let Picture::Png(png) = &report.picture {
        let path = dir.join(PNG_FILE);
        std::fs::write(&path, png).with_context(|| format!("writing {}", path.display()))?;
    }
    let path = dir.join(HTML_FILE);
    std::fs::write(&path, super::html::render(report))
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}
