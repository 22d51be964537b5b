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
use engine::{Decision, EngineEvent, MissionPhase};

impl Mission {
    /// Fills the parts of `next` that changed, and the events of what happened since.
    pub(super) fn publish_into(
        &mut self,
        next: &mut Live,
        version: u64,
        events: &mut Vec<(EventKind, String)>,
    ) {
        let happened: Vec<EngineEvent> = self.engine.drain_events().collect();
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
        next.map_from_odom = engine.localization().map_from_odom();
        if let Some(scan) = &self.last_scan {
            next.scan = Some(scan.clone());
        }
        let (occupancy, view) = grid_layers(engine);
        next.grid = Arc::new(
            next.grid
                .next(*engine.grid().geometry(), occupancy, view, version),
        );
        let trajectory = engine.trajectory();
        let moved = engine.map_moves() != next.trail_seq;
        if moved || trajectory.len() != next.trail.len() {
            next.trail_seq = engine.map_moves();
            next.trail = Arc::new(trajectory.iter().map(|p| [p.x, p.y]).collect());
            next.export.trajectory = Arc::new(trajectory.to_vec());
        }
        next.export.stamp_s = t;
        next.export.phase = engine.phase();
        let goal_exports = export_goals(engine);
        if goal_exports != *next.export.goals {
            next.export.goals = Arc::new(goal_exports);
        }
        if engine.corrections().len() != next.export.corrections.len() {
            next.export.corrections = Arc::new(engine.corrections().to_vec());
        }
        if engine.improvement_visits() != next.export.visits.as_slice() {
            next.export.visits = Arc::new(engine.improvement_visits().to_vec());
        }
        // The latest decision of the engine's own, with the candidates and frontiers it used.
        let latest_decision = happened.iter().rev().find_map(|e| match e {
            EngineEvent::Decided(d) => Some(d),
            _ => None,
        });
        if let Some(decision) = latest_decision {
            next.decision = Some(Arc::new(decision_msg(engine, t, decision)));
        }
        events.extend(happened.iter().filter_map(|e| event_message(engine, e)));
        let path: Vec<[f64; 2]> = engine
            .current_path()
            .map(|p| p.points().iter().map(|q| [q.x, q.y]).collect())
            .unwrap_or_default();
        if path != *next.path {
            next.path = Arc::new(path);
            next.path_seq += 1;
        }
        let goals = engine.goals().len() + engine.improvement_visits().len();
        if moved || goals != next.goals.len() {
            next.goals = Arc::new(crate::snapshot::goal_marks(engine));
        }
        let objects = export_objects(engine.objects());
        if objects != *next.objects {
            next.objects = Arc::new(objects);
            next.objects_seq += 1;
        }
        let marks = crate::foxglove::operator::OperatorMarks::of(engine);
        if marks != *next.operator {
            next.operator = Arc::new(marks);
            next.operator_seq += 1;
        }
        let phase = engine.phase();
        let series_due = t - self.last_series_s >= SERIES_PERIOD_S
            || phase == MissionPhase::Finished && next.series.last().is_none_or(|s| s.t != t);
        // One measurement serves both the figures and the series sample.
        if series_due
            || self
                .last_coverage
                .is_none_or(|at| at.elapsed() >= COVERAGE_PERIOD)
        {
            // Against ground truth, which only the simulator has.
            self.coverage = match self.coverage_truth() {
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

pub(crate) fn decision_msg(engine: &engine::Engine, t: f64, decision: &Decision) -> DecisionMsg {
    let weights = engine.config().weights;
    let goal = decision.goal.and_then(|i| engine.goals().get(i));
    DecisionMsg {
        t,
        seq: decision.number,
        candidates: decision
            .candidates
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
        chosen: decision.chosen,
        goal: goal.map(|g| PoseXy {
            x: g.candidate.pose.x,
            y: g.candidate.pose.y,
            theta: g.candidate.pose.theta,
        }),
        frontiers: decision.frontiers_in_map.clone(),
        tour: decision.tour_in_map.clone(),
    }
}

/// An engine event as the operator's event line, if it is one (track updates are not: the
/// objects layer shows them).
pub(crate) fn event_message(
    engine: &engine::Engine,
    event: &EngineEvent,
) -> Option<(EventKind, String)> {
    let visit_label = |visit: usize| {
        engine
            .improvement_visits()
            .get(visit)
            .map_or_else(String::new, |v| format!(" ({} {})", v.label, v.track))
    };
    let lower = |text: String| text.to_lowercase();
    Some(match event {
        EngineEvent::Decided(_) | EngineEvent::TrackUpdated { .. } => return None,
        // The operator's corrections are logged as the operator's when the mission thread
        // takes them (`mission_thread/corrections.rs`).
        EngineEvent::MapCorrected(_)
        | EngineEvent::TrackRemoved {
            reason: engine::TrackRemoval::Operator,
            ..
        } => return None,
        EngineEvent::GoalReached { goal, .. } => {
            (EventKind::GoalReached, format!("goal {} reached", goal + 1))
        }
        EngineEvent::GoalAbandoned { goal, .. } => (
            EventKind::GoalAbandoned,
            format!("goal {} abandoned", goal + 1),
        ),
        EngineEvent::GoalInvalidated { goal, .. } => (
            EventKind::GoalInvalidated,
            format!("goal {} given up: too close to an obstacle", goal + 1),
        ),
        EngineEvent::AreaBlacklisted { area, .. } => (
            EventKind::AreaBlacklisted,
            format!(
                "no goals within {:.1} m of ({:.2}, {:.2}) any more",
                area.radius_m, area.x, area.y
            ),
        ),
        EngineEvent::PassageClosed { x, y, radius_m, .. } => (
            EventKind::PassageClosed,
            format!(
                "no paths within {radius_m:.2} m of ({x:.2}, {y:.2}) any more: the gap there \
                 closed in front of the robot"
            ),
        ),
        EngineEvent::ZonesChanged {
            keep_out, boundary, ..
        } => (
            EventKind::ZonesChanged,
            format!(
                "zones: {keep_out} keep-out, {} boundary, from the next decision",
                if *boundary { "a" } else { "no" }
            ),
        ),
        EngineEvent::SweepStarted { .. } => (EventKind::SweepStarted, "camera sweep".into()),
        EngineEvent::SweepDone { .. } => (EventKind::SweepDone, "camera sweep done".into()),
        EngineEvent::TrackAdded { id, label, .. } => (
            EventKind::ObjectFound,
            format!("{label} (object {id}) found"),
        ),
        EngineEvent::TrackMerged { kept, merged, .. } => (
            EventKind::ObjectsMerged,
            format!("object {merged} merged into object {kept}"),
        ),
        EngineEvent::TrackRemoved { id, reason, .. } => (
            EventKind::ObjectRemoved,
            lower(format!("object {id} removed ({reason:?})")),
        ),
        EngineEvent::VisitStarted { visit, .. } => (
            EventKind::VisitStarted,
            format!("visit {}{}", visit + 1, visit_label(*visit)),
        ),
        EngineEvent::VisitDone { visit, outcome, .. } => (
            EventKind::VisitDone,
            lower(format!(
                "visit {}{}: {outcome:?}",
                visit + 1,
                visit_label(*visit)
            )),
        ),
        EngineEvent::PhaseChanged { phase, .. } => {
            (EventKind::PhaseChanged, lower(format!("phase: {phase:?}")))
        }
        EngineEvent::LocalizationFailed { failure, .. } => (
            EventKind::LocalizationFailed,
            format!("scan match failed ({failure}): trusting odometry"),
        ),
        EngineEvent::Located {
            pose, hit_fraction, ..
        } => (
            EventKind::Located,
            format!(
                "found on the known map at ({:.2}, {:.2}) m, facing {:.2} rad ({:.0} % of the scan on its walls)",
                pose.x,
                pose.y,
                pose.theta,
                hit_fraction * 100.0
            ),
        ),
        EngineEvent::NotLocated { reason, .. } => (
            EventKind::NotLocated,
            format!("not found on the known map ({reason}): say where the robot is (Set pose)"),
        ),
        EngineEvent::ExplorationEnded { outcome, .. } => (
            EventKind::ExplorationEnded,
            lower(format!("exploration ended: {outcome:?}")),
        ),
        EngineEvent::MissionFinished { outcome, .. } => (
            EventKind::MissionFinished,
            lower(format!("mission finished: {outcome:?}")),
        ),
        other => return super::operator_events::operator_event_message(other),
    })
}
