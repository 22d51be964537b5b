//! Detections, and the uncertainty-reduction phase after exploration (paper, section 4):
//! go to the closest viewing position of an uncertain object, look, and keep the object
//! (its filter updated by what the camera saw) or remove it if the images disprove it. The
//! stop itself is `looking.rs`, the drive's head `gazing.rs`.

use drivers::{ActuatorCommand, Detections, Pose2};
use serde::Serialize;

use super::{
    Engine, EngineEvent, ExplorationEnd, Navigation, Outcome, Purpose, State, TrackRemoval,
};
use crate::config::Planner;
use crate::decision::improve::{closest_viewing_pose, ViewingMap, ViewingPose};
use crate::objects::{Track, TrackId};
use crate::planning::follower::Follower;

/// What one visit found.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VisitOutcome {
    Pending,
    /// Detected again: the filter was updated.
    Confirmed,
    /// Disproved by the images (`ImprovementParams::is_disproved`): removed from the map.
    Removed,
    /// Expected in the images, not detected, and not disproved either: left (for another
    /// trip while it has visits left; dropped at the end with too few detections).
    Undecided,
    /// Not detected, but the camera could not have seen it (out of view or occluded).
    NotVisible,
    /// The viewing position could not be reached.
    Unreachable,
}

/// Tracks the improvement phase removed without a visit of their own.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ImprovementCounts {
    /// Disproved by earlier images (see `ImprovementParams::is_disproved`).
    pub pruned: u32,
    /// Still unconfirmed at the end of the phase.
    pub unconfirmed: u32,
}

/// One trip of the improvement phase.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImprovementVisit {
    pub decided_at_s: f64,
    pub track: TrackId,
    pub label: String,
    pub pose: Pose2,
    pub travel_m: f64,
    /// The object's 95 % semi-major axis when the visit was decided, and after it.
    pub semi_major_before_m: f64,
    pub semi_major_after_m: Option<f64>,
    pub outcome: VisitOutcome,
}

impl Engine {
    pub(super) fn observe_detections(&mut self, frame: &Detections) {
        // The drive home at the end adds nothing to the object map: the improvement phase
        // that would confirm or drop a new sighting is over (`homing.rs`).
        if self.operator.work_outcome.is_some() {
            return;
        }
        // The image's pose in the map, and its uncertainty added to every measurement's.
        let frame = Detections {
            pose_in_odom: self.map.localizer.pose_in_map(&frame.pose_in_odom),
            ..frame.clone()
        };
        let frame = &frame;
        let outcome = self.map.objects.integrate_with_pose_covariance(
            frame,
            &self.map.localizer.covariance(),
            &self.map.localizer.map_frame_covariance(),
            &self.map.grid,
            &self.setup.spec.camera,
        );
        self.push_track_events(&outcome);
        if let State::Looking(look) = &mut self.state {
            look.observe(frame.stamp_s, &outcome, &mut self.record.visits);
        }
    }

    /// Exploration is over: on to the improvement phase, or done.
    pub(super) fn end_exploration(
        &mut self,
        outcome: Outcome,
        pose: &Pose2,
    ) -> (State, Vec<ActuatorCommand>) {
        self.record.exploration_end = Some(ExplorationEnd {
            outcome,
            t_s: self.now.now_s,
        });
        self.record.tracks_at_exploration_end = self.map.objects.tracks().to_vec();
        self.events.push(EngineEvent::ExplorationEnded {
            t_s: self.now.now_s,
            outcome,
        });
        self.scratch.last_candidates.clear();
        if !self.setup.config.improvement.enabled {
            return self.finish(outcome);
        }
        let (state, mut commands) = self.improve_next(pose);
        commands.insert(0, ActuatorCommand::Pan { pan_rad: 0.0 });
        (state, commands)
    }

