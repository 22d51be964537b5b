//! A mission's state as plain data, to save and to continue from ("Continue tomorrow",
//! docs/saved-state.md): what the engine knows of the building (the grid's layers, the
//! view-map, the object tracks, the zones), home, where the robot stood, the clock and the
//! counts. The server writes and reads it (`server/src/saved_state`); the engine only takes
//! it apart and puts it together. The operator's corrections (room names, merges, splits;
//! deleted objects' suppressions) and parameters are saved with it.
//!
//! What is not saved is rebuilt: the costmap, travel maps, tour, blacklist and keep-out discs
//! from the loaded map at the first decision; the localiser starts over from the saved pose
//! (`Now::anchor`: the first frame's odometry sets `map_from_odom`). A goal under way, the
//! decisions' records and the visits are not continued: the continued mission decides afresh.

use drivers::{Pose2, RobotSpec};

use super::locating::PoseOnMap;
use super::{
    Engine, EngineError, EngineStats, ExplorationEnd, ImprovementCounts, Outcome, State,
    TrajectoryPoint,
};
use crate::config::EngineConfig;
use crate::localization::LocalizationMode;
use crate::map::geometry::GridGeometry;
use crate::map::grid::OccupancyGrid;
use crate::map::viewmap::ViewMap;
use crate::map::zones::Zone;
use crate::objects::{ObjectMap, ObjectStats, Track, TrackId};

/// The occupancy grid's layers, row-major on `geometry` (row 0 at the bottom: the engine's
/// order, not an image's).
#[derive(Debug, Clone, PartialEq)]
pub struct GridState {
    pub geometry: GridGeometry,
    pub log_odds: Vec<f32>,
    /// Per cell, the sums of the hits' offsets from the cell's centre (x, y, metres) and their
    /// weight.
    pub hit_sums: Vec<[f32; 3]>,
    pub trodden: Vec<bool>,
}

/// Everything a mission needs to go on where it was.
#[derive(Debug, Clone, PartialEq)]
pub struct MissionState {
    pub grid: GridState,
    /// The view-map's seen cells, on the grid's geometry.
    pub seen: Vec<bool>,
    pub tracks: Vec<Track>,
    pub next_track_id: TrackId,
    pub object_stats: ObjectStats,
    pub tracks_at_exploration_end: Vec<Track>,
    pub zones: Vec<Zone>,
    /// The mission's first pose (home unless a dock is set) and the operator's dock, in the map.
    pub start: Option<Pose2>,
    pub dock: Option<Pose2>,
    /// The robot's pose in the map when saved (`None` before its first frame).
    pub pose_in_map: Option<Pose2>,
    /// Mission time when saved: the continued mission's frames are stamped from here on.
    pub now_s: f64,
    pub stats: EngineStats,
    pub exploration_end: Option<ExplorationEnd>,
    pub improvement_counts: ImprovementCounts,
    /// The mission's work was over and the robot was driving home.
    pub work_outcome: Option<Outcome>,
    /// The mission was finished.
    pub outcome: Option<Outcome>,
    pub trajectory: Vec<TrajectoryPoint>,
    /// The operator's room corrections (names, merges, splits), in order: every later
    /// segmentation applies them.
    pub room_corrections: Vec<crate::rooms::RoomCorrection>,
    /// Where the operator's deletions keep new tracks of a label from starting.
    pub suppressions: Vec<crate::objects::corrections::Suppression>,
    /// The operator's parameters in force (`None`: the configuration's).
    pub parameters: Option<crate::parameters::Parameters>,
}

impl Engine {
    /// The mission's state now, to save.
    pub fn mission_state(&self) -> MissionState {
        let grid = &self.map.grid;
        MissionState {
            grid: GridState {
                geometry: *grid.geometry(),
                log_odds: grid.log_odds().to_vec(),
                hit_sums: grid.hit_sums().to_vec(),
                trodden: grid.trodden().to_vec(),
            },
            seen: self.map.view.layer().as_slice().to_vec(),
            tracks: self.map.objects.tracks().to_vec(),
            next_track_id: self.map.objects.next_id(),
            object_stats: self.map.objects.stats(),
            tracks_at_exploration_end: self.record.tracks_at_exploration_end.clone(),
            zones: self.map.zones.clone(),
            start: self.operator.start,
            dock: self.operator.dock,
            pose_in_map: self.now.pose,
            now_s: self.now.now_s,
            stats: self.record.stats,
            exploration_end: self.record.exploration_end,
            improvement_counts: self.record.improvement_counts,
            work_outcome: self.operator.work_outcome,
            outcome: self.outcome(),
            trajectory: self.record.trajectory.clone(),
            room_corrections: self.room_corrections().list().to_vec(),
            suppressions: self.map.objects.suppressions().to_vec(),
            parameters: Some(self.parameters()),
        }
    }

