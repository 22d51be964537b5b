//! The improvement phase's stop at a viewing position: the head on the visit's object, then
//! on each other object the camera can see from there that has too few detections to be sure
//! of, so that one stop settles several one-off sightings instead of a drive to each.
//!
//! Each object is looked at until it is detected (confirmed), its misses disprove it
//! (`ImprovementParams::is_disproved`, weighed by the recogniser's measured rate), or
//! `look_images` images have come. An object goes on evidence only (the paper's rule,
//! expected in an image and never detected, removed real objects looked at from a pose that
//! did not show them); one the images neither confirm nor disprove is left (`Undecided`).

use drivers::{ActuatorCommand, Pose2, VelocityCommand};

use super::gazing::HeadReach;
use super::{events, Engine, EngineEvent, ImprovementVisit, State, TrackRemoval, VisitOutcome};
use crate::objects::sight::bearing_and_range;
use crate::objects::{FrameOutcome, TrackId};

/// Other objects looked at from one stop, at most: bounds the stop's time.
const MAX_OTHER_OBJECTS: usize = 6;
/// Looks at an object from other objects' stops, at most: one that leaves it undecided
/// (a poor view) does not use up its own trips, so this bounds the time spent on it.
const MAX_PASSING_LOOKS: u32 = 2;

/// Standing at a viewing position, the head on one object after another.
#[derive(Debug, Clone)]
pub(super) struct Look {
    /// The visits looked at from here, in the order the head takes them (the trip's own
    /// first); `current` is the one under way.
    visits: Vec<usize>,
    current: usize,
    target: TargetLook,
}

impl Look {
    /// The visit under way from this stop.
    pub(super) fn current_visit(&self) -> Option<usize> {
        self.visits.get(self.current).copied()
    }
}

/// The look at one object.
#[derive(Debug, Clone, Copy)]
struct TargetLook {
    pan_target_rad: f64,
    started_s: f64,
    /// When the head reached its target; images before that do not count.
    settled_s: Option<f64>,
    images: u32,
    /// Images in which the object should have been seen.
    expected: u32,
    detected: bool,
}

impl Look {
    /// What one detection frame showed of the object under the head.
    pub(super) fn observe(
        &mut self,
        stamp_s: f64,
        outcome: &FrameOutcome,
        visits: &mut [ImprovementVisit],
    ) {
        let Some(visit) = self
            .visits
            .get(self.current)
            .and_then(|&v| visits.get_mut(v))
        else {
            return;
        };
        let look = &mut self.target;
        if look.settled_s.is_none_or(|settled_s| stamp_s < settled_s) {
            return;
        }
        look.images += 1;
        look.detected |= outcome.detected.contains(&visit.track);
        if outcome.missed.contains(&visit.track) {
            look.expected += 1;
        }
        // A merge may have folded the object into an older track: follow it.
        if let Some(&(kept, _)) = outcome.merged.iter().find(|(_, gone)| *gone == visit.track) {
            visit.track = kept;
            look.detected |= outcome.detected.contains(&kept);
        }
    }
}

impl Engine {
    /// At the viewing position of `visits[visit]`: stop, choose the other objects to look at
    /// from here, and turn the head onto the first.
    pub(super) fn start_look(
        &mut self,
        visit: usize,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        let primary = self.record.visits[visit].track;
        let mut visits = vec![visit];
        if self.map.objects.get(primary).is_some() {
            visits.extend(self.other_objects_in_view(primary, pose));
        }
        let look = Look {
            visits,
            current: 0,
            target: self.target_look(0.0),
        };
        self.aim(look, pose)
    }

    fn target_look(&self, pan_target_rad: f64) -> TargetLook {
        TargetLook {
            pan_target_rad,
            started_s: self.now.now_s,
            settled_s: None,
            images: 0,
            expected: 0,
            detected: false,
        }
    }

    /// Turns the head onto the current object, skipping those gone meanwhile (merged away or
    /// removed); on to the next visit when none is left.
    fn aim(&mut self, mut look: Look, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        while let Some(&visit) = look.visits.get(look.current) {
            let target = self.record.visits[visit].track;
            if let Some(track) = self.map.objects.get(target) {
                let (bearing, _) = bearing_and_range(pose, 0.0, track.mean());
                let camera = &self.setup.spec.camera;
                let pan_rad = bearing.clamp(camera.pan_min_rad, camera.pan_max_rad);
                look.target = self.target_look(pan_rad);
                return (
                    State::Looking(look),
                    vec![
                        ActuatorCommand::Velocity(VelocityCommand::STOP),
                        ActuatorCommand::Pan { pan_rad },
                    ],
                );
            }
            self.close_visit(visit, VisitOutcome::NotVisible);
            look.current += 1;
        }
        let (state, mut commands) = self.improve_next(pose);
        commands.insert(0, ActuatorCommand::Pan { pan_rad: 0.0 });
        (state, commands)
    }

