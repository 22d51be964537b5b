//! The engine's events about the operator's goal and home, as event lines. The operator's
//! own commands (go to, cancel, resume, set home) are logged by the mission thread as the
//! operator's when it takes them (`mission_thread/operator.rs`), so the engine's echo of
//! them is not repeated here.

use engine::{EngineEvent, GoalKind};

use super::messages::EventKind;

fn what(kind: GoalKind) -> &'static str {
    match kind {
        GoalKind::Point => "the operator's goal",
        GoalKind::Home | GoalKind::HomeAtEnd => "home",
    }
}

pub(crate) fn operator_event_message(event: &EngineEvent) -> Option<(EventKind, String)> {
    Some(match event {
        EngineEvent::OperatorGoalReached {
            goal_kind, error_m, ..
        } => (
            EventKind::OperatorGoalReached,
            format!("{} reached ({error_m:.2} m off)", what(*goal_kind)),
        ),
        EngineEvent::OperatorGoalFailed {
            goal_kind, error_m, ..
        } => (
            EventKind::OperatorGoalFailed,
            format!(
                "{} given up on the way, {error_m:.2} m short: no way there any more",
                what(*goal_kind)
            ),
        ),
        EngineEvent::GoalInterrupted { goal, .. } => (
            EventKind::GoalInterrupted,
            format!("goal {} given up for the operator's", goal + 1),
        ),
        EngineEvent::ReturningHome { outcome, .. } => (
            EventKind::ReturningHome,
            format!(
                "mission work done ({}): returning home",
                format!("{outcome:?}").to_lowercase()
            ),
        ),
        EngineEvent::ReturnRefused { reason, .. } => (
            EventKind::ReturningHome,
            format!("not returning home: {reason}"),
        ),
        // The operator's own commands (goal set, cancelled, resumed, home set) are logged by
        // the mission thread as the operator's; the other events are `publish.rs`'s.
        _ => return None,
    })
}
