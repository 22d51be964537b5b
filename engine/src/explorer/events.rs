//! What happened inside the engine, in order: the server's publication, the headless
//! runner's result and the recorder read these instead of diffing the engine's state.
//!
//! The queue is bounded: a caller that never drains (a benchmark) loses the oldest events,
//! counted, and the engine never grows without bound.

use std::collections::VecDeque;

use serde::Serialize;

use super::{GoalKind, ImprovementVisit, MissionPhase, Outcome, VisitOutcome};
use crate::decision::scoring::Candidate;
use crate::localization::MatchFailure;
use crate::objects::TrackId;
use crate::planning::blacklist::BlacklistedArea;

/// Events kept until drained: many minutes of a busy mission between two drains.
pub const MAX_PENDING_EVENTS: usize = 16_384;

/// One thing the engine did or decided, stamped with the engine's time (the frames' stamps).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EngineEvent {
    /// A decision was made: every candidate scored, and the goal chosen if any.
    Decided(Box<Decision>),
    /// `goals[goal]` was reached.
    GoalReached {
        t_s: f64,
        goal: usize,
    },
    /// `goals[goal]` was given up (no path, no progress); its area is blacklisted.
    GoalAbandoned {
        t_s: f64,
        goal: usize,
    },
    /// `goals[goal]` turned out to lie too close to an obstacle.
    GoalInvalidated {
        t_s: f64,
        goal: usize,
    },
    /// No goal may be placed in this area any more.
    AreaBlacklisted {
        t_s: f64,
        area: BlacklistedArea,
    },
    /// No path may cross this disc any more, whatever the map shows: a gap there closed in
    /// front of the robot (planning/keepout.rs).
    PassageClosed {
        t_s: f64,
        x: f64,
        y: f64,
        radius_m: f64,
    },
    /// The operator's zones changed (map/zones.rs): this many keep-outs, and a boundary or
    /// not, in effect from the next decision.
    ZonesChanged {
        t_s: f64,
        keep_out: usize,
        boundary: bool,
    },
    /// The camera pans over its range at a reached goal.
    SweepStarted {
        t_s: f64,
    },
    SweepDone {
        t_s: f64,
    },
    /// A detection no track explained started a track.
    TrackAdded {
        t_s: f64,
        id: TrackId,
        label: String,
    },
    /// A detection refined a track.
    TrackUpdated {
        t_s: f64,
        id: TrackId,
    },
    /// Two tracks of one object were fused: `merged` is gone, `kept` holds both.
    TrackMerged {
        t_s: f64,
        kept: TrackId,
        merged: TrackId,
    },
    /// A track was deleted as a false detection.
    TrackRemoved {
        t_s: f64,
        id: TrackId,
        reason: TrackRemoval,
    },
    /// A viewing position of the improvement phase was set off for (`visits[visit]`).
    VisitStarted {
        t_s: f64,
        visit: usize,
    },
    /// The improvement phase's visit ended.
    VisitDone {
        t_s: f64,
        visit: usize,
        outcome: VisitOutcome,
    },
    PhaseChanged {
        t_s: f64,
        phase: MissionPhase,
    },
    /// A run of failed scan matches began: odometry alone is trusted until a match succeeds.
    LocalizationFailed {
        t_s: f64,
        failure: MatchFailure,
    },
    /// The mission's first scan was found on its known map (`locating.rs`): the robot stands
    /// at `pose`, `hit_fraction` of the scan on the map's walls.
    Located {
        t_s: f64,
        pose: drivers::Pose2,
        hit_fraction: f64,
    },
    /// The first scan fits no place on the known map, or two: the robot stands still until
    /// the operator says where it is (`Engine::set_pose_in_map`).
    NotLocated {
        t_s: f64,
        reason: String,
    },
    /// Exploration ended (the improvement phase may follow).
    ExplorationEnded {
        t_s: f64,
        outcome: Outcome,
    },
    MissionFinished {
        t_s: f64,
        outcome: Outcome,
    },
    /// `goals[goal]` was given up for the operator's goal.
    GoalInterrupted {
        t_s: f64,
        goal: usize,
    },
    /// The operator's goal was set: exploration waits.
    OperatorGoalSet {
        t_s: f64,
        goal_kind: GoalKind,
        x: f64,
        y: f64,
        theta: Option<f64>,
    },
    /// The robot reached the operator's goal, `error_m` from it (as the engine estimates).
    OperatorGoalReached {
        t_s: f64,
        goal_kind: GoalKind,
        error_m: f64,
    },
    /// The operator's goal was given up on the way, `error_m` short of it.
    OperatorGoalFailed {
        t_s: f64,
        goal_kind: GoalKind,
        error_m: f64,
    },
    OperatorGoalCancelled {
        t_s: f64,
    },
    /// The operator's goal was cleared: the mission decides again.
    ExplorationResumed {
        t_s: f64,
    },
    /// The operator set the dock the robot returns to.
    HomeSet {
        t_s: f64,
        x: f64,
        y: f64,
        theta: f64,
    },
    /// The mission's work is done (`outcome`): the robot drives home.
    ReturningHome {
        t_s: f64,
        outcome: Outcome,
    },
    /// Home could not be set off for at the end; the mission finishes where the robot is.
    ReturnRefused {
        t_s: f64,
        reason: String,
    },
    /// The operator corrected the map (`corrections.rs`); a deletion is also a
    /// `TrackRemoved` with [`TrackRemoval::Operator`].
    MapCorrected(Box<super::CorrectionRecord>),
}

