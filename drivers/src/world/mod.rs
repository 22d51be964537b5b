//! Worlds the simulator runs in and the engine is scored against: walls, objects on the floor,
//! named rooms and a start pose. Metres, x right, y up, radians.
//!
//! Worlds come from a JSON world file (walls as polylines, or a ROS map_server map), from a
//! map_server YAML alone, or from the built-ins. Every file is validated on load; see
//! `docs/worlds.md` for the format and the rules.

mod builtin;
mod contour;
mod error;
pub mod generate;
pub(crate) mod geometry;
mod image;
mod json;
pub mod limits;
mod mapserver;
mod pgm;
mod pixels;
pub(crate) mod png_image;
mod queries;
mod raster;
mod start;
mod truth;
mod validate;

#[cfg(test)]
mod tests;

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::types::Pose2;

pub use error::WorldError;
pub use truth::TruthGrid;

use pixels::PixelGrid;

/// Radius of the robot worlds are validated for (a Pioneer 3-DX): the start pose must leave
/// this much clearance.
pub const ROBOT_RADIUS_M: f64 = 0.25;

/// Thickness of a JSON world's walls when the file does not say (`wall_thickness_m`): an
/// interior partition is about 0.1 m, and a wall of no thickness lets a laser beam graze along
/// it, which no real wall does.
pub const DEFAULT_WALL_THICKNESS_M: f64 = 0.10;

/// A cylinder standing on the floor; it blocks the laser, the camera and the robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldObject {
    pub label: String,
    pub x: f64,
    pub y: f64,
    pub radius: f64,
}

/// A named area of floor, for reports ("the robot has not entered the kitchen").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldRoom {
    pub name: String,
    /// Corners in order (either winding), not repeating the first.
    pub polygon: Vec<[f64; 2]>,
}

/// An operator's zone given in the world file (docs/worlds.md): a keep-out the robot never
/// enters, or the boundary exploration stays inside. Checked as polygons by the engine when a
/// mission starts (`engine::map::zones`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldZone {
    pub kind: WorldZoneKind,
    /// Corners in order (either winding), not repeating the first; metres, map frame.
    pub polygon: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldZoneKind {
    KeepOut,
    Boundary,
}

/// A validated world.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    pub name: String,
    /// Wall centre lines, in metres; each wall is `wall_thickness_m` thick, centred on its
    /// segment (the points within half of it, so ends and joints are round). For map worlds:
    /// the boundary of the floor reachable from the start, traced from the map's pixels.
    pub walls: Vec<[[f64; 2]; 2]>,
    /// Thickness of every wall, metres (0: the bare segments). Map worlds' walls are the edges
    /// of their solid pixels, already thick: 0 there.
    pub wall_thickness_m: f64,
    pub objects: Vec<WorldObject>,
    pub rooms: Vec<WorldRoom>,
    /// The world file's zones (none by default).
    pub zones: Vec<WorldZone>,
    pub start: Pose2,
    /// Map worlds only: every pixel that is not floor reachable from the start is solid.
    /// Truth rasterisation uses these pixels rather than the (simplified) wall segments.
    pixels: Option<PixelGrid>,
}

impl World {
    /// Loads a `.json` world file or a `.yaml`/`.yml` map_server map.
    pub fn load(path: &Path, start_override: Option<Pose2>) -> Result<World, WorldError> {
        let label = path.display().to_string();
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("json") => {
                let text = crate::input::read_text_bounded(path, limits::MAX_WORLD_FILE_BYTES)
                    .map_err(|e| WorldError::world(&label, e))?;
                let base_dir = path.parent().unwrap_or_else(|| Path::new(""));
                Self::from_json_str(&text, base_dir, &label, start_override)
            }
            Some("yaml" | "yml") => json::from_map_yaml(path, start_override),
            _ => Err(WorldError::world(
                &label,
                "unsupported file type (expected a .json world or a .yaml map_server map)",
            )),
        }
    }

    /// Parses a JSON world. `base_dir` resolves a relative `map` path; `file_label` names the
    /// file in error messages.
    pub fn from_json_str(
        text: &str,
        base_dir: &Path,
        file_label: &str,
        start_override: Option<Pose2>,
    ) -> Result<World, WorldError> {
        json::from_json_str(text, base_dir, file_label, start_override)
    }

    /// Names of the built-in worlds; the first is the default.
    pub fn builtin_names() -> &'static [&'static str] {
        builtin::NAMES
    }

    /// A built-in world by name, `None` if there is no such built-in.
    pub fn builtin(name: &str) -> Option<Result<World, WorldError>> {
        builtin::load(name, None)
    }

    /// Load by built-in name, else as a path.
    pub fn resolve(name_or_path: &str, start_override: Option<Pose2>) -> Result<World, WorldError> {
        if let Some(world) = builtin::load(name_or_path, start_override) {
            return world;
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(WorldError::world(
                name_or_path,
                format!(
                    "no such file, and not a built-in world ({})",
                    builtin::NAMES.join(", ")
                ),
            ));
        }
        Self::load(path, start_override)
    }

    /// Min and max corners of the walls' bounding box (zeros when there are no walls).
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        let mut points = self.walls.iter().flatten();
        let Some(&first) = points.next() else {
            return ([0.0; 2], [0.0; 2]);
        };
        points.fold((first, first), |(min, max), p| {
            (
                [min[0].min(p[0]), min[1].min(p[1])],
                [max[0].max(p[0]), max[1].max(p[1])],
            )
        })
    }

    /// Half the walls' thickness: the distance from a wall's centre line to its faces.
    pub fn wall_half_thickness_m(&self) -> f64 {
        self.wall_thickness_m / 2.0
    }

    /// Distance from `p` to the nearest wall face (negative inside a wall; infinite when there
    /// are no walls).
    pub(crate) fn distance_to_walls(&self, p: [f64; 2]) -> f64 {
        geometry::distance_to_segments(p, &self.walls) - self.wall_half_thickness_m()
    }

    /// Reachable free floor in square metres, from the truth raster at `resolution_m`.
    pub fn free_area_m2(&self, resolution_m: f64) -> f64 {
        self.truth_grid(resolution_m).free_area_m2()
    }

    /// Ground-truth free cells at `resolution_m`. A cell is blocked if a wall passes through it,
    /// its centre is inside an object, or (map worlds) it overlaps a solid pixel; free cells are
    /// those 4-connected to the start cell. Returns an empty grid when `resolution_m` is not
    /// positive or the grid would be unreasonably large; [`World::try_truth_grid`] says why.
    pub fn truth_grid(&self, resolution_m: f64) -> TruthGrid {
        self.try_truth_grid(resolution_m)
            .unwrap_or_else(|_| TruthGrid::empty(resolution_m))
    }

    /// [`World::truth_grid`], with the reason when no grid can be built.
    pub fn try_truth_grid(&self, resolution_m: f64) -> Result<TruthGrid, WorldError> {
        raster::truth_grid(self, resolution_m).map_err(|e| WorldError::world(&self.name, e))
    }

    /// Whether this world comes from a map_server map (its truth uses the map pixels).
    pub fn is_map_world(&self) -> bool {
        self.pixels.is_some()
    }
}
