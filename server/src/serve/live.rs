//! The mission as last published by the mission thread: what a stream client diffs against.
//! Every part carries a sequence number (or per-tile versions) so that a client can send just
//! what changed since it last looked, however many publications it slept through.

use std::sync::Arc;

use super::messages::{DecisionMsg, GridMsg, PoseMsg, RoomsMsg};
use super::status::MissionStatus;
use crate::export::semantic_map::{GoalExport, ObjectExport, CELL_FREE, CELL_OCCUPIED};
use crate::runner::SeriesSample;
use crate::snapshot::GoalKind;
use engine::map::geometry::GridGeometry;
use engine::map::visibility::CellStates;
use engine::rooms::RoomMap;
use engine::{ImprovementVisit, MissionPhase, Occupancy, TrajectoryPoint};

/// Tiles are this many cells on a side.
pub const TILE_SIZE: usize = 32;

#[derive(Debug, Clone, Default)]
pub struct GridLayers {
    pub geometry: GridGeometry,
    /// Increments whenever the geometry changes (all tiles are then new).
    pub geometry_seq: u64,
    pub occupancy: Vec<u8>,
    pub view: Vec<u8>,
    /// Per layer, per tile (row-major over tiles): a version that changes with the content.
    pub versions: [Vec<u64>; 2],
}

impl GridLayers {
    pub fn tiles_x(&self) -> usize {
        self.geometry.width.div_ceil(TILE_SIZE)
    }

    pub fn tiles_y(&self) -> usize {
        self.geometry.height.div_ceil(TILE_SIZE)
    }

    pub fn msg(&self) -> GridMsg {
        let g = &self.geometry;
        GridMsg {
            resolution_m: g.resolution_m,
            origin_m: g.origin_m(),
            width: g.width,
            height: g.height,
            tile_size: TILE_SIZE,
        }
    }

    /// The next layers from new cell bytes: versions bump where a tile's bytes differ (all of
    /// them when the geometry changed).
    pub fn next(
        &self,
        geometry: GridGeometry,
        occupancy: Vec<u8>,
        view: Vec<u8>,
        version: u64,
    ) -> GridLayers {
        let mut next = GridLayers {
            geometry,
            geometry_seq: self.geometry_seq,
            occupancy,
            view,
            versions: [Vec::new(), Vec::new()],
        };
        let same_geometry = geometry == self.geometry;
        if !same_geometry {
            next.geometry_seq += 1;
        }
        let (tx, ty) = (next.tiles_x(), next.tiles_y());
        for layer in 0..2 {
            let mut versions = Vec::with_capacity(tx * ty);
            for j in 0..ty {
                for i in 0..tx {
                    let k = j * tx + i;
                    let old = same_geometry
                        .then(|| self.versions[layer].get(k).copied())
                        .flatten();
                    let changed = match old {
                        Some(_) => next.tile_differs(self, layer, i, j),
                        None => true,
                    };
                    versions.push(if changed {
                        version
                    } else {
                        old.unwrap_or(version)
                    });
                }
            }
            next.versions[layer] = versions;
        }
        next
    }

    fn layer(&self, layer: usize) -> &[u8] {
        if layer == 0 {
            &self.occupancy
        } else {
            &self.view
        }
    }

    fn tile_differs(&self, other: &GridLayers, layer: usize, tx: usize, ty: usize) -> bool {
        let w = self.geometry.width;
        let (x0, y0) = (tx * TILE_SIZE, ty * TILE_SIZE);
        let x1 = (x0 + TILE_SIZE).min(w);
        let y1 = (y0 + TILE_SIZE).min(self.geometry.height);
        let (a, b) = (self.layer(layer), other.layer(layer));
        (y0..y1).any(|row| a.get(row * w + x0..row * w + x1) != b.get(row * w + x0..row * w + x1))
    }
}

/// The published occupancy layer reads as a grid: room segmentation runs on it off the
/// mission thread.
impl CellStates for GridLayers {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn state_at(&self, index: usize) -> Occupancy {
        match self.occupancy.get(index) {
            Some(&CELL_FREE) => Occupancy::Free,
            Some(&CELL_OCCUPIED) => Occupancy::Occupied,
            _ => Occupancy::Unknown,
        }
    }
}

