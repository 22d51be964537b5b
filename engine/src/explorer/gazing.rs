//! The head on the way to a viewing position: it rests on the trip's object once the camera
//! can see it, else on the nearest other object whose existence is in doubt, so that the drive
//! itself gathers the images that confirm or disprove them. A trip whose object is settled on
//! the way (disproved by its misses, or no longer uncertain) ends there.

use drivers::{ActuatorCommand, Pose2};

use super::{events, Engine, State, VisitOutcome};
use crate::objects::sight::{bearing_and_range, line_of_sight_free};
use crate::objects::Track;

/// A new gaze pan is sent only when it differs from the last by more than this: a head is
/// not to be sent a command every control step for a degree.
const REAIM_RAD: f64 = 0.05;
/// The same pan is sent again after this long if the head has not got there.
const REAIM_AFTER_S: f64 = 1.0;
/// Objects checked for line of sight per step, nearest first: bounds the step's work.
const MAX_SIGHT_CHECKS: usize = 4;
const SIGHT_STOP_SHORT_M: f64 = 0.4;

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
        self.record.visits[visit].outcome = outcome;
        self.record.visits[visit].semi_major_after_m = self
            .map
            .objects
            .get(target)
            .map(|t| t.map_ellipse().semi_major_m);
        let event = events::visit_done(self.now.now_s, visit, &self.record.visits[visit]);
        self.events.push(event);
        // `improve_next` removes the disproved track with the others.
        Some(self.improve_next(pose))
    }

    /// The pan command that keeps the head on the object to look at while driving, if it
    /// changed.
    pub(super) fn gaze_while_driving(
        &mut self,
        visit: usize,
        pose: &Pose2,
    ) -> Option<ActuatorCommand> {
        let params = self.setup.config.improvement;
        let target = self.record.visits[visit].track;
        let camera = &self.setup.spec.camera;
        let band_m = camera.perception_min_m + 0.15..=camera.perception_max_m - 0.25;
        let pans_rad = camera.pan_min_rad..=camera.pan_max_rad;
        let in_view = |t: &Track| {
            let (bearing, range_m) = bearing_and_range(pose, 0.0, t.mean());
            (band_m.contains(&range_m) && pans_rad.contains(&bearing)).then_some((bearing, range_m))
        };
        // The trip's own object first, then the others in doubt, nearest first.
        let mut candidates: Vec<(u8, f64, f64, nalgebra::Point2<f64>)> = self
            .map
            .objects
            .tracks()
            .iter()
            .filter(|t| t.id == target || t.hits < params.min_hits)
            .filter_map(|t| {
                let (bearing, range_m) = in_view(t)?;
                Some((u8::from(t.id != target), range_m, bearing, t.mean()))
            })
            .collect();
        candidates.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        let pan_rad = candidates
            .iter()
            .take(MAX_SIGHT_CHECKS)
            .find(|c| line_of_sight_free(&self.map.grid, pose.position(), c.3, SIGHT_STOP_SHORT_M))
            .map_or(0.0, |c| c.2);
        // Sent again after a while if the head is elsewhere: another state may have moved it.
        let same_aim = (pan_rad - self.now.scan_target_rad).abs() <= REAIM_RAD;
        let head_there = (pan_rad - self.now.pan_rad).abs() <= REAIM_RAD;
        let lately = self.now.now_s - self.now.scan_started_s < REAIM_AFTER_S;
        if same_aim && (head_there || lately) {
            return None;
        }
        self.now.scan_target_rad = pan_rad;
        self.now.scan_started_s = self.now.now_s;
        Some(ActuatorCommand::Pan { pan_rad })
    }
}