    pub(super) fn look(&mut self, mut look: Look, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        let params = self.setup.config.improvement;
        let t = &mut look.target;
        if t.settled_s.is_none() && (self.now.pan_rad - t.pan_target_rad).abs() < 0.02 {
            t.settled_s = Some(self.now.now_s);
        }
        let t = look.target;
        let Some(&visit) = look.visits.get(look.current) else {
            return self.aim(look, pose);
        };
        let own = look.current == 0;
        let target = self.record.visits[visit].track;
        let track = self.map.objects.get(target);
        let disproved = !t.detected
            && track.is_some_and(|track| {
                params.is_disproved(self.map.objects.existence_probability(track))
            });
        // Another object's question is whether it is there: answered once it is confirmed.
        let answered =
            !own && t.detected && track.is_some_and(|track| track.hits >= params.min_hits);
        let timed_out = self.now.now_s - t.started_s > params.look_timeout_s;
        if !(disproved || answered || timed_out || t.images >= params.look_images) {
            return (
                State::Looking(look),
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
            );
        }
        let outcome = if t.detected {
            VisitOutcome::Confirmed
        } else if disproved {
            VisitOutcome::Removed
        } else if t.expected == 0 {
            VisitOutcome::NotVisible
        } else {
            VisitOutcome::Undecided
        };
        if !own && outcome == VisitOutcome::Confirmed {
            if let Some(track) = self.map.objects.get_mut(target) {
                track.visits += 1;
            }
        }
        self.close_visit(visit, outcome);
        if outcome == VisitOutcome::Removed {
            self.remove_track(target, TrackRemoval::NotSeenOnVisit);
        }
        look.current += 1;
        self.aim(look, pose)
    }

    /// Records how `visits[visit]` ended, with its object's ellipse now (none if it goes or
    /// was never looked at), and tells it.
    pub(super) fn close_visit(&mut self, visit: usize, outcome: VisitOutcome) {
        let target = self.record.visits[visit].track;
        let semi_major_m = self
            .map
            .objects
            .get(target)
            .filter(|_| !matches!(outcome, VisitOutcome::Removed | VisitOutcome::Unreachable))
            .map(|t| t.map_ellipse().semi_major_m);
        let v = &mut self.record.visits[visit];
        v.outcome = outcome;
        v.semi_major_after_m = semi_major_m;
        let event = events::visit_done(self.now.now_s, visit, v);
        self.events.push(event);
    }

    /// The objects other than `primary` that still want a look to be believed (fewer than
    /// `min_hits` detections, visits left) and that the camera can see from `pose` by turning
    /// the head: within the perception band, within the head's reach, in line of sight on the
    /// map. Each becomes a visit of its own, in the order a turning head meets them (nearest
    /// turn first, from the trip's own object on).
    fn other_objects_in_view(&mut self, primary: TrackId, pose: &Pose2) -> Vec<usize> {
        let Some(primary_track) = self.map.objects.get(primary) else {
            return Vec::new();
        };
        let mut pan_rad = bearing_and_range(pose, 0.0, primary_track.mean()).0;
        let mut candidates = self.others_in_reach(primary, pose);
        let mut chosen = Vec::new();
        while chosen.len() < MAX_OTHER_OBJECTS && !candidates.is_empty() {
            // The nearest turn from where the head is; ties go to the older track.
            let Some(next) = (0..candidates.len()).min_by(|&a, &b| {
                let turn = |i: usize| (candidates[i].1 - pan_rad).abs();
                turn(a)
                    .total_cmp(&turn(b))
                    .then(candidates[a].0.cmp(&candidates[b].0))
            }) else {
                break;
            };
            let (id, bearing) = candidates.swap_remove(next);
            pan_rad = bearing;
            let Some(visit) = self.open_visit(id, *pose, 0.0) else {
                continue;
            };
            // Counted against the object's own trips only if the look decides it (below).
            *self.record.passing_looks.entry(id).or_default() += 1;
            self.events.push(EngineEvent::VisitStarted {
                t_s: self.now.now_s,
                visit,
            });
            chosen.push(visit);
        }
        chosen
    }

    /// The objects a stop at `pose` for `primary` would look at as well (see
    /// [`Self::other_objects_in_view`]), with the pan to each, in track order.
    fn others_in_reach(&self, primary: TrackId, pose: &Pose2) -> Vec<(TrackId, f64)> {
        let params = self.setup.config.improvement;
        let reach = HeadReach::of(&self.setup.spec.camera);
        self.map
            .objects
            .tracks()
            .iter()
            .filter(|t| {
                t.id != primary
                    && t.hits < params.min_hits
                    && t.visits < params.max_visits
                    && self.record.passing_looks.get(&t.id).copied().unwrap_or(0)
                        < MAX_PASSING_LOOKS
            })
            .filter_map(|t| {
                let (bearing, _) = reach.pan_to(pose, t.mean())?;
                HeadReach::sees(&self.map.grid, pose, t.mean()).then_some((t.id, bearing))
            })
            .collect()
    }
}
