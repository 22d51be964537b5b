//! One served mission: the engine, the robot it drives ([`Drive`]), and why it is held
//! ([`Hold`]). The engine's map is never touched while held.

use std::time::{Duration, Instant};

use drivers::SensorFrame;

use super::drive::Drive;
use super::hold::Hold;
use super::messages::{EventKind, EventMsg};
use super::setup::MissionSetup;
use super::speed::Speed;
use super::status::{Figures, MissionStatus};
use engine::Engine;

/// Longest stretch of stepping before the thread looks at its commands again.
const STEP_BUDGET: Duration = Duration::from_millis(40);
/// Wall time that can be caught up at once (after a slow step), so a stall does not turn
/// into a burst.
const MAX_CATCH_UP_S: f64 = 0.5;

#[derive(Debug)]
pub(super) struct Mission {
    pub(super) setup: MissionSetup,
    /// The world's name, or the robot file's.
    pub(super) label: String,
    pub(super) engine: Engine,
    pub(super) drive: Drive,
    pub(super) frames: Vec<SensorFrame>,
    pub(super) id: u64,
    /// Paused, e-stopped, faulted, over: changed only through its methods.
    pub(super) hold: Hold,
    pub(super) speed: Speed,
    pub(super) coverage: (Option<f64>, Option<f64>),
    pub(super) last_coverage: Option<Instant>,
    pub(super) last_rooms: Option<Instant>,
    /// The segmentation of the map as it was when the mission ended has been asked for.
    pub(super) final_rooms_submitted: bool,
    pub(super) last_series_s: f64,
    /// The last laser scan handed to the engine, published for the Foxglove view.
    pub(super) last_scan: Option<std::sync::Arc<drivers::LaserScan>>,
    /// The mission's log (`serve --record`), until the mission ends.
    pub(super) recorder: Option<crate::recording::Recorder>,
    /// The Foxglove view's channels into that log, fed after every step as `run --mcap`'s.
    pub(super) recorded: Option<crate::foxglove::recorded::RecordedChannels>,
    /// The log after it closed (on its own thread).
    pub(super) recording: Option<crate::recording::recorder::Closed>,
    /// The thread closing it, joined at shutdown.
    pub(super) closing: Option<std::thread::JoinHandle<()>>,
    /// The keep-outs watched, the truth inside the boundary (serve/zones.rs).
    pub(super) zones: super::zones::MissionZones,
    /// Where the mission is saved (a folder of the state directory) and when next
    /// (`mission_thread/saving.rs`).
    pub(super) saving: super::mission_thread::saving::MissionSaving,
}

impl Mission {
    pub(super) fn new(
        setup: MissionSetup,
        label: String,
        engine: Engine,
        drive: Drive,
        id: u64,
    ) -> Self {
        let speed = setup.speed;
        let mut mission = Self {
            setup,
            label,
            engine,
            drive,
            frames: Vec::new(),
            id,
            hold: Hold::default(),
            speed,
            coverage: (Some(0.0), Some(0.0)),
            last_coverage: None,
            last_rooms: None,
            final_rooms_submitted: false,
            last_series_s: f64::NEG_INFINITY,
            last_scan: None,
            recorder: None,
            recorded: None,
            recording: None,
            closing: None,
            zones: Default::default(),
            saving: Default::default(),
        };
        mission.refresh_zones();
        mission
    }

    pub(super) fn is_real(&self) -> bool {
        matches!(self.drive, Drive::Real(_))
    }

