//! [`WithCamera`]: a robot driver with a camera added. Its frames pass through unchanged;
//! each image is stamped on the driver's clock, given the pan angle and pose the driver
//! reported around that stamp, recognised on a thread of its own, and its `Detections`
//! come out of `poll` with the driver's frames.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use opencv::core::Mat;

use super::config::{CameraConfig, CameraError};
use super::grab::{self, Arrival, GrabContext};
use super::link::LinkCell;
use super::mailbox::Latest;
use super::source::OpenSource;
use super::stamp::image_stamp_s;
use super::stats::{bump, CameraStats, Counters};
use super::worker::{self, Job};
use crate::detection::Detections;
use crate::driver::{DriverError, RobotDriver};
use crate::health::DriverHealth;
use crate::spec::RobotSpec;
use crate::stamped_history::{Interpolate, Refused, StampedHistory};
use crate::types::{lerp_angle, ActuatorCommand, Pose2, SensorFrame};

/// A frame waits at most this long (on the driver's clock, past its stamp) for the pan and
/// odometry history to reach its stamp: the head reports every 0.1 s and odometry is
/// released within about as long, so a frame still waiting after this will not be placed.
pub const MAX_HOLD_S: f64 = 1.0;
/// Frames waiting for the history at once; with `recognise_period_s` thinning them first,
/// more would only be frames that are not going to be placed.
const MAX_HELD: usize = 4;
/// Samples kept per history: 5 s of the driver's frames at 200 Hz, more than a frame ever
/// needs (a latency of at most 2 s, then `MAX_HOLD_S`).
const HISTORY_CAPACITY: usize = 1000;
/// Results not yet collected by `poll`.
const RESULTS: usize = 16;
/// How long dropping waits for a grab thread that is blocked in its source (a silent
/// stream) before leaving it to end on its own when the source returns or times out.
const GRAB_JOIN_WAIT: Duration = Duration::from_secs(1);

/// Where the head pointed and where its pan axis was in the odometry frame, at one stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadSample {
    pub pan_rad: f64,
    pub pose_in_odom: Pose2,
}

impl Interpolate for HeadSample {
    /// Both angles on the shortest arc: a pan from 3.1 to -3.1 passes through pi, not 0.
    fn interpolate(&self, to: &Self, f: f64) -> Self {
        Self {
            pan_rad: lerp_angle(self.pan_rad, to.pan_rad, f),
            pose_in_odom: self.pose_in_odom.lerp(&to.pose_in_odom, f),
        }
    }

    fn is_finite(&self) -> bool {
        self.pan_rad.is_finite() && self.pose_in_odom.is_finite()
    }
}

/// An image that is waiting for the history to reach its stamp.
#[derive(Debug)]
struct Held {
    stamp_s: f64,
    image: Mat,
}

/// `inner` with a camera: see the module documentation and `docs/hardware.md`, "Camera".
#[derive(Debug)]
pub struct WithCamera<D: RobotDriver> {
    inner: D,
    latency_s: f64,
    recognise_period_s: f64,
    /// The head's angles and poses, from the driver's `CameraState` frames.
    pans: StampedHistory<HeadSample>,
    /// Odometry with pan 0, for a robot without a head.
    odometry: StampedHistory<HeadSample>,
    /// Whether the driver has a head (a `head` device, or `CameraState` frames seen).
    has_head: bool,
    held: VecDeque<Held>,
    /// Stamp of the last frame let through the rate limit.
    last_accepted_s: Option<f64>,
    arrivals: Arc<Latest<Arrival>>,
    /// `None` once dropping: closing it ends the recognition thread.
    jobs: Option<SyncSender<Job>>,
    results: Receiver<Detections>,
    link: Arc<LinkCell>,
    counters: Arc<Counters>,
    stop: Arc<AtomicBool>,
    grab_thread: Option<JoinHandle<()>>,
    recognise_thread: Option<JoinHandle<()>>,
}

