//! PNG snapshots of the semantic map: what is drawn ([`layers`]), the map as the renderer
//! needs it ([`MapSnapshot`]), its conversion to the renderer's scene ([`scene`]), the
//! request's parameters ([`request`]) and, for the server, a render thread that keeps one
//! device ([`service`]).

pub mod layers;
pub mod request;
pub mod scene;
pub mod service;
pub mod zones;

use drivers::Pose2;

use crate::export::semantic_map::{export_objects, grid_layers, occupancy_bytes, ObjectExport};
use engine::map::geometry::GridGeometry;
use engine::map::grid::OccupancyGrid;
use engine::rooms::{Door, Room, RoomMap};
use engine::{Dominant, Engine};

/// Why the robot went to a goal, which is its colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalKind {
    /// Unseen floor for the camera outweighed frontier for the laser.
    Vision,
    Frontier,
    /// A visit of the improvement phase, to look at an uncertain object again.
    Improvement,
}

impl From<Dominant> for GoalKind {
    fn from(d: Dominant) -> Self {
        match d {
            Dominant::Vision => Self::Vision,
            Dominant::Frontier => Self::Frontier,
        }
    }
}

/// The map at one moment, with the cells as bytes (the export's values: 0 free,
/// 100 occupied, 255 unknown; viewed 1 or 0).
#[derive(Debug, Clone, Default)]
pub struct MapSnapshot {
    pub geometry: GridGeometry,
    pub occupancy: Vec<u8>,
    pub viewed: Vec<u8>,
    pub rooms: Vec<Room>,
    pub doors: Vec<Door>,
    pub trajectory: Vec<[f64; 2]>,
    pub path: Vec<[f64; 2]>,
    /// The last decision's sampled candidates.
    pub candidates: Vec<(Pose2, GoalKind)>,
    pub goals: Vec<(Pose2, GoalKind)>,
    pub robot: Option<Pose2>,
    pub objects: Vec<ObjectExport>,
    /// The operator's zones (engine::map::zones), drawn by `zones.rs`.
    pub zones: Vec<engine::map::zones::Zone>,
}

impl MapSnapshot {
    /// The engine's map now (a headless mission's end, for instance).
    pub fn from_engine(engine: &Engine, rooms: &RoomMap) -> Self {
        let (occupancy, viewed) = grid_layers(engine);
        let weights = engine.config().weights;
        Self {
            geometry: *engine.grid().geometry(),
            occupancy,
            viewed,
            rooms: rooms.rooms.clone(),
            doors: rooms.doors.clone(),
            trajectory: engine.trajectory().iter().map(|p| [p.x, p.y]).collect(),
            path: engine
                .current_path()
                .map(|p| p.points().iter().map(|q| [q.x, q.y]).collect())
                .unwrap_or_default(),
            candidates: engine
                .last_candidates()
                .iter()
                .map(|c| (c.pose, c.dominant(&weights).into()))
                .collect(),
            goals: goal_marks(engine),
            robot: engine.pose(),
            objects: export_objects(engine.objects()),
            zones: engine.zones().to_vec(),
        }
    }
}

impl MapSnapshot {
    /// An occupancy grid and a trajectory alone (a replayed laser log, for instance).
    pub fn of_grid(grid: &OccupancyGrid, trajectory: Vec<[f64; 2]>) -> Self {
        let occupancy = occupancy_bytes(grid);
        Self {
            geometry: *grid.geometry(),
            viewed: vec![0; occupancy.len()],
            occupancy,
            trajectory,
            ..Self::default()
        }
    }
}

/// Where the robot was sent, and why: the goals, then the improvement visits.
pub fn goal_marks(engine: &Engine) -> Vec<(Pose2, GoalKind)> {
    let goals = engine.goals().iter();
    let visits = engine.improvement_visits().iter();
    goals
        .map(|g| (g.candidate.pose, GoalKind::from(g.dominant)))
        .chain(visits.map(|v| (v.pose, GoalKind::Improvement)))
        .collect()
}

/// A scene ready to render at its size.
#[derive(Debug, Clone)]
pub struct Prepared {
    pub scene: renderer::Scene,
    pub width_px: u32,
    pub height_px: u32,
}

/// The scene for a request, with its height when the request leaves it open (the explored
/// area's shape at the requested width). An empty map, with no rectangle to show, is an
/// error: a blank image would look like success.
pub fn prepare(map: &MapSnapshot, req: &request::SnapshotRequest) -> Result<Prepared, String> {
    // Marker and text sizes depend on the image size, the rasters do not: they are made
    // once. A first scene at a square size finds the area's shape.
    let rasters = scene::rasters(map, req.layers);
    let grid_legend = rasters.legend.clone();
    let build = |rasters, height_px| {
        scene::scene_with(
            map,
            req.layers,
            req.view_m,
            [req.width_px, height_px],
            rasters,
        )
    };
    let provisional = req.height_px.unwrap_or(req.width_px);
    let mut scene = build(rasters, provisional);
    let bounds = match req.view_m {
        Some(rect) => Some(rect),
        None => scene.content_bounds(),
    };
    let Some((min, max)) = bounds else {
        return Err("the map is empty so far: nothing to draw yet".into());
    };
    let height_px = req.height_px.unwrap_or_else(|| {
        let aspect = (max[1] - min[1]).max(1.0) / (max[0] - min[0]).max(1.0);
        ((f64::from(req.width_px) * aspect).round() as u32).clamp(1, request::MAX_SIDE_PX)
    });
    if height_px != provisional {
        let grids = std::mem::take(&mut scene.grids);
        let rasters = scene::Rasters {
            grids,
            legend: grid_legend,
        };
        scene = build(rasters, height_px);
    }
    Ok(Prepared {
        scene,
        width_px: req.width_px,
        height_px,
    })
}