    /// Steps toward the wall-clock target (the simulator) or takes what the robot sent (a
    /// real robot); returns an event when the mission fails.
    pub(super) fn advance(&mut self, estop: &drivers::EstopLatch) -> Option<EventMsg> {
        let result = match &mut self.drive {
            Drive::Sim(s) => {
                pace(
                    &mut s.target_s,
                    &mut s.last_advance,
                    s.sim.time_s(),
                    self.speed,
                );
                let started = Instant::now();
                let mut result = Ok(());
                // The latch is read before every step: a press waits for one step at most.
                while s.sim.time_s() < s.target_s
                    && started.elapsed() < STEP_BUDGET
                    && self.engine.outcome().is_none()
                    && !estop.is_engaged()
                {
                    s.sim.step();
                    let pending_before = self.engine.pending_event_count();
                    let step = crate::runner::pump_recorded(
                        &mut s.sim,
                        &mut self.engine,
                        &mut self.frames,
                        |_| true,
                        self.recorder.as_mut(),
                    );
                    if let Err(e) = step {
                        result = Err(e);
                        break;
                    }
                    remember_scan(&mut self.last_scan, &self.frames);
                    if let Some(w) = self.zones.watch.as_mut() {
                        w.observe(&s.sim.true_pose());
                    }
                    if let Some(r) = self.recorded.as_mut() {
                        let (t_s, pan_rad) = (s.sim.time_s(), s.sim.pan_rad());
                        r.step_since(&self.engine, t_s, pan_rad, &self.frames, pending_before);
                    }
                }
                result
            }
            Drive::Real(r) => {
                let pending_before = self.engine.pending_event_count();
                let step = r
                    .step(&mut self.engine, &mut self.frames, self.recorder.as_mut())
                    .map(|_| ());
                remember_scan(&mut self.last_scan, &self.frames);
                if let Some(channels) = self.recorded.as_mut() {
                    let (t_s, pan_rad) = (r.time_s(), r.pan_rad());
                    channels.step_since(&self.engine, t_s, pan_rad, &self.frames, pending_before);
                }
                step
            }
            Drive::Replay(p) => {
                pace(
                    &mut p.target_s,
                    &mut p.last_advance,
                    p.source.time_s(),
                    self.speed,
                );
                let started = Instant::now();
                let mut result = Ok(());
                while p.source.time_s() < p.target_s
                    && started.elapsed() < STEP_BUDGET
                    && self.engine.outcome().is_none()
                    && !estop.is_engaged()
                    && !p.source.finished()
                {
                    p.source.step();
                    let step = crate::runner::pump(
                        &mut p.source,
                        &mut self.engine,
                        &mut self.frames,
                        |_| true,
                    );
                    if let Err(e) = step {
                        result = Err(e);
                        break;
                    }
                    remember_scan(&mut self.last_scan, &self.frames);
                }
                if p.source.finished() && self.engine.outcome().is_none() {
                    let t = p.source.time_s();
                    return Some(self.fail(format!("the recording ends at t = {t:.1} s")));
                }
                result
            }
        };
        if let Err(e) = result {
            return Some(self.fail(format!("mission failed: {e}")));
        }
        if let Some(outcome) = self.engine.outcome() {
            self.hold.finish(outcome, &mut self.drive);
        }
        None
    }

    /// While held or over: a real robot's frames are dropped, so its queues stay short.
    pub(super) fn drain(&mut self) -> Option<EventMsg> {
        if let Drive::Real(r) = &mut self.drive {
            if let Err(e) = r.drain(&mut self.frames) {
                if self.hold.is_active() {
                    return Some(self.fail(format!("robot failed: {e}")));
                }
            }
        }
        None
    }

    /// Keeps an operator's change in the mission's log, for a replay to apply at the same
    /// frame.
    pub(super) fn record_operator_input(
        &mut self,
        input: crate::recording::operator_input::OperatorInput,
    ) {
        let t_s = self.drive.time_s();
        if let Some(recorder) = self.recorder.as_mut() {
            recorder.operator_input(t_s, input);
        }
    }

    /// Closes the mission's log with the engine's final figures (once the mission is over,
    /// or the server shuts down), on a thread of its own: this thread never waits on a disk.
    pub(super) fn close_recording(&mut self, why: &str) {
        // Its channels first: their last messages are queued before the close.
        self.recorded = None;
        let Some(recorder) = self.recorder.take() else {
            return;
        };
        let mut end = crate::recording::digest::engine_figures(&self.engine);
        end.insert("closed".into(), why.into());
        let (closed, thread) = recorder.finish_detached(end);
        self.recording = Some(closed);
        self.closing = thread;
    }

    /// At shutdown, with the robot stopped: closes the log and waits for it, so that the
    /// process does not exit before the file's summary is written.
    pub(super) fn close_recording_now(&mut self, why: &str) {
        if let Some(thread) = self.closing.take() {
            let _ = thread.join();
        }
        // Its channels first: their last messages are queued before the close.
        self.recorded = None;
        let Some(recorder) = self.recorder.take() else {
            return;
        };
        let mut end = crate::recording::digest::engine_figures(&self.engine);
        end.insert("closed".into(), why.into());
        if let Err(e) = recorder.finish(end, Vec::new()) {
            tracing::warn!("mission log: {e}");
        }
    }

