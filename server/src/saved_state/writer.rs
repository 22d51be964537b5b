//! The thread that writes saved states, so that the mission thread never waits on a disk:
//! it hands a [`SaveJob`] over with `try_send` on a bounded queue; a full queue drops the
//! job and counts it (the next save carries a newer state anyway). The thread segments the
//! saved map into rooms for `state.json` and writes the directory atomically.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use super::SavedMission;

/// Saves waiting at most: one being written, one behind it.
const QUEUE: usize = 2;

#[derive(Debug)]
pub struct SaveJob {
    pub dir: PathBuf,
    pub saved: SavedMission,
}

/// What the writer has done, for the status.
#[derive(Debug, Default)]
pub struct WriterCounts {
    pub written: AtomicU64,
    pub dropped: AtomicU64,
    pub failed: AtomicU64,
    pub last_error: Mutex<Option<String>>,
    /// Jobs queued or being written.
    pending: AtomicUsize,
}

#[derive(Debug)]
pub struct StateWriter {
    jobs: Option<SyncSender<SaveJob>>,
    thread: Option<JoinHandle<()>>,
    pub counts: Arc<WriterCounts>,
}

impl WriterCounts {
    /// `{written, dropped, failed, last_error}` for the API.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "written": self.written.load(Ordering::Relaxed),
            "dropped": self.dropped.load(Ordering::Relaxed),
            "failed": self.failed.load(Ordering::Relaxed),
            "last_error": self.last_error.lock().ok().and_then(|e| e.clone()),
        })
    }
}

impl StateWriter {
    pub fn spawn() -> std::io::Result<Self> {
        let (tx, rx) = sync_channel::<SaveJob>(QUEUE);
        let counts = Arc::new(WriterCounts::default());
        let c = counts.clone();
        let thread = std::thread::Builder::new()
            .name("state-writer".into())
            .spawn(move || {
                for job in rx {
                    let rooms = rooms_of(&job.saved);
                    // Counted down whatever the outcome, after the disk.
                    let done = || c.pending.fetch_sub(1, Ordering::Relaxed);
                    match super::save(&job.dir, &job.saved, rooms.as_ref()) {
                        Ok(()) => {
                            c.written.fetch_add(1, Ordering::Relaxed);
                            done();
                        }
                        Err(e) => {
                            c.failed.fetch_add(1, Ordering::Relaxed);
                            tracing::warn!("{e}");
                            if let Ok(mut last) = c.last_error.lock() {
                                *last = Some(e.to_string());
                            }
                            done();
                        }
                    }
                }
            })?;
        Ok(Self {
            jobs: Some(tx),
            thread: Some(thread),
            counts,
        })
    }

    /// Queues `job` without waiting; false (and counted) when the queue is full.
    pub fn offer(&self, job: SaveJob) -> bool {
        let Some(tx) = &self.jobs else {
            return false;
        };
        self.counts.pending.fetch_add(1, Ordering::Relaxed);
        match tx.try_send(job) {
            Ok(()) => true,
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => {
                self.counts.pending.fetch_sub(1, Ordering::Relaxed);
                self.count_dropped();
                false
            }
        }
    }

    /// Whether the queue is full: a caller can skip making a job that would be dropped.
    pub fn busy(&self) -> bool {
        self.counts.pending.load(Ordering::Relaxed) >= QUEUE
    }

    /// A save skipped because the writer was behind.
    pub fn count_dropped(&self) {
        self.counts.dropped.fetch_add(1, Ordering::Relaxed);
    }

    /// Writes what is queued and ends the thread (at shutdown, or the end of a `run`).
    pub fn finish(&mut self) {
        self.jobs = None;
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

impl Drop for StateWriter {
    fn drop(&mut self) {
        self.finish();
    }
}

/// The saved map's rooms, for other tools; none when the map cannot be segmented.
fn rooms_of(saved: &SavedMission) -> Option<engine::rooms::RoomMap> {
    let g = &saved.state.grid;
    let grid = engine::OccupancyGrid::from_layers(
        saved.engine_config.occupancy,
        g.geometry,
        g.log_odds.clone(),
        g.hit_sums.clone(),
        g.trodden.clone(),
    )
    .ok()?;
    engine::rooms::segment_rooms(&grid, &saved.engine_config.rooms).ok()
}
