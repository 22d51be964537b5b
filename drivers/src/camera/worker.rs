//! The recognition thread: runs the OpenCV recogniser on the frames `poll` placed (stamp,
//! pan, pose) and returns their `Detections`. Recognition takes a good part of a second, so
//! it must not run in `poll`, which never blocks.

use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::Arc;

use opencv::core::Mat;

use super::stats::{bump, Counters};
use crate::detection::Detections;
use crate::types::Pose2;
use crate::vision::Recogniser;

/// A frame with the stamp, pan angle and pose `poll` gave it.
#[derive(Debug)]
pub(super) struct Job {
    pub stamp_s: f64,
    pub pan_rad: f64,
    pub pose_in_odom: Pose2,
    pub image: Mat,
}

/// Runs until `jobs` is closed (the wrapper dropped).
pub(super) fn run(
    mut recogniser: Recogniser,
    jobs: &Receiver<Job>,
    results: &SyncSender<Detections>,
    counters: &Counters,
) {
    while let Ok(job) = jobs.recv() {
        match recogniser.detect_frame(&job.image, job.stamp_s, job.pose_in_odom, job.pan_rad) {
            Ok(d) => match results.try_send(d) {
                Ok(()) => bump(&counters.recognised),
                Err(TrySendError::Full(_)) => bump(&counters.unpolled),
                Err(TrySendError::Disconnected(_)) => return,
            },
            Err(e) => {
                bump(&counters.failed);
                tracing::warn!(error = %e, stamp_s = job.stamp_s, "camera frame not recognised");
            }
        }
    }
}

/// Starts the recognition thread.
pub(super) fn spawn(
    recogniser: Recogniser,
    jobs: Receiver<Job>,
    results: SyncSender<Detections>,
    counters: Arc<Counters>,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    std::thread::Builder::new()
        .name("camera-recognise".into())
        .spawn(move || run(recogniser, &jobs, &results, &counters))
}
