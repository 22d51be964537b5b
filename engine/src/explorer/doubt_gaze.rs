//! The head while the tour explores: it scans side to side (`sweeping.rs`), except that it
//! rests on an object in doubt within its reach (too few detections to believe, or an
//! ellipse too wide: `ImprovementParams::needs_look`), for a bounded time per object, so that
//! steady images confirm, disprove or narrow it while the robot is there anyway. Otherwise
//! such an object waits for a trip of its own in the improvement phase: on a 1,000 m² floor
//! 52 of 82 trips went to disprove one-off sightings, and seen in passing at the scan's 60°/s
//! a miss weighs little (objects/detection_rate.rs).

use std::collections::{BTreeMap, BTreeSet};

use drivers::{ActuatorCommand, Pose2};

use super::Engine;
use crate::config::{Planner, SweepPolicy};
use crate::map::grid::Occupancy;
use crate::objects::TrackId;

/// Seconds the head rests on one object at most, over the whole exploration: a few steady
/// images at the camera's rate, enough to settle it when it is false, and a true object seen
/// again is no longer in doubt.
const GAZE_BUDGET_S: f64 = 1.5;

/// The head rests only where the floor within the camera's reach is seen already, but for
/// this much: while more is unseen the scan has work, and taking the head from it costs goals
/// later (willow.json's exploration got 8 % longer, and seed 1 timed out, when the head rested
/// wherever a sighting was in reach; with 0.1 m² here the phase's trips came back).
const UNSEEN_AROUND_MAX_M2: f64 = 1.0;
/// Cells sampled for the unseen floor around the robot: every this many in each direction.
const UNSEEN_SAMPLE_STEP: i64 = 3;

/// Which sighting the head rests on, and how long each has had.
#[derive(Debug, Clone, Default)]
pub(super) struct DoubtGaze {
    /// The sighting the head rests on, and since when.
    current: Option<(TrackId, f64)>,
    spent_s: BTreeMap<TrackId, f64>,
}

impl DoubtGaze {
    fn spent_s(&self, id: TrackId, now_s: f64) -> f64 {
        let running = match self.current {
            Some((c, since_s)) if c == id => now_s - since_s,
            _ => 0.0,
        };
        self.spent_s.get(&id).copied().unwrap_or(0.0) + running
    }

    /// The head now rests on `target` (or on none).
    fn rest_on(&mut self, target: Option<TrackId>, now_s: f64) {
        if self.current.map(|c| c.0) == target {
            return;
        }
        if let Some((c, since_s)) = self.current.take() {
            *self.spent_s.entry(c).or_default() += now_s - since_s;
        }
        self.current = target.map(|t| (t, now_s));
    }
}

impl Engine {
    /// The head command while driving to an exploration goal, if any.
    pub(super) fn head_while_exploring(&mut self, pose: &Pose2) -> Option<ActuatorCommand> {
        let config = &self.setup.config;
        let gazes = config.planner == Planner::Tour
            && !config.selection.is_baseline()
            && config.improvement.enabled
            && config.sweep_policy() == SweepPolicy::WhereGaining;
        if !gazes {
            return self.look_while_driving();
        }
        let now_s = self.now.now_s;
        let params = config.improvement;
        let objects = &self.map.objects;
        let gaze = &self.now.doubt_gaze;
        let in_doubt: BTreeSet<TrackId> = objects
            .tracks()
            .iter()
            .filter(|t| {
                params.needs_look(t)
                    && !params.is_disproved(objects.existence_probability(t))
                    && gaze.spent_s(t.id, now_s) < GAZE_BUDGET_S
            })
            .map(|t| t.id)
            .collect();
        let was_resting = gaze.current.is_some();
        let first = gaze.current.map(|c| c.0);
        let target = if in_doubt.is_empty() {
            None
        } else {
            self.nearest_in_view(pose, |id, _| in_doubt.contains(&id), first)
        };
        let target = target.filter(|_| self.unseen_around_m2(pose) <= UNSEEN_AROUND_MAX_M2);
        self.now.doubt_gaze.rest_on(target.map(|t| t.0), now_s);
        match target {
            Some((_, pan_rad)) => self.aim_head(pan_rad),
            // Back to the scan, from where it was heading.
            None if was_resting => {
                self.now.gaze_pan_rad = f64::NAN;
                self.now.scan_started_s = now_s;
                Some(ActuatorCommand::Pan {
                    pan_rad: self.now.scan_target_rad,
                })
            }
            None => self.look_while_driving(),
        }
    }
}

impl Engine {
    /// Free floor the camera has not seen within its reach of `pose`, estimated from a
    /// sample of the cells (a disc of the perception range: the head pans to either side).
    fn unseen_around_m2(&self, pose: &Pose2) -> f64 {
        let grid = &self.map.grid;
        let g = *grid.geometry();
        let reach_m = self.setup.spec.camera.perception_max_m;
        let reach_cells = (reach_m / g.resolution_m).ceil() as i64;
        let center = g.cell_of(pose.position());
        let step = UNSEEN_SAMPLE_STEP;
        let mut unseen = 0usize;
        for dy in (-reach_cells..=reach_cells).step_by(step as usize) {
            for dx in (-reach_cells..=reach_cells).step_by(step as usize) {
                if dx * dx + dy * dy > reach_cells * reach_cells {
                    continue;
                }
                let Some(i) = g.index([center[0] + dx, center[1] + dy]) else {
                    continue;
                };
                if grid.state_at_index(i) == Occupancy::Free && !self.map.view.is_seen_index(i) {
                    unseen += 1;
                }
            }
        }
        let cell_m2 = g.resolution_m * g.resolution_m;
        unseen as f64 * (step * step) as f64 * cell_m2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_counts_each_rest_and_the_one_running() {
        let mut gaze = DoubtGaze::default();
        let (a, b): (TrackId, TrackId) = (1, 2);
        gaze.rest_on(Some(a), 10.0);
        assert!((gaze.spent_s(a, 10.5) - 0.5).abs() < 1e-12);
        gaze.rest_on(Some(b), 11.0);
        gaze.rest_on(None, 11.25);
        gaze.rest_on(Some(a), 20.0);
        assert!((gaze.spent_s(a, 20.25) - 1.25).abs() < 1e-12);
        assert!((gaze.spent_s(b, 30.0) - 0.25).abs() < 1e-12);
    }
}