    /// Goes to the closest viewing position of any uncertain object; finishes when none is
    /// left (or none can be reached).
    pub(super) fn improve_next(&mut self, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        let outcome = self
            .record
            .exploration_end
            .map_or(Outcome::Complete, |e| e.outcome);
        let params = self.setup.config.improvement;
        let disproved: Vec<TrackId> = self
            .map
            .objects
            .tracks()
            .iter()
            .filter(|t| params.is_disproved(self.map.objects.existence_probability(t)))
            .map(|t| t.id)
            .collect();
        for id in disproved {
            self.remove_track(id, TrackRemoval::Disproved);
            self.record.improvement_counts.pruned += 1;
        }
        // What exploration found gets a trip of its own; an object first seen since only once
        // it is more likely an object than not (a second detection): the phase's own images
        // hold false detections at the recogniser's rate, which would otherwise keep it going
        // for ever, but its drives also pass objects exploration never saw (`vision` stops
        // early). The others are still looked at on the way and from the stops, and need
        // `min_hits` at the end like every other.
        let found_by_s = self.record.exploration_end.map_or(f64::INFINITY, |e| e.t_s);
        let objects = &self.map.objects;
        let worth_a_trip =
            |t: &Track| t.first_seen_s <= found_by_s || objects.existence_probability(t) >= 0.5;
        let uncertain: Vec<TrackId> = objects
            .tracks()
            .iter()
            .filter(|t| worth_a_trip(t) && params.is_uncertain(t))
            .map(|t| t.id)
            .collect();
        if uncertain.is_empty() {
            return self.finish_improvement(outcome);
        }
        self.prepare_travel(pose);
        let mut views: Vec<(TrackId, ViewingPose)> = Vec::new();
        for id in uncertain {
            let Some(track) = self.map.objects.get(id) else {
                continue;
            };
            let map = ViewingMap {
                grid: &self.map.grid,
                costmap: &self.scratch.costmap,
                travel: &self.scratch.travel,
            };
            match closest_viewing_pose(track, &params, &self.setup.spec.camera, map) {
                Some(v) => views.push((id, v)),
                None => {
                    // Nowhere to look from: do not try again.
                    if let Some(visit) = self.open_visit(id, *pose, 0.0) {
                        if let Some(t) = self.map.objects.get_mut(id) {
                            t.visits = params.max_visits;
                        }
                        self.close_visit(visit, VisitOutcome::Unreachable);
                    }
                }
            }
        }
        // The closest (the first of equals, in track order): the paper's choice, and the
        // tour's where it has no tour to follow.
        let closest = (0..views.len()).reduce(|b, k| {
            if views[k].1.travel_m < views[b].1.travel_m {
                k
            } else {
                b
            }
        });
        let next = if self.setup.config.planner == Planner::Tour {
            let poses: Vec<ViewingPose> = views.iter().map(|(_, v)| *v).collect();
            self.first_on_visit_tour(pose, &poses).or(closest)
        } else {
            closest
        };
        let Some((id, view)) = next.and_then(|k| views.get(k).copied()) else {
            return self.finish_improvement(outcome);
        };
        let Some(cells) = self.scratch.travel.path_to(view.pose.position()) else {
            return self.finish_improvement(outcome);
        };
        let Some(visit) = self.open_visit(id, view.pose, view.travel_m) else {
            return self.finish_improvement(outcome);
        };
        if let Some(track) = self.map.objects.get_mut(id) {
            track.visits += 1;
        }
        self.events.push(EngineEvent::VisitStarted {
            t_s: self.now.now_s,
            visit,
        });
        let path = self.path_along(&cells, view.pose.position());
        let nav = Navigation {
            best_remaining_m: path.length_m(),
            follower: Follower::new(self.setup.follower_params, path, view.pose.theta),
            purpose: Purpose::Improve(visit),
            heading_rad: view.pose.theta,
            last_progress_s: self.now.now_s,
            blocked_since_s: None,
            backing_until_s: None,
            precise_until_s: f64::NEG_INFINITY,
        };
        self.navigate(nav, pose)
    }

    /// Records a visit to `id`'s object from `pose`, `travel_m` away, as the object stands
    /// now (pending); its index, or `None` if the object is gone.
    pub(super) fn open_visit(&mut self, id: TrackId, pose: Pose2, travel_m: f64) -> Option<usize> {
        let track = self.map.objects.get(id)?;
        self.record.visits.push(ImprovementVisit {
            decided_at_s: self.now.now_s,
            track: id,
            label: track.label.clone(),
            pose,
            travel_m,
            semi_major_before_m: track.map_ellipse().semi_major_m,
            semi_major_after_m: None,
            outcome: VisitOutcome::Pending,
        });
        Some(self.record.visits.len() - 1)
    }

    fn finish_improvement(&mut self, outcome: Outcome) -> (State, Vec<ActuatorCommand>) {
        if self.setup.config.improvement.drop_unconfirmed {
            let min_hits = self.setup.config.improvement.min_hits;
            let unconfirmed: Vec<TrackId> = self
                .map
                .objects
                .tracks()
                .iter()
                .filter(|t| t.hits < min_hits && !t.confirmed)
                .map(|t| t.id)
                .collect();
            for id in unconfirmed {
                self.remove_track(id, TrackRemoval::Unconfirmed);
                self.record.improvement_counts.unconfirmed += 1;
            }
        }
        self.finish(outcome)
    }

    pub(super) fn remove_track(&mut self, id: TrackId, reason: TrackRemoval) {
        if self.map.objects.remove(id).is_some() {
            self.events.push(EngineEvent::TrackRemoved {
                t_s: self.now.now_s,
                id,
                reason,
            });
        }
    }

    /// A detection frame's effect on the tracks, as events.
    fn push_track_events(&mut self, outcome: &crate::objects::FrameOutcome) {
        let t_s = self.now.now_s;
        for &id in &outcome.detected {
            self.events.push(EngineEvent::TrackUpdated { t_s, id });
        }
        for &id in &outcome.created {
            // A track created and merged away in the same frame was never there: its
            // detection updated the track it merged into.
            if let Some(track) = self.map.objects.get(id) {
                let label = track.label.clone();
                self.events.push(EngineEvent::TrackAdded { t_s, id, label });
            }
        }
        for &(kept, merged) in &outcome.merged {
            let event = if outcome.created.contains(&merged) {
                EngineEvent::TrackUpdated { t_s, id: kept }
            } else {
                EngineEvent::TrackMerged { t_s, kept, merged }
            };
            self.events.push(event);
        }
    }
}
