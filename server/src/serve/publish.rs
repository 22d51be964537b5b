//! What the mission thread publishes about a mission at each tick: the parts of [`Live`] that
//! changed, and the events of what happened since the last publication.

use std::sync::Arc;
use std::time::Instant;

use super::live::Live;
use super::messages::{CandidateMsg, DecisionMsg, EventKind, PoseMsg, PoseXy};
use super::mission_thread::{COVERAGE_PERIOD, SERIES_PERIOD_S};
use super::served::{known_coverage, Mission};
use crate::export::semantic_map::{export_goals, export_objects, grid_layers};
use crate::runner::{coverage, SeriesSample};
use engine::{GoalOutcome, MissionPhase};

impl Mission {
    /// Fills the parts of `next` that changed, and the events of what happened since.
    pub(super) fn publish_into(
        &mut self,
        next: &mut Live,
        version: u64,
        events: &mut Vec<(EventKind, String)>,
    ) {
        let engine = &self.engine;
        let t = self.drive.time_s();
        if let Some(p) = engine.pose() {
            next.pose = Some(PoseMsg {
                t,
                x: p.x,
                y: p.y,
                theta: p.theta,
                pan_rad: self.drive.pan_rad(),
            });
        }
        let (occupancy, view) = grid_layers(engine);
        next.grid = Arc::new(
            next.grid
                .next(*engine.grid().geometry(), occupancy, view, version),
        );
        let trajectory = engine.trajectory();
        if trajectory.len() != next.trail.len() {
            next.trail = Arc::new(trajectory.iter().map(|p| [p.x, p.y]).collect());
            next.export.trajectory = Arc::new(trajectory.to_vec());
        }
        next.export.stamp_s = t;
        next.export.phase = engine.phase();
        let goal_exports = export_goals(engine);
        if goal_exports != *next.export.goals {
            next.export.goals = Arc::new(goal_exports);
        }
        if engine.improvement_visits() != next.export.visits.as_slice() {
            next.export.visits = Arc::new(engine.improvement_visits().to_vec());
        }
        let decisions = engine.stats().decisions;
        if decisions != self.decisions_published {
            self.decisions_published = decisions;
            next.decision = Some(Arc::new(decision_msg(engine, t, decisions)));
        }
        let path: Vec<[f64; 2]> = engine
            .current_path()
            .map(|p| p.points().iter().map(|q| [q.x, q.y]).collect())
            .unwrap_or_default();
        if path != *next.path {
            next.path = Arc::new(path);
            next.path_seq += 1;
        }
        // Goals and objects that changed since the last publication become events.
        for (i, goal) in engine.goals().iter().enumerate() {
            let before = self.goal_outcomes.get(i).copied();
            if before != Some(goal.outcome) {
                match goal.outcome {
                    GoalOutcome::Reached => {
                        events.push((EventKind::GoalReached, format!("goal {} reached", i + 1)))
                    }
                    GoalOutcome::Abandoned => events.push((
                        EventKind::GoalAbandoned,
                        format!("goal {} abandoned", i + 1),
                    )),
                    _ => {}
                }
            }
        }
        self.goal_outcomes = engine.goals().iter().map(|g| g.outcome).collect();
        let goals = engine.goals().len() + engine.improvement_visits().len();
        if goals != next.goals.len() {
            next.goals = Arc::new(crate::snapshot::goal_marks(engine));
        }
        let tracks = engine.objects().tracks();
        let ids: Vec<u64> = tracks.iter().map(|t| t.id).collect();
        for t in tracks.iter().filter(|t| !self.track_ids.contains(&t.id)) {
            events.push((
                EventKind::ObjectFound,
                format!("{} (object {}) found", t.label, t.id),
            ));
        }
        for id in self.track_ids.iter().filter(|id| !ids.contains(id)) {
            events.push((EventKind::ObjectRemoved, format!("object {id} removed")));
        }
        self.track_ids = ids;
        // One event per run of failed scan matches.
        let localizer = engine.localization();
        for event in localizer
            .events()
            .iter()
            .skip(self.localization_events_published)
        {
            events.push((
                EventKind::LocalizationFailed,
                format!("scan match failed ({}): trusting odometry", event.failure),
            ));
        }
        self.localization_events_published = localizer.events().len();
        let objects = export_objects(tracks);
        if objects != *next.objects {
            next.objects = Arc::new(objects);
            next.objects_seq += 1;
        }
        let phase = engine.phase();
        if phase != self.phase {
            self.phase = phase;
            events.push((
                EventKind::PhaseChanged,
                format!("phase: {phase:?}").to_lowercase(),
            ));
            if phase == MissionPhase::Finished {
                events.push((
                    EventKind::MissionFinished,
                    format!("mission finished: {:?}", engine.outcome()).to_lowercase(),
                ));
            }
        }
        let series_due = t - self.last_series_s >= SERIES_PERIOD_S
            || phase == MissionPhase::Finished && next.series.last().is_none_or(|s| s.t != t);
        // One measurement serves both the figures and the series sample.
        if series_due
            || self
                .last_coverage
                .is_none_or(|at| at.elapsed() >= COVERAGE_PERIOD)
        {
            // Against ground truth, which only the simulator has.
            self.coverage = match self.drive.truth() {
                Some(truth) => {
                    let c = coverage::measure(truth, engine.grid(), engine.view_map());
                    (Some(c.laser), Some(c.camera))
                }
                None => (None, None),
            };
            self.last_coverage = Some(Instant::now());
        }
        if series_due {
            self.last_series_s = t;
            let mut series = (*next.series).clone();
            series.push(SeriesSample {
                t,
                distance_m: self.drive.distance_m(),
                // A real robot has no ground truth: the engine's own estimate stands in.
                laser_coverage: self.coverage.0.unwrap_or(0.0),
                camera_coverage: self.coverage.1.unwrap_or_else(|| known_coverage(engine)),
            });
            next.series = Arc::new(series);
        }
    }
}

fn decision_msg(engine: &engine::Engine, t: f64, seq: u64) -> DecisionMsg {
    let candidates = engine.last_candidates();
    let goal = engine
        .goals()
        .last()
        .filter(|g| g.decided_at_s >= t - 1e-9 || engine.current_path().is_some());
    let chosen = goal.and_then(|g| candidates.iter().position(|c| c.pose == g.candidate.pose));
    let weights = engine.config().weights;
    let grid = engine.grid();
    let g = *grid.geometry();
    let frontiers =
        engine::decision::frontier::find_frontiers(grid, engine.config().min_frontier_cells)
            .regions
            .iter()
            .map(|r| {
                r.cells
                    .iter()
                    .map(|&i| {
                        let c = g.center_of(g.cell_at(i));
                        [c.x, c.y]
                    })
                    .collect()
            })
            .collect();
    DecisionMsg {
        t,
        seq,
        candidates: candidates
            .iter()
            .map(|c| CandidateMsg {
                x: c.pose.x,
                y: c.pose.y,
                theta: c.pose.theta,
                s_obj: c.s_obj,
                s_map: c.s_map,
                s_dist: c.s_dist,
                score: c.score,
                dominant: c.dominant(&weights),
                source: c.source,
            })
            .collect(),
        chosen,
        goal: goal.map(|g| PoseXy {
            x: g.candidate.pose.x,
            y: g.candidate.pose.y,
            theta: g.candidate.pose.theta,
        }),
        frontiers,
    }
}