fn thread_error(thread: &'static str) -> impl FnOnce(std::io::Error) -> CameraError {
    move |e| CameraError::Thread {
        thread,
        reason: e.to_string(),
    }
}

impl<D: RobotDriver> WithCamera<D> {
    /// Wraps `inner`; `open` opens the camera (on the grab thread, again after each error)
    /// and `recogniser` must have been built for `config`'s image size.
    pub fn new(
        inner: D,
        config: &CameraConfig,
        recogniser: crate::vision::Recogniser,
        open: OpenSource,
    ) -> Result<Self, CameraError> {
        config.validate()?;
        let has_head = inner.health().devices.iter().any(|d| d.device == "head");
        let link = Arc::new(LinkCell::new(
            &config.source,
            Duration::from_secs_f64(config.silent_timeout_s),
        ));
        let counters = Arc::new(Counters::default());
        let arrivals = Arc::new(Latest::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (jobs, job_rx) = std::sync::mpsc::sync_channel(1);
        let (result_tx, results) = std::sync::mpsc::sync_channel(RESULTS);
        let recognise_thread = worker::spawn(recogniser, job_rx, result_tx, counters.clone())
            .map_err(thread_error("recognition"))?;
        let ctx = GrabContext {
            width_px: config.image_width_px,
            height_px: config.image_height_px,
            backoff: config.backoff,
            link: link.clone(),
            frames: arrivals.clone(),
            counters: counters.clone(),
            stop: stop.clone(),
        };
        let grab_thread = std::thread::Builder::new()
            .name("camera-grab".into())
            .spawn(move || grab::run(&ctx, open))
            .map_err(thread_error("grab"));
        let grab_thread = match grab_thread {
            Ok(t) => t,
            Err(e) => {
                // Closing the job channel ends the recognition thread.
                drop(jobs);
                let _ = recognise_thread.join();
                return Err(e);
            }
        };
        Ok(Self {
            inner,
            latency_s: config.latency_s,
            recognise_period_s: config.recognise_period_s,
            pans: StampedHistory::with_capacity(HISTORY_CAPACITY),
            odometry: StampedHistory::with_capacity(HISTORY_CAPACITY),
            has_head,
            held: VecDeque::new(),
            last_accepted_s: None,
            arrivals,
            jobs: Some(jobs),
            results,
            link,
            counters,
            stop,
            grab_thread: Some(grab_thread),
            recognise_thread: Some(recognise_thread),
        })
    }

    pub fn inner(&self) -> &D {
        &self.inner
    }

    pub fn stats(&self) -> CameraStats {
        self.counters.snapshot()
    }

    fn learn(&mut self, frames: &[SensorFrame]) {
        // Without a head, the camera's pose is the robot's through the mount.
        let head_in_robot = self.inner.spec().camera.head_in_robot;
        for f in frames {
            match f {
                SensorFrame::Camera(c) => {
                    self.has_head = true;
                    self.pans.push(
                        c.stamp_s,
                        HeadSample {
                            pan_rad: c.pan_rad,
                            pose_in_odom: c.pose_in_odom,
                        },
                    );
                }
                SensorFrame::Odometry(o) => {
                    self.odometry.push(
                        o.stamp_s,
                        HeadSample {
                            pan_rad: 0.0,
                            pose_in_odom: o.pose.compose(&head_in_robot),
                        },
                    );
                }
                SensorFrame::Laser(_) | SensorFrame::Detections(_) => {}
            }
        }
    }

    /// Stamps the newest image and holds it, unless it comes too soon after the last one.
    fn accept(&mut self, now_s: f64) {
        let Some((arrival, image)) = self.arrivals.take() else {
            return;
        };
        let stamp_s = image_stamp_s(now_s, arrival.elapsed(), self.latency_s);
        if self
            .last_accepted_s
            .is_some_and(|t| stamp_s - t < self.recognise_period_s)
        {
            bump(&self.counters.rate);
            return;
        }
        self.last_accepted_s = Some(stamp_s);
        if self.held.len() >= MAX_HELD {
            self.held.pop_front();
            bump(&self.counters.unbracketed);
        }
        self.held.push_back(Held { stamp_s, image });
    }

    /// Sends every held image the history can place to the recogniser; drops those it
    /// never will.
    fn place(&mut self, now_s: f64) {
        let history = if self.has_head {
            &self.pans
        } else {
            &self.odometry
        };
        let mut keep = VecDeque::with_capacity(self.held.len());
        for h in self.held.drain(..) {
            // Wait for a sample after the stamp, to interpolate rather than hold the last.
            let covered = history.latest_stamp_s().is_some_and(|t| t >= h.stamp_s);
            if !covered && now_s - h.stamp_s <= MAX_HOLD_S {
                keep.push_back(h);
                continue;
            }
            let counter = match history.at(h.stamp_s) {
                Ok(HeadSample {
                    pan_rad,
                    pose_in_odom,
                }) => {
                    let job = Job {
                        stamp_s: h.stamp_s,
                        pan_rad,
                        pose_in_odom,
                        image: h.image,
                    };
                    match self.jobs.as_ref().map(|j| j.try_send(job)) {
                        Some(Ok(())) => continue,
                        Some(Err(TrySendError::Full(_))) => &self.counters.busy,
                        Some(Err(TrySendError::Disconnected(_))) | None => &self.counters.failed,
                    }
                }
                Err(Refused::Later | Refused::Empty) => &self.counters.unbracketed,
                Err(Refused::TooOld | Refused::NotFinite) => &self.counters.too_old,
                Err(Refused::Gap) => &self.counters.gap,
            };
            bump(counter);
        }
        self.held = keep;
    }
}

impl<D: RobotDriver> RobotDriver for WithCamera<D> {
    fn spec(&self) -> &RobotSpec {
        self.inner.spec()
    }

