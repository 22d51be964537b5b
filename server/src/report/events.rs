//! The event lines of a headless mission, for its report: the engine's events turned into
//! the same lines the operator's page lists (`serve::publish::event_message`), bounded.

use std::collections::VecDeque;

use super::EventList;
use crate::serve::messages::EventMsg;
use engine::{Engine, EngineEvent};

/// Lines kept: a long mission's latest ones; the report says how many came before.
pub const MAX_REPORT_EVENTS: usize = 2000;

#[derive(Debug, Default)]
pub struct EventLog {
    lines: VecDeque<EventMsg>,
    dropped: u64,
}

impl EventLog {
    /// Adds the lines of `events`, which happened by mission time `t_s`.
    pub fn add(&mut self, engine: &Engine, t_s: f64, events: &[EngineEvent]) {
        for event in events {
            if let Some((kind, message)) = crate::serve::publish::event_message(engine, event) {
                self.push(EventMsg {
                    t: t_s,
                    kind,
                    message,
                });
            }
        }
    }

    pub fn push(&mut self, line: EventMsg) {
        if self.lines.len() == MAX_REPORT_EVENTS {
            self.lines.pop_front();
            self.dropped += 1;
        }
        self.lines.push_back(line);
    }

    pub fn into_list(self) -> EventList {
        EventList {
            note: (self.dropped > 0).then(|| {
                format!(
                    "the latest {MAX_REPORT_EVENTS} events; {} earlier ones are not listed",
                    self.dropped
                )
            }),
            earlier: Some(self.dropped),
            lines: self.lines.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::serve::messages::EventKind;

    #[test]
    fn the_log_keeps_the_latest_lines_and_counts_the_rest() {
        let mut log = EventLog::default();
        for k in 0..MAX_REPORT_EVENTS + 3 {
            log.push(EventMsg {
                t: k as f64,
                kind: EventKind::GoalReached,
                message: k.to_string(),
            });
        }
        let list = log.into_list();
        assert_eq!(list.lines.len(), MAX_REPORT_EVENTS);
        assert_eq!(list.lines[0].message, "3");
        assert_eq!(list.earlier, Some(3));
        assert!(list.note.is_some_and(|n| n.contains("3 earlier")));
    }
}
