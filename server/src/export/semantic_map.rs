//! The semantic map export: occupancy grid, view-map, objects with their uncertainty,
//! rooms and doors, trajectory and goals, in one JSON document (docs/map-export.md).

use base64::Engine as _;
use serde::Serialize;

use engine::map::geometry::GridGeometry;
use engine::map::grid::OccupancyGrid;
use engine::objects::ellipse::Ellipse;
use engine::objects::ObjectMap;
use engine::rooms::RoomMap;
use engine::{
    CorrectionRecord, Dominant, Engine, GoalOutcome, ImprovementVisit, MissionPhase, Occupancy,
    TrajectoryPoint,
};

pub const FORMAT: &str = "mission-control/semantic-map";
pub const VERSION: u32 = 1;

/// Cell values of the `occupancy` layer (those of ROS's `nav_msgs/OccupancyGrid`, in a byte).
pub const CELL_FREE: u8 = 0;
pub const CELL_OCCUPIED: u8 = 100;
pub const CELL_UNKNOWN: u8 = 255;

#[derive(Debug, Clone, Serialize)]
pub struct SemanticMap {
    pub format: &'static str,
    pub version: u32,
    pub world: String,
    pub stamp_s: f64,
    pub phase: MissionPhase,
    pub grid: GridExport,
    pub objects: Vec<ObjectExport>,
    pub rooms: RoomsExport,
    pub trajectory: Vec<TrajectoryPoint>,
    pub goals: Vec<GoalExport>,
    pub improvement_visits: Vec<ImprovementVisit>,
    /// The operator's corrections, in order (docs/map-export.md): objects deleted, confirmed
    /// or relabelled, rooms renamed, merged or split. The objects and rooms above already
    /// show them.
    pub corrections: Vec<CorrectionRecord>,
}

