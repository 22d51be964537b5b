//! Room segmentation off the mission thread. Segmenting a building-sized grid takes tens to
//! hundreds of milliseconds; on the mission thread that would delay the next step and the
//! emergency stop's delivery by as much. The thread hands the worker the grid it has just
//! published (shared, not copied) at most every `ROOMS_PERIOD`, never queues a second job
//! while one runs, and picks the result up on a later turn.

use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::Arc;

use super::live::GridLayers;
use engine::rooms::{segment_rooms_corrected, RoomCorrections, RoomMap, RoomParams};

#[derive(Debug)]
pub(super) struct Job {
    pub(super) mission_id: u64,
    pub(super) grid: Arc<GridLayers>,
    pub(super) params: RoomParams,
    /// The operator's, applied after the segmentation (`engine::rooms::corrections`).
    pub(super) corrections: RoomCorrections,
}

#[derive(Debug)]
pub(super) struct Done {
    pub(super) mission_id: u64,
    pub(super) rooms: Result<RoomMap, String>,
}

#[derive(Debug)]
pub(super) struct RoomsWorker {
    jobs: SyncSender<Job>,
    results: Receiver<Done>,
    in_flight: bool,
}

impl RoomsWorker {
    /// Starts the worker thread; it ends when the worker is dropped.
    pub(super) fn spawn() -> std::io::Result<Self> {
        let (jobs, job_rx) = mpsc::sync_channel::<Job>(1);
        let (done_tx, results) = mpsc::sync_channel::<Done>(1);
        std::thread::Builder::new()
            .name("rooms".into())
            .spawn(move || {
                for job in job_rx {
                    let rooms =
                        segment_rooms_corrected(job.grid.as_ref(), &job.params, &job.corrections);
                    let done = Done {
                        mission_id: job.mission_id,
                        rooms,
                    };
                    if done_tx.send(done).is_err() {
                        break;
                    }
                }
            })?;
        Ok(Self {
            jobs,
            results,
            in_flight: false,
        })
    }

    pub(super) fn is_busy(&self) -> bool {
        self.in_flight
    }

    /// Hands over a job unless one is running; returns whether it was taken.
    pub(super) fn submit(&mut self, job: Job) -> bool {
        if self.in_flight {
            return false;
        }
        match self.jobs.try_send(job) {
            Ok(()) => {
                self.in_flight = true;
                true
            }
            Err(TrySendError::Full(_) | TrySendError::Disconnected(_)) => false,
        }
    }

    /// The finished job's result, if there is one now. Never blocks.
    pub(super) fn take(&mut self) -> Option<Done> {
        match self.results.try_recv() {
            Ok(done) => {
                self.in_flight = false;
                Some(done)
            }
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                self.in_flight = false;
                None
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::export::semantic_map::{CELL_FREE, CELL_OCCUPIED};
    use engine::map::geometry::GridGeometry;

    /// Two 1 m rooms side by side, joined by a door in the wall between them.
    fn two_rooms() -> GridLayers {
        let (w, h) = (44, 22);
        let mut occupancy = vec![CELL_FREE; w * h];
        for j in 0..h {
            for i in 0..w {
                let wall = i == 0
                    || j == 0
                    || i == w - 1
                    || j == h - 1
                    || (i == 22 && !(9..13).contains(&j));
                if wall {
                    occupancy[j * w + i] = CELL_OCCUPIED;
                }
            }
        }
        let geometry = GridGeometry {
            resolution_m: 0.05,
            origin: [0, 0],
            width: w,
            height: h,
        };
        GridLayers::default().next(geometry, occupancy, vec![0; w * h], 1)
    }

    #[test]
    fn segments_the_published_grid_one_job_at_a_time() {
        let mut worker = RoomsWorker::spawn().unwrap();
        let grid = Arc::new(two_rooms());
        let job = |id| Job {
            mission_id: id,
            grid: grid.clone(),
            params: RoomParams::default(),
            corrections: RoomCorrections::default(),
        };
        assert!(worker.submit(job(7)));
        assert!(worker.is_busy());
        assert!(!worker.submit(job(8)), "a second job waits for the first");
        let done = loop {
            if let Some(done) = worker.take() {
                break done;
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        };
        assert_eq!(done.mission_id, 7);
        let expected = engine::rooms::segment_rooms(grid.as_ref(), &RoomParams::default());
        assert_eq!(
            done.rooms, expected,
            "the same rooms as on the mission thread"
        );
        assert!(!worker.is_busy());
        assert!(worker.submit(job(9)));
    }
}
