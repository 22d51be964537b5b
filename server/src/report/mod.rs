//! The mission report (docs/report.md): one self-contained HTML page for the building's
//! owner, with the map picture, the rooms and their areas, the objects per room with their
//! positions and 95 % ellipses, the coverage figures, the path, time and distance, the
//! return home and the events. `run --report DIR` writes it at the end of a headless
//! mission (`from_run.rs`); `GET /api/mission/report` builds it from the server's last
//! publication (serve/report.rs). Both fill a [`Report`] from what the mission already
//! measured; `html.rs` only lays it out.

pub mod escape;
pub mod events;
pub mod format;
pub mod from_run;
pub mod html;
pub mod picture;
pub mod rooms;

use crate::export::semantic_map::ObjectExport;
use crate::runner::return_leg::ReturnHomeReport;
use crate::runner::ImprovementSummary;
use crate::serve::messages::EventMsg;
use engine::rooms::Room;
use engine::GoalOutcome;

/// Everything the report shows.
#[derive(Debug, Clone)]
pub struct Report {
    pub heading: Heading,
    pub figures: Figures,
    pub coverage: Coverage,
    pub return_home: ReturnHome,
    pub rooms: Vec<Room>,
    pub doors: usize,
    /// Every object of the final map, with the room it stands in.
    pub objects: Vec<PlacedObject>,
    pub goals: GoalCounts,
    pub events: EventList,
    pub picture: Picture,
}

/// What mission this is.
#[derive(Debug, Clone, PartialEq)]
pub struct Heading {
    pub world: String,
    pub strategy: String,
    /// `paper` or `tour`, where known.
    pub planner: Option<String>,
    pub seed: u64,
    /// How the mission stands or ended, in words ("Complete", "Returning home").
    pub state: String,
    /// "headless run" or "served mission 3".
    pub source: String,
    /// The robot: "simulator", or the robot file's name and driver.
    pub robot: String,
}

/// Time, distance and the engine's work.
#[derive(Debug, Clone, PartialEq)]
pub struct Figures {
    /// Mission time: simulated, or for a real robot the time it was not held.
    pub mission_time_s: f64,
    pub path_length_m: f64,
    pub decisions: u64,
    pub collisions: u64,
    /// The headless run's wall time; `None` for a served mission.
    pub wall_time_s: Option<f64>,
    /// The uncertainty-reduction phase, where the run measured it.
    pub improvement: Option<ImprovementSummary>,
}

/// Coverage of the floor, as shares in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    /// Against ground truth (the simulator's world); `None` without one (a real robot).
    pub laser: Option<f64>,
    pub camera: Option<f64>,
    /// The engine's own estimate: camera-seen share of the free area it has mapped.
    pub camera_of_known: f64,
    /// The world's free floor, m², where known.
    pub free_area_m2: Option<f64>,
    /// The same of the floor the robot can reach from its start (`runner::reachable`);
    /// measured by headless runs only.
    pub reachable: Option<Reachable>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reachable {
    pub laser: f64,
    pub camera: f64,
    pub area_m2: f64,
}

/// Where home is and how the drive there went.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReturnHome {
    /// Home (the start pose or the operator's dock), metres in the map.
    pub home_m: Option<[f64; 2]>,
    /// The headless run's measured return (`result.return_home`).
    pub measured: Option<ReturnHomeReport>,
    /// What the mission says of it, in words, when nothing was measured ("driving home",
    /// "not asked for").
    pub status: Option<String>,
}

/// One object of the map and the room it stands in (`rooms::room_of`).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedObject {
    pub room: Option<u16>,
    pub object: ObjectExport,
}

/// The goals the robot was sent to, by how they ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct GoalCounts {
    pub reached: usize,
    pub abandoned: usize,
    pub invalidated: usize,
    pub interrupted: usize,
    pub pending: usize,
    /// Improvement visits (looks at uncertain objects).
    pub visits: usize,
}

impl GoalCounts {
    pub fn new(outcomes: impl IntoIterator<Item = GoalOutcome>, visits: usize) -> Self {
        let mut c = Self {
            visits,
            ..Self::default()
        };
        for o in outcomes {
            match o {
                GoalOutcome::Reached => c.reached += 1,
                GoalOutcome::Abandoned => c.abandoned += 1,
                GoalOutcome::Invalidated => c.invalidated += 1,
                GoalOutcome::Interrupted => c.interrupted += 1,
                GoalOutcome::Pending => c.pending += 1,
            }
        }
        c
    }

    pub fn total(&self) -> usize {
        self.reached + self.abandoned + self.invalidated + self.interrupted + self.pending
    }
}

/// The mission's event lines, oldest first, and how many earlier ones are not in the list.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EventList {
    pub lines: Vec<EventMsg>,
    /// Events before the first line that were not kept; `None` when that is not known (the
    /// server keeps only its latest ones).
    pub earlier: Option<u64>,
    /// Said above the table, when the list is not the whole mission's.
    pub note: Option<String>,
}

/// The map picture: a PNG from the off-screen renderer, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum Picture {
    Png(Vec<u8>),
    Unavailable(String),
}

#[cfg(test)]
mod tests;
