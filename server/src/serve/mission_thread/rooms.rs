//! Handing the published grid to the room worker and picking its results up.

use std::sync::Arc;
use std::time::Instant;

use super::super::live::Live;
use super::super::messages::RoomsMsg;
use super::super::rooms_worker::Job;
use super::{MissionThread, ROOMS_PERIOD};

impl MissionThread {
    /// Picks up a finished room segmentation, and hands the worker the grid about to be
    /// published when the next one is due: every `ROOMS_PERIOD` while the mission is
    /// active, and once more when it is over.
    pub(super) fn update_rooms(&mut self, next: &mut Live) {
        let Some(m) = &mut self.mission else {
            return;
        };
        if let Some(done) = self.rooms.take().filter(|d| d.mission_id == m.id) {
            match done.rooms {
                Ok(map) => {
                    let msg = RoomsMsg {
                        rooms: map.rooms.clone(),
                        doors: map.doors.clone(),
                    };
                    if msg != *next.rooms {
                        next.rooms = Arc::new(msg);
                        next.rooms_seq += 1;
                    }
                    next.export.rooms = Arc::new(map);
                }
                Err(e) => tracing::warn!("room segmentation: {e}"),
            }
        }
        let due = if m.hold.is_active() {
            m.last_rooms.is_none_or(|at| at.elapsed() >= ROOMS_PERIOD)
        } else {
            !m.final_rooms_submitted
        };
        if due && !self.rooms.is_busy() {
            let job = Job {
                mission_id: m.id,
                grid: next.grid.clone(),
                params: m.engine.config().rooms,
                corrections: m.engine.room_corrections().clone(),
            };
            if self.rooms.submit(job) {
                m.last_rooms = Some(Instant::now());
                m.final_rooms_submitted = !m.hold.is_active();
            }
        }
    }
}
