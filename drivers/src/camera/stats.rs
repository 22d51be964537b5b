//! What happened to the camera's frames, counted on both threads and in `poll`.

use std::sync::atomic::{AtomicU64, Ordering};

use serde::{Deserialize, Serialize};

use crate::health::FrameCounts;

/// Frame counts since the camera was attached. Every grabbed frame ends in exactly one of
/// `recognised` or a `dropped_*` count, or is still on its way (at most a few).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CameraStats {
    /// Frames read from the source.
    pub grabbed: u64,
    /// Frames the recogniser ran on (each gave one `Detections` frame).
    pub recognised: u64,
    /// Not the configured image size.
    pub dropped_wrong_size: u64,
    /// Replaced by a newer frame before `poll` took it (nobody polling, or polling slowly).
    pub dropped_superseded: u64,
    /// Within `recognise_period_s` of the last frame sent to the recogniser.
    pub dropped_rate: u64,
    /// Older than the pan / odometry history: it can never be given a pose.
    pub dropped_too_old: u64,
    /// A neighbouring pan / odometry sample more than 0.5 s away (head or base silent).
    pub dropped_gap: u64,
    /// Still newer than the history after waiting for it to catch up.
    pub dropped_unbracketed: u64,
    /// The recogniser was still busy with the previous frame.
    pub dropped_busy: u64,
    /// The recogniser failed on the frame (counted, the mission goes on without it).
    pub dropped_failed: u64,
    /// Recognised, but `poll` had not collected the earlier results (nobody polling).
    pub dropped_unpolled: u64,
    /// Times the source was (re)opened after an error or the end of a file.
    pub reopened: u64,
}

impl CameraStats {
    /// The summary the camera's health carries: every drop but the rate's thinning is a
    /// frame lost.
    pub fn frame_counts(&self) -> FrameCounts {
        FrameCounts {
            received: self.grabbed,
            used: self.recognised,
            skipped: self.dropped_rate,
            dropped: self.dropped_wrong_size
                + self.dropped_superseded
                + self.dropped_too_old
                + self.dropped_gap
                + self.dropped_unbracketed
                + self.dropped_busy
                + self.dropped_failed
                + self.dropped_unpolled,
        }
    }
}

/// The same, shared between the threads.
#[derive(Debug, Default)]
pub(super) struct Counters {
    pub grabbed: AtomicU64,
    pub recognised: AtomicU64,
    pub wrong_size: AtomicU64,
    pub superseded: AtomicU64,
    pub rate: AtomicU64,
    pub too_old: AtomicU64,
    pub gap: AtomicU64,
    pub unbracketed: AtomicU64,
    pub busy: AtomicU64,
    pub failed: AtomicU64,
    pub unpolled: AtomicU64,
    pub reopened: AtomicU64,
}

pub(super) fn bump(counter: &AtomicU64) {
    counter.fetch_add(1, Ordering::Relaxed);
}

impl Counters {
    pub fn snapshot(&self) -> CameraStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        CameraStats {
            grabbed: get(&self.grabbed),
            recognised: get(&self.recognised),
            dropped_wrong_size: get(&self.wrong_size),
            dropped_superseded: get(&self.superseded),
            dropped_rate: get(&self.rate),
            dropped_too_old: get(&self.too_old),
            dropped_gap: get(&self.gap),
            dropped_unbracketed: get(&self.unbracketed),
            dropped_busy: get(&self.busy),
            dropped_failed: get(&self.failed),
            dropped_unpolled: get(&self.unpolled),
            reopened: get(&self.reopened),
        }
    }
}