    /// An engine that continues the mission `state` was saved from. The driver's frames must
    /// be stamped in mission time from `state.now_s` on, and its first frame's odometry is
    /// taken to be at `state.pose_in_map`. Refused, naming what is wrong, for a state that
    /// does not fit `config` (another resolution, bad values) and under SLAM, whose map is
    /// rebuilt from its own keyframes and would drop the loaded one.
    pub fn resume(
        config: EngineConfig,
        spec: RobotSpec,
        state: MissionState,
    ) -> Result<Self, EngineError> {
        if !state.now_s.is_finite() || state.now_s < 0.0 {
            return Err(EngineError::Config(format!(
                "saved mission time {} s is not a finite non-negative number",
                state.now_s
            )));
        }
        let pose_in_map = state.pose_in_map;
        let at = pose_in_map.map_or(PoseOnMap::OdometryFrame, PoseOnMap::Told);
        let mut engine = Self::on_known_map(config, spec, &state, at)?;
        engine.operator.start = state.start.or(pose_in_map);
        engine.operator.dock = state.dock;
        engine.now.now_s = state.now_s;
        engine.record.stats = state.stats;
        engine.record.exploration_end = state.exploration_end;
        engine.record.improvement_counts = state.improvement_counts;
        engine.record.tracks_at_exploration_end = state.tracks_at_exploration_end;
        engine.record.trajectory = state.trajectory;
        if let Some(p) = state.parameters {
            let changes = crate::parameters::ParameterChanges {
                camera_coverage_goal: Some(p.camera_coverage_goal),
                sweep_policy: Some(p.sweep_policy),
                max_linear_m_s: Some(p.max_linear_m_s),
                max_angular_rad_s: Some(p.max_angular_rad_s),
                perception_min_m: Some(p.perception_min_m),
                perception_max_m: Some(p.perception_max_m),
            };
            engine
                .set_parameters(&changes)
                .map_err(|e| EngineError::Config(format!("saved parameters: {e}")))?;
        }
        if let Some(outcome) = state.outcome {
            engine.state = State::Finished(outcome);
        } else if let Some(outcome) = state.work_outcome {
            engine.now.resume_finish = Some(outcome);
        }
        Ok(engine)
    }

    /// A new mission on the map of `state` (its grid, view-map, objects and zones; not its
    /// clock, counts or home), the robot where `at` says at its first frame (`locating.rs`).
    pub fn on_known_map(
        config: EngineConfig,
        spec: RobotSpec,
        state: &MissionState,
        at: PoseOnMap,
    ) -> Result<Self, EngineError> {
        if config.localization.mode == LocalizationMode::Slam {
            return Err(EngineError::Config(
                "a saved map cannot be loaded under localization slam (the SLAM rebuilds the map from its own keyframes): use scan matching".into(),
            ));
        }
        if let PoseOnMap::Told(p) = at {
            if !super::locating::pose_in_range(&p) {
                return Err(EngineError::Config(format!(
                    "the robot's pose ({}, {}, {}) is not finite or too far out",
                    p.x, p.y, p.theta
                )));
            }
        }
        let mut engine = Self::new(config, spec)?;
        let g = &state.grid;
        let grid = OccupancyGrid::from_layers(
            *engine.map.grid.params(),
            g.geometry,
            g.log_odds.clone(),
            g.hit_sums.clone(),
            g.trodden.clone(),
        )
        .map_err(|e| EngineError::Config(format!("saved grid: {e}")))?;
        let view = ViewMap::from_seen(g.geometry, state.seen.clone()).ok_or_else(|| {
            EngineError::Config(format!(
                "saved view-map: {} cells for a grid of {}",
                state.seen.len(),
                g.geometry.len()
            ))
        })?;
        let objects = ObjectMap::restore(
            engine.setup.config.objects,
            state.tracks.clone(),
            state.next_track_id,
            state.object_stats,
        )
        .map_err(|e| EngineError::Config(format!("saved objects: {e}")))?;
        engine.map.grid = grid;
        engine.map.view = view;
        engine.map.objects = objects;
        // The operator's corrections are the map's: its rooms keep their names, and deleted
        // objects stay deleted.
        engine
            .map
            .objects
            .restore_suppressions(state.suppressions.clone())
            .map_err(|e| EngineError::Config(format!("saved objects: {e}")))?;
        for (i, c) in state.room_corrections.iter().enumerate() {
            engine
                .corrections
                .rooms
                .push(c.clone())
                .map_err(|e| EngineError::Config(format!("saved room_corrections[{i}]: {e}")))?;
        }
        engine
            .set_zones(state.zones.clone())
            .map_err(|e| EngineError::Config(format!("saved zones: {e}")))?;
        // The zones were the mission's already: no change to tell.
        engine.events.drain().for_each(drop);
        engine.now.anchor = at.anchor();
        Ok(engine)
    }
}

#[cfg(test)]
mod tests;