    fn now_s(&self) -> f64 {
        self.inner.now_s()
    }

    fn send(&mut self, command: &ActuatorCommand) -> Result<(), DriverError> {
        self.inner.send(command)
    }

    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        let first = frames.len();
        self.inner.poll(frames)?;
        // A driver is to append only; one that removed frames must not make this panic.
        let first = first.min(frames.len());
        self.learn(&frames[first..]);
        let now_s = self.inner.now_s();
        self.accept(now_s);
        self.place(now_s);
        frames.extend(self.results.try_iter().map(SensorFrame::Detections));
        // Oldest first, as the trait asks: an image's detections are older than the frames
        // that arrived while it was recognised. The sort is stable for equal stamps.
        frames[first..].sort_by(|a, b| a.stamp_s().total_cmp(&b.stamp_s()));
        Ok(())
    }

    fn health(&self) -> DriverHealth {
        let mut health = self.inner.health();
        let mut camera = self.link.health(Instant::now());
        camera.frames = Some(self.stats().frame_counts());
        health.devices.push(camera);
        health
    }

    fn stop_handle(&self) -> Option<crate::StopHandle> {
        self.inner.stop_handle()
    }
}

impl<D: RobotDriver> Drop for WithCamera<D> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        // Closing the job channel ends the recognition thread after its current frame.
        self.jobs = None;
        if let Some(t) = self.recognise_thread.take() {
            let _ = t.join();
        }
        if let Some(t) = self.grab_thread.take() {
            let deadline = Instant::now() + GRAB_JOIN_WAIT;
            while !t.is_finished() && Instant::now() < deadline {
                std::thread::sleep(Duration::from_millis(5));
            }
            if t.is_finished() {
                let _ = t.join();
            } else {
                // Blocked in a read of a silent stream: it sees `stop` when the read returns
                // (the stream timeout bounds that) and ends; joining would hang the caller.
                tracing::warn!("camera grab thread still blocked in its source; left to end");
            }
        }
    }
}
