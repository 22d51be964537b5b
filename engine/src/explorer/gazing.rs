//! The head on the way to a viewing position: it rests on the trip's object once the camera
//! can see it, else on the nearest other object whose existence is in doubt, so that the drive
//! itself gathers the images that confirm or disprove them. A trip whose object is settled on
//! the way (disproved by its misses, or no longer uncertain) ends there.

use drivers::{ActuatorCommand, CameraSpec, Pose2};
use nalgebra::Point2;

use super::{Engine, State, VisitOutcome};
use crate::decision::improve::{viewing_band_m, SIGHT_STOP_SHORT_M};
use crate::map::grid::OccupancyGrid;
use crate::objects::sight::{bearing_and_range, line_of_sight_free};
use crate::objects::TrackId;

/// A new gaze pan is sent only when it differs from the last by more than this: a head is
/// not to be sent a command every control step for a degree.
const REAIM_RAD: f64 = 0.05;
/// The same pan is sent again after this long if the head has not got there.
const REAIM_AFTER_S: f64 = 1.0;
/// Objects checked for line of sight per step, nearest first: bounds the step's work.
const MAX_SIGHT_CHECKS: usize = 4;
/// Where the head can see from a pose: the viewing positions' distances and the pan range.
#[derive(Debug, Clone, Copy)]
pub(super) struct HeadReach {
    band_m: (f64, f64),
    pans_rad: (f64, f64),
}

impl HeadReach {
    pub(super) fn of(camera: &CameraSpec) -> Self {
        Self {
            band_m: viewing_band_m(camera),
            pans_rad: (camera.pan_min_rad, camera.pan_max_rad),
        }
    }

    /// The pan that puts `point` in the middle of the image and its distance, if within
    /// reach (line of sight not checked: see [`Self::sees`]).
    pub(super) fn pan_to(&self, pose: &Pose2, point: Point2<f64>) -> Option<(f64, f64)> {
        let (bearing, range_m) = bearing_and_range(pose, 0.0, point);
        let in_band = (self.band_m.0..=self.band_m.1).contains(&range_m);
        let in_pans = (self.pans_rad.0..=self.pans_rad.1).contains(&bearing);
        (in_band && in_pans).then_some((bearing, range_m))
    }

    /// Whether the map leaves the line of sight from `pose` to `point` free.
    pub(super) fn sees(grid: &OccupancyGrid, pose: &Pose2, point: Point2<f64>) -> bool {
        line_of_sight_free(grid, pose.position(), point, SIGHT_STOP_SHORT_M)
    }
}

impl Engine {
    /// Whether the trip to `visits[visit]` is still worth making; if not, records why and
    /// goes on to the next visit.
    pub(super) fn settled_on_the_way(
        &mut self,
        visit: usize,
        pose: &Pose2,
    ) -> Option<(State, Vec<ActuatorCommand>)> {
        let params = self.setup.config.improvement;
        let target = self.record.visits[visit].track;
        let outcome = match self.map.objects.get(target) {
            None => VisitOutcome::NotVisible,
            Some(track) if params.is_disproved(self.map.objects.existence_probability(track)) => {
                VisitOutcome::Removed
            }
            Some(track) if !params.needs_look(track) => VisitOutcome::Confirmed,
            Some(_) => return None,
        };
        self.close_visit(visit, outcome);
        // `improve_next` removes the disproved track with the others.
        Some(self.improve_next(pose))
    }

    /// The pan command that keeps the head on the object to look at while driving to
    /// `visits[visit]`, if it changed.
    pub(super) fn gaze_while_driving(
        &mut self,
        visit: usize,
        pose: &Pose2,
    ) -> Option<ActuatorCommand> {
        let min_hits = self.setup.config.improvement.min_hits;
        let target = self.record.visits[visit].track;
        let pan_rad = self
            .nearest_in_view(
                pose,
                |id, hits| id == target || hits < min_hits,
                Some(target),
            )
            .map_or(0.0, |(_, pan_rad)| pan_rad);
        self.aim_head(pan_rad)
    }

    /// The object nearest the camera among those `wanted` (by id and hits) that the head can
    /// see from `pose`, `first` before any other, and the pan to it.
    pub(super) fn nearest_in_view(
        &self,
        pose: &Pose2,
        wanted: impl Fn(TrackId, u32) -> bool,
        first: Option<TrackId>,
    ) -> Option<(TrackId, f64)> {
        let reach = HeadReach::of(&self.setup.spec.camera);
        let mut candidates: Vec<(bool, f64, TrackId, f64, Point2<f64>)> = self
            .map
            .objects
            .tracks()
            .iter()
            .filter(|t| wanted(t.id, t.hits))
            .filter_map(|t| {
                let (pan_rad, range_m) = reach.pan_to(pose, t.mean())?;
                Some((Some(t.id) != first, range_m, t.id, pan_rad, t.mean()))
            })
            .collect();
        candidates.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)).then(a.2.cmp(&b.2)));
        candidates
            .iter()
            .take(MAX_SIGHT_CHECKS)
            .find(|c| HeadReach::sees(&self.map.grid, pose, c.4))
            .map(|c| (c.2, c.3))
    }

    /// A pan command to `pan_rad` unless the head was sent there lately (or is there).
    pub(super) fn aim_head(&mut self, pan_rad: f64) -> Option<ActuatorCommand> {
        let same_aim = (pan_rad - self.now.gaze_pan_rad).abs() <= REAIM_RAD;
        let head_there = (pan_rad - self.now.pan_rad).abs() <= REAIM_RAD;
        let lately = self.now.now_s - self.now.gaze_sent_s < REAIM_AFTER_S;
        if same_aim && (head_there || lately) {
            return None;
        }
        self.now.gaze_pan_rad = pan_rad;
        self.now.gaze_sent_s = self.now.now_s;
        Some(ActuatorCommand::Pan { pan_rad })
    }
}