/// Why a track was deleted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TrackRemoval {
    /// Seen too rarely for how often it should have been (before a visit).
    Disproved,
    /// Looked at from its viewing position and not there.
    NotSeenOnVisit,
    /// Too few sightings when the mission ended.
    Unconfirmed,
    /// Deleted by the operator.
    Operator,
}

/// One decision as the engine made it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decision {
    pub t_s: f64,
    /// 1 for the mission's first decision (`EngineStats::decisions` once it is made).
    pub number: u64,
    /// Every candidate scored, in the order scored.
    pub candidates: Vec<Candidate>,
    /// Index in `candidates` of the chosen one, if any was.
    pub chosen: Option<usize>,
    /// Index in the engine's goals of the goal set, if the decision set one.
    pub goal: Option<usize>,
    /// The frontier regions the decision used, as the centres of their cells (metres, map).
    pub frontiers_in_map: Vec<Vec<[f64; 2]>>,
    /// The global tour as the decision left it (`Planner::Tour`): the centroids of its
    /// regions in the order it visits them (metres, map); empty for the paper's planner.
    pub tour_in_map: Vec<[f64; 2]>,
}

/// The engine's bounded, ordered event queue.
#[derive(Debug, Clone, Default)]
pub struct EventQueue {
    pending: VecDeque<EngineEvent>,
    dropped: u64,
}

impl EventQueue {
    pub fn push(&mut self, event: EngineEvent) {
        if self.pending.len() >= MAX_PENDING_EVENTS {
            self.pending.pop_front();
            self.dropped += 1;
        }
        self.pending.push_back(event);
    }

    /// The latest event, to complete it (a decision's goal is set just after it).
    pub(super) fn last_mut(&mut self) -> Option<&mut EngineEvent> {
        self.pending.back_mut()
    }

    /// Events since the last drain, oldest first.
    pub fn pending(&self) -> impl Iterator<Item = &EngineEvent> {
        self.pending.iter()
    }

    pub fn len(&self) -> usize {
        self.pending.len()
    }

    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }

    pub fn drain(&mut self) -> impl Iterator<Item = EngineEvent> + '_ {
        self.pending.drain(..)
    }

    /// Events lost because nobody drained the queue in time.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// A visit's end as an event.
pub(super) fn visit_done(t_s: f64, visit: usize, v: &ImprovementVisit) -> EngineEvent {
    EngineEvent::VisitDone {
        t_s,
        visit,
        outcome: v.outcome,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_queue_drops_the_oldest_and_counts() {
        let mut q = EventQueue::default();
        for i in 0..MAX_PENDING_EVENTS + 3 {
            q.push(EngineEvent::SweepStarted { t_s: i as f64 });
        }
        assert_eq!(q.len(), MAX_PENDING_EVENTS);
        assert_eq!(q.dropped(), 3);
        assert_eq!(
            q.pending().next(),
            Some(&EngineEvent::SweepStarted { t_s: 3.0 })
        );
        assert_eq!(q.drain().count(), MAX_PENDING_EVENTS);
        assert!(q.is_empty());
    }
}
