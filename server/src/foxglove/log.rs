//! The mission's events and status changes as `foxglove.Log` lines (the Log panel).

use ::foxglove::schemas::log::Level;
use ::foxglove::schemas::{Log, Timestamp};

use crate::serve::messages::{EventKind, EventMsg};
use crate::serve::status::MissionStatus;

/// What the operator must act on is a warning or an error; the rest is information.
pub fn level(kind: EventKind) -> Level {
    match kind {
        EventKind::EstopEngaged | EventKind::RobotFault | EventKind::NotLocated => Level::Error,
        EventKind::GoalAbandoned
        | EventKind::GoalInvalidated
        | EventKind::LocalizationFailed
        | EventKind::RobotWarning
        | EventKind::Resync => Level::Warning,
        _ => Level::Info,
    }
}

/// The event's kind as the stream spells it (`estop_engaged`), for the log line's name.
fn kind_name(kind: EventKind) -> String {
    serde_json::to_value(kind)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default()
}

pub fn event_log(event: &EventMsg, timestamp: Timestamp) -> Log {
    Log {
        timestamp: Some(timestamp),
        level: level(event.kind) as i32,
        message: event.message.clone(),
        name: format!("mission-control/{}", kind_name(event.kind)),
        file: String::new(),
        line: 0,
    }
}

/// The status as the REST API's JSON, logged when the mission's state changes.
pub fn status_log(status: &MissionStatus, timestamp: Timestamp) -> Log {
    let failed = status.error.is_some() || status.fault.is_some();
    Log {
        timestamp: Some(timestamp),
        level: if failed { Level::Error } else { Level::Info } as i32,
        message: serde_json::to_string(status).unwrap_or_default(),
        name: "mission-control/status".into(),
        file: String::new(),
        line: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_keep_their_message_and_kind() {
        let log = event_log(
            &EventMsg {
                t: 2.0,
                kind: EventKind::EstopEngaged,
                message: "emergency stop".into(),
            },
            Timestamp::new(2, 0),
        );
        assert_eq!(log.level, Level::Error as i32);
        assert_eq!(log.name, "mission-control/estop_engaged");
        assert_eq!(log.message, "emergency stop");
        let status = status_log(&MissionStatus::default(), Timestamp::new(2, 0));
        assert!(status.message.contains("\"state\""));
    }
}