    fn fail(&mut self, message: String) -> EventMsg {
        self.hold.fail(message.clone(), &mut self.drive);
        EventMsg {
            t: self.drive.time_s(),
            kind: EventKind::MissionFinished,
            message,
        }
    }

    pub(super) fn status(&self) -> MissionStatus {
        let engine = &self.engine;
        MissionStatus {
            state: self.hold.state(engine.phase()),
            mission_id: self.id,
            world: self.label.clone(),
            strategy: self.setup.spec.strategy_name.clone(),
            weights: self.setup.spec.weights,
            seed: self.setup.spec.seed,
            speed: self.speed,
            figures: Figures {
                sim_time_s: self.drive.time_s(),
                path_length_m: self.drive.distance_m(),
                decisions: engine.stats().decisions,
                laser_coverage: self.coverage.0,
                camera_coverage: self.coverage.1,
                camera_coverage_of_known: known_coverage(engine),
                objects: engine.objects().tracks().len(),
                collisions: self.drive.collisions(),
            },
            sample: None,
            error: self.hold.error().map(str::to_owned),
            fault: self.hold.fault().map(str::to_owned),
            recording: self
                .recorder
                .as_ref()
                .map(crate::recording::Recorder::status)
                .or_else(|| self.recording.as_ref().map(|c| c.status())),
            zones: self.zones_status(),
            operator_goal: engine.operator_goal(),
            home: engine.home().map(|h| super::messages::PoseXy {
                x: h.x,
                y: h.y,
                theta: h.theta,
            }),
            pose: engine.pose().map(|p| super::messages::PoseXy {
                x: p.x,
                y: p.y,
                theta: p.theta,
            }),
            parameters: Some(engine.parameters()),
            awaiting_pose: engine.awaiting_pose(),
            return_home: self.return_leg_status(),
            ..MissionStatus::default()
        }
    }
}

impl Mission {
    /// The return home at the end, measured as it goes: the length of the engine's
    /// trajectory since it set off (a tick at max speed may hold the whole return, so the
    /// distance driven is not sampled at its start), the time taken, and how far from home
    /// the engine puts the robot.
    fn return_leg_status(&self) -> Option<super::status::ReturnLegStatus> {
        let leg = self.engine.return_leg()?;
        let trajectory = self.engine.trajectory();
        let first = trajectory.partition_point(|p| p.t < leg.started_s);
        let distance_m = trajectory[first.saturating_sub(1)..]
            .windows(2)
            .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
            .sum();
        let now_s = leg.ended_s.unwrap_or_else(|| self.drive.time_s());
        let from_home_m = match (self.engine.pose(), self.engine.home()) {
            (Some(p), Some(h)) => Some((p.x - h.x).hypot(p.y - h.y)),
            _ => None,
        };
        Some(super::status::ReturnLegStatus {
            distance_m,
            time_s: now_s - leg.started_s,
            ended: leg.ended_s.is_some(),
            reached: leg.reached,
            from_home_m,
        })
    }
}

/// Keeps the last laser scan of `frames`, if there is one (one clone per step with a scan).
fn remember_scan(last: &mut Option<std::sync::Arc<drivers::LaserScan>>, frames: &[SensorFrame]) {
    let scan = frames.iter().rev().find_map(|f| match f {
        SensorFrame::Laser(scan) => Some(scan),
        _ => None,
    });
    if let Some(scan) = scan {
        *last = Some(std::sync::Arc::new(scan.clone()));
    }
}

/// Seen share of the free area the engine knows: its own estimate of the camera coverage.
pub(super) fn known_coverage(engine: &Engine) -> f64 {
    let (seen, free) = engine.camera_coverage_counts();
    if free > 0 {
        seen as f64 / free as f64
    } else {
        0.0
    }
}

/// Moves `target_s` (the mission time to reach) on by the wall time since `last_advance`
/// at `speed`, catching up at most [`MAX_CATCH_UP_S`] of wall time.
fn pace(target_s: &mut f64, last_advance: &mut Instant, now_s: f64, speed: Speed) {
    let now = Instant::now();
    let elapsed_s = now
        .duration_since(*last_advance)
        .as_secs_f64()
        .min(MAX_CATCH_UP_S);
    *last_advance = now;
    *target_s = match speed {
        Speed::Factor(f) => target_s.max(now_s - f * MAX_CATCH_UP_S) + f * elapsed_s,
        Speed::Max => f64::INFINITY,
    };
}