#[derive(Debug, Clone, Serialize)]
pub struct GridExport {
    pub resolution_m: f64,
    /// World position of the lower-left corner of cell (0, 0).
    pub origin_m: [f64; 2],
    pub width: usize,
    pub height: usize,
    /// How the layers are encoded.
    pub encoding: &'static str,
    /// One byte per cell: 0 free, 100 occupied, 255 unknown.
    pub occupancy: String,
    /// One byte per cell: 1 where the camera has seen the floor, else 0.
    pub viewed: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectExport {
    pub id: u64,
    pub label: String,
    pub mean: [f64; 2],
    /// `[xx, xy, yy]`, m²: in the building (relative to the map plus the map frame's own).
    pub covariance: [f64; 3],
    /// `[xx, xy, yy]`, m²: relative to the map (what more sightings shrink).
    pub map_covariance: [f64; 3],
    pub ellipse: Ellipse,
    pub hits: u32,
    pub misses: u32,
    /// The probability that it is an object and not a false detection
    /// (`ObjectMap::existence_probability`), to two decimals.
    pub existence_probability: f64,
    pub confidence: f64,
    pub first_seen_s: f64,
    pub last_seen_s: f64,
    /// The best detection's crop: `{width_px, height_px, rgb}` with `rgb` base64, 3 bytes per
    /// pixel, row-major from the top; `null` when the detector gave none.
    pub image: Option<ImageExport>,
    /// The operator confirmed it (or gave its label): not weighed against the images.
    pub confirmed: bool,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImageExport {
    pub width_px: u32,
    pub height_px: u32,
    pub rgb: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct RoomsExport {
    /// Two bytes per cell, little-endian: the room id, 0 where the cell is in no room.
    pub labels: String,
    pub rooms: Vec<engine::rooms::Room>,
    pub doors: Vec<engine::rooms::Door>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GoalExport {
    pub t: f64,
    pub pose: drivers::Pose2,
    pub score: f64,
    pub s_obj: f64,
    pub s_map: f64,
    pub s_dist: f64,
    pub dominant: Dominant,
    pub outcome: GoalOutcome,
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

/// The occupancy and view-map layers as one byte per cell over the grid's geometry
/// (occupancy: [`CELL_FREE`], [`CELL_OCCUPIED`], [`CELL_UNKNOWN`]; view: 1 seen, 0 not).
pub fn grid_layers(engine: &Engine) -> (Vec<u8>, Vec<u8>) {
    let grid = engine.grid();
    let g = *grid.geometry();
    let occupancy = occupancy_bytes(grid);
    let view = engine.view_map();
    let viewed = (0..g.len())
        .map(|i| u8::from(view.layer().get(g.cell_at(i)).unwrap_or(false)))
        .collect();
    (occupancy, viewed)
}

/// The occupancy layer alone, one byte per cell ([`CELL_FREE`], [`CELL_OCCUPIED`],
/// [`CELL_UNKNOWN`]).
pub fn occupancy_bytes(grid: &OccupancyGrid) -> Vec<u8> {
    (0..grid.geometry().len())
        .map(|i| match grid.state_at_index(i) {
            Occupancy::Free => CELL_FREE,
            Occupancy::Occupied => CELL_OCCUPIED,
            Occupancy::Unknown => CELL_UNKNOWN,
        })
        .collect()
}

/// The objects as exported (and streamed).
pub fn export_objects(objects: &ObjectMap) -> Vec<ObjectExport> {
    objects
        .tracks()
        .iter()
        .map(|t| {
            let (c, m) = (t.covariance(), t.filter.covariance);
            ObjectExport {
                id: t.id,
                label: t.label.clone(),
                mean: [t.filter.mean.x, t.filter.mean.y],
                covariance: [c[(0, 0)], c[(0, 1)], c[(1, 1)]],
                map_covariance: [m[(0, 0)], m[(0, 1)], m[(1, 1)]],
                ellipse: t.ellipse(),
                hits: t.hits,
                misses: t.misses(),
                // Two decimals: the stream resends the objects only when they change.
                existence_probability: (objects.existence_probability(t) * 100.0).round() / 100.0,
                confidence: t.best_confidence,
                first_seen_s: t.first_seen_s,
                last_seen_s: t.last_seen_s,
                image: t.image.as_ref().map(|i| ImageExport {
                    width_px: i.width_px,
                    height_px: i.height_px,
                    rgb: b64(&i.rgb),
                }),
                confirmed: t.confirmed,
            }
        })
        .collect()
}

/// Everything a [`SemanticMap`] is made of, borrowed from wherever it lives (the engine at
/// the end of a run, or the server's last publication).
#[derive(Debug, Clone, Copy)]
pub struct MapParts<'a> {
    pub world: &'a str,
    pub stamp_s: f64,
    pub phase: MissionPhase,
    pub geometry: GridGeometry,
    /// One byte per cell of `geometry` ([`CELL_FREE`], [`CELL_OCCUPIED`], [`CELL_UNKNOWN`]).
    pub occupancy: &'a [u8],
    /// One byte per cell: 1 seen, 0 not.
    pub viewed: &'a [u8],
    pub rooms: &'a RoomMap,
    pub objects: &'a [ObjectExport],
    pub trajectory: &'a [TrajectoryPoint],
    pub goals: &'a [GoalExport],
    pub improvement_visits: &'a [ImprovementVisit],
    pub corrections: &'a [CorrectionRecord],
}

/// The goals as exported.
pub fn export_goals(engine: &Engine) -> Vec<GoalExport> {
    engine
        .goals()
        .iter()
        .map(|g| GoalExport {
            t: g.decided_at_s,
            pose: g.candidate.pose,
            score: g.candidate.score,
            s_obj: g.candidate.s_obj,
            s_map: g.candidate.s_map,
            s_dist: g.candidate.s_dist,
            dominant: g.dominant,
            outcome: g.outcome,
        })
        .collect()
}

impl SemanticMap {
    /// The engine's map now, with `rooms` segmented from it.
    pub fn from_engine(world: &str, stamp_s: f64, engine: &Engine, rooms: &RoomMap) -> Self {
        let (occupancy, viewed) = grid_layers(engine);
        let objects = export_objects(engine.objects());
        let goals = export_goals(engine);
        Self::from_parts(&MapParts {
            world,
            stamp_s,
            phase: engine.phase(),
            geometry: *engine.grid().geometry(),
            occupancy: &occupancy,
            viewed: &viewed,
            rooms,
            objects: &objects,
            trajectory: engine.trajectory(),
            goals: &goals,
            improvement_visits: engine.improvement_visits(),
            corrections: engine.corrections(),
        })
    }

    pub fn from_parts(parts: &MapParts<'_>) -> Self {
        let g = parts.geometry;
        let labels: Vec<u8> = (0..g.len())
            .flat_map(|i| parts.rooms.label_at(g.cell_at(i)).to_le_bytes())
            .collect();
        Self {
            format: FORMAT,
            version: VERSION,
            world: parts.world.to_string(),
            stamp_s: parts.stamp_s,
            phase: parts.phase,
            grid: GridExport {
                resolution_m: g.resolution_m,
                origin_m: g.origin_m(),
                width: g.width,
                height: g.height,
                encoding: "base64, row-major from the bottom row (y up)",
                occupancy: b64(parts.occupancy),
                viewed: b64(parts.viewed),
            },
            objects: parts.objects.to_vec(),
            rooms: RoomsExport {
                labels: b64(&labels),
                rooms: parts.rooms.rooms.clone(),
                doors: parts.rooms.doors.clone(),
            },
            trajectory: parts.trajectory.to_vec(),
            goals: parts.goals.to_vec(),
            improvement_visits: parts.improvement_visits.to_vec(),
            corrections: parts.corrections.to_vec(),
        }
    }
}
