//! The mission's latest events, kept by the mission thread and sent with every snapshot, so
//! that a page opened during or after a mission shows what happened before it connected
//! (the stream itself only carries events as they happen).

use std::collections::VecDeque;
use std::sync::Arc;

use super::live::Live;
use super::messages::{EventKind, EventMsg};

/// Events kept: the snapshot's share of the page's own list (web/app.js `MAX_EVENTS`).
pub const RECENT_EVENTS: usize = 200;

#[derive(Debug, Default)]
pub struct RecentEvents {
    events: VecDeque<EventMsg>,
    /// Bumped at every change, so the publication is rebuilt only when one happened.
    seq: u64,
    published_seq: u64,
}

impl RecentEvents {
    /// Keeps `event`, the oldest going past [`RECENT_EVENTS`]; a new mission starts the
    /// history over.
    pub fn push(&mut self, event: &EventMsg) {
        if event.kind == EventKind::MissionStarted {
            self.events.clear();
        }
        if self.events.len() == RECENT_EVENTS {
            self.events.pop_front();
        }
        self.events.push_back(event.clone());
        self.seq += 1;
    }

    /// Puts the history, oldest first, into the publication when it changed since.
    pub fn publish_into(&mut self, next: &mut Live) {
        if self.published_seq != self.seq {
            self.published_seq = self.seq;
            next.recent_events = Arc::new(self.events.iter().cloned().collect());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn event(kind: EventKind, message: &str) -> EventMsg {
        EventMsg {
            t: 0.0,
            kind,
            message: message.into(),
        }
    }

    #[test]
    fn the_history_is_bounded_oldest_first_and_starts_over_with_a_mission() {
        let mut recent = RecentEvents::default();
        let mut live = Live::default();
        recent.push(&event(EventKind::MissionStarted, "mission 1"));
        for k in 0..RECENT_EVENTS + 5 {
            recent.push(&event(EventKind::GoalReached, &k.to_string()));
        }
        recent.publish_into(&mut live);
        assert_eq!(live.recent_events.len(), RECENT_EVENTS);
        assert_eq!(live.recent_events[0].message, "5");
        let last = &live.recent_events[RECENT_EVENTS - 1];
        assert_eq!(last.message, (RECENT_EVENTS + 4).to_string());
        recent.push(&event(EventKind::MissionStarted, "mission 2"));
        recent.publish_into(&mut live);
        assert_eq!(live.recent_events.len(), 1);
        assert_eq!(live.recent_events[0].message, "mission 2");
    }
}