/// What the semantic map export needs beyond the streamed parts, so that `GET /api/map` is
/// built from the publication and never asks the mission thread.
#[derive(Debug, Clone, Default)]
pub struct ExportParts {
    pub stamp_s: f64,
    pub phase: MissionPhase,
    pub trajectory: Arc<Vec<TrajectoryPoint>>,
    pub goals: Arc<Vec<GoalExport>>,
    pub visits: Arc<Vec<ImprovementVisit>>,
    /// The last room segmentation, with its labels (at most `ROOMS_PERIOD` old).
    pub rooms: Arc<RoomMap>,
    /// The operator's corrections so far (`Engine::corrections`).
    pub corrections: Arc<Vec<engine::CorrectionRecord>>,
}

/// One publication.
#[derive(Debug, Clone, Default)]
pub struct Live {
    /// Increments with every publication.
    pub version: u64,
    pub status: Arc<MissionStatus>,
    /// Increments when the state changes or a new mission starts (not on every figure).
    pub status_seq: u64,
    /// A client holding another mission id resyncs.
    pub mission_id: u64,
    pub pose: Option<PoseMsg>,
    /// The engine's correction of odometry (`pose_in_map = map_from_odom ∘ pose_in_odom`),
    /// for the Foxglove view's frames.
    pub map_from_odom: drivers::Pose2,
    /// The last laser scan the engine received (odometry frame), for the Foxglove view.
    pub scan: Option<Arc<drivers::LaserScan>>,
    pub grid: Arc<GridLayers>,
    pub trail: Arc<Vec<[f64; 2]>>,
    /// Changes when the trail was moved rather than extended (the engine's `map_moves`).
    pub trail_seq: u64,
    pub decision: Option<Arc<DecisionMsg>>,
    pub path: Arc<Vec<[f64; 2]>>,
    pub path_seq: u64,
    pub objects: Arc<Vec<ObjectExport>>,
    pub objects_seq: u64,
    pub rooms: Arc<RoomsMsg>,
    pub rooms_seq: u64,
    /// The operator's zones, home and goal, for the Foxglove view (the stream sends them
    /// with the status).
    pub operator: Arc<crate::foxglove::operator::OperatorMarks>,
    pub operator_seq: u64,
    pub series: Arc<Vec<SeriesSample>>,
    /// The mission's latest events, oldest first (serve/recent_events.rs), for snapshots.
    pub recent_events: Arc<Vec<super::messages::EventMsg>>,
    /// Goals and improvement visits so far, for snapshots (not streamed: the stream sends
    /// each decision as it is made).
    pub goals: Arc<Vec<(drivers::Pose2, GoalKind)>>,
    pub export: ExportParts,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry(width: usize, height: usize) -> GridGeometry {
        GridGeometry {
            resolution_m: 0.05,
            origin: [0, 0],
            width,
            height,
        }
    }

    #[test]
    fn only_changed_tiles_get_new_versions() {
        let t = TILE_SIZE;
        // 2 x 2 tiles, the right and top ones partial.
        let (w, h) = (t + t / 2, t + t / 4);
        let g = geometry(w, h);
        let empty = GridLayers::default();
        let first = empty.next(g, vec![255; w * h], vec![0; w * h], 1);
        assert_eq!(first.versions[0], vec![1, 1, 1, 1]);
        let mut occupancy = first.occupancy.clone();
        occupancy[(t + 1) * w + t + 2] = 0; // in tile (1, 1)
        let second = first.next(g, occupancy, first.view.clone(), 2);
        assert_eq!(second.versions[0], vec![1, 1, 1, 2]);
        assert_eq!(second.versions[1], vec![1, 1, 1, 1]);
        assert_eq!(second.geometry_seq, first.geometry_seq);
        let w2 = 2 * t + 1;
        let grown = second.next(geometry(w2, h), vec![255; w2 * h], vec![0; w2 * h], 3);
        assert_eq!(grown.geometry_seq, second.geometry_seq + 1);
        assert!(grown.versions[0].iter().all(|&v| v == 3));
        assert_eq!(grown.tiles_x(), 3);
    }
}
