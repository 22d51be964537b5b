//! The thread that owns the robot (the simulator, or a real robot's driver) and the engine.
//! Clients never touch it directly: commands arrive on a bounded channel and are answered on
//! one-shot channels; what it does is published (a `watch` of the latest [`Live`] and a
//! bounded broadcast of events). Nothing a client does can block it.
//!
//! Each turn of its loop: commands; the emergency stop's latch; the real robot's health
//! (a fault holds the mission, recovery releases it); a step of the mission, or, while it is
//! held, a drain of the robot's frames; a publication every 100 ms.

use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use drivers::{EstopLatch, RobotDriver};
use tokio::sync::{broadcast, oneshot, watch};

use super::error::ApiError;
use super::live::Live;
use super::messages::{EventKind, EventMsg};
use super::rooms_worker::RoomsWorker;
use super::served::Mission;
use super::setup::MissionSetup;
use super::speed::Speed;
use super::status::{MissionStatus, RobotStatus};

mod controls;
mod corrections;
pub use corrections::{correction_error, CorrectionCommand};
mod operator;
pub use operator::OperatorCommand;
mod rooms;
mod safety;
pub(super) mod saving;
use engine::Weights;

pub type Reply<T> = oneshot::Sender<Result<T, ApiError>>;

/// What a client can ask of the mission thread.
#[derive(Debug)]
pub enum Control {
    Start(Box<MissionSetup>, Reply<MissionStatus>),
    Stop(Reply<MissionStatus>),
    Pause(Reply<MissionStatus>),
    Resume(Reply<MissionStatus>),
    /// The latch is already set by the caller; this makes the thread act on it now.
    Estop(Reply<MissionStatus>),
    Release(Reply<MissionStatus>),
    Patch {
        weights: Option<Weights>,
        speed: Option<Speed>,
        reply: Reply<MissionStatus>,
    },
    /// An edit of the operator's zones (serve/zones.rs), answered with all of them.
    Zones(super::zones::ZoneEdit, Reply<Vec<engine::map::zones::Zone>>),
    /// A change of the operator's parameters (`serve/parameters.rs`).
    Parameters(engine::parameters::ParameterChanges, Reply<MissionStatus>),
    /// Send the robot somewhere, bring it home, set home (`mission_thread/operator.rs`).
    Operator(OperatorCommand, Reply<MissionStatus>),
    /// The operator's correction of the map (`mission_thread/corrections.rs`).
    Correct(CorrectionCommand, Reply<engine::CorrectionRecord>),
    Shutdown,
}

/// A real robot for the server to drive (`serve --robot`).
#[derive(Debug)]
pub struct RealRobot {
    /// The robot file's name.
    pub name: String,
    /// `hardware` or `rosbridge`.
    pub driver_kind: &'static str,
    pub driver: Box<dyn RobotDriver>,
}

/// Publications per wall second.
const PUBLISH_PERIOD: Duration = Duration::from_millis(100);
/// How often a real robot is polled.
const REAL_POLL_PERIOD: Duration = Duration::from_millis(10);
/// While the emergency stop is engaged, `Stop` goes out this often (a driver that lost the
/// first one, or a base that woke up, gets it again).
const ESTOP_REPEAT: Duration = Duration::from_millis(100);
pub(super) const ROOMS_PERIOD: Duration = Duration::from_secs(2);
pub(super) const COVERAGE_PERIOD: Duration = Duration::from_secs(1);
pub(super) const SERIES_PERIOD_S: f64 = 10.0;
/// Commands handled in one turn before the mission steps again: a burst of requests (each
/// bounded work) delays a step by at most this many, and the e-stop latch is read between
/// every two.
const CONTROLS_PER_TURN: usize = 16;

/// The real robot's name and kind, and its driver when no mission holds it.
#[derive(Debug)]
struct RobotSlot {
    name: String,
    /// `None` while a mission's [`Drive::Real`] holds the driver.
    idle: Option<Box<dyn RobotDriver>>,
    /// The last poll error while idle, already logged.
    last_error: Option<String>,
}

#[derive(Debug)]
pub struct MissionThread {
    controls: Receiver<Control>,
    live: watch::Sender<Arc<Live>>,
    events: broadcast::Sender<Arc<EventMsg>>,
    mission: Option<Mission>,
    missions_started: u64,
    publication: Live,
    version: u64,
    idle_speed: Speed,
    robot: Option<RobotSlot>,
    robot_status: RobotStatus,
    /// Engaged by the HTTP handler before it tells this thread, so that the stop does not
    /// wait for the command queue.
    estop_latch: Arc<EstopLatch>,
    /// While the thread holds the robot stopped for the engaged latch, when it last sent
    /// `Stop`; `None` before it has acted on the latch and after the release. The latch
    /// says "engaged" to the handlers, the mission's [`Hold`](super::hold::Hold) says it to
    /// the mission; this is the thread's part: acting once per press, repeating the stop.
    last_estop_stop: Option<Instant>,
    rooms: RoomsWorker,
    /// Where each mission's log goes (`serve --record DIR`); `None`: not recorded.
    record_dir: Option<std::path::PathBuf>,
    /// `serve --replay FILE`: every mission plays this log back instead of simulating.
    replay: Option<std::path::PathBuf>,
    /// Other producers' channels (the Foxglove view's), into the current mission's log.
    pub(super) sink: Option<Arc<crate::recording::McapSink>>,
    /// The mission's latest events, for the snapshot of a page that connects later.
    pub(super) recent: super::recent_events::RecentEvents,
    /// Where missions are saved (`serve --state-dir`) and the thread that writes them.
    pub(super) saver: Option<saving::Saver>,
}

impl MissionThread {
    pub fn new(
        controls: Receiver<Control>,
        live: watch::Sender<Arc<Live>>,
        events: broadcast::Sender<Arc<EventMsg>>,
        idle_speed: Speed,
        robot: Option<RealRobot>,
        estop_latch: Arc<EstopLatch>,
    ) -> std::io::Result<Self> {
        let robot_status = robot
            .as_ref()
            .map_or_else(RobotStatus::default, |r| RobotStatus {
                driver: r.driver_kind,
                name: r.name.clone(),
                ok: false,
                devices: Vec::new(),
            });
        Ok(Self {
            controls,
            live,
            events,
            mission: None,
            missions_started: 0,
            publication: Live::default(),
            version: 0,
            recent: super::recent_events::RecentEvents::default(),
            idle_speed,
            robot: robot.map(|r| RobotSlot {
                name: r.name,
                idle: Some(r.driver),
                last_error: None,
            }),
            robot_status,
            estop_latch,
            last_estop_stop: None,
            rooms: RoomsWorker::spawn()?,
            record_dir: None,
            replay: None,
            sink: None,
            saver: None,
        })
    }

    /// Records every mission from now on into `dir` (docs/mcap.md).
    pub fn record_into(&mut self, dir: Option<std::path::PathBuf>) {
        self.record_dir = dir;
    }

    /// `sink` follows each mission's log from now on.
    pub fn record_sink(&mut self, sink: Arc<crate::recording::McapSink>) {
        self.sink = Some(sink);
    }

    /// Plays `log` back in every mission from now on, instead of the simulator.
    pub fn replay_from(&mut self, log: Option<std::path::PathBuf>) {
        self.replay = log;
    }

    /// Runs until `Shutdown` or until every sender is gone; stops the robot on the way out.
    pub fn run(mut self) {
        self.publish(true);
        let mut last_publish = Instant::now();
        loop {
            let wait = match &self.mission {
                Some(m) if m.hold.is_running() && !m.is_real() => Duration::ZERO,
                _ if self.robot.is_some() => REAL_POLL_PERIOD,
                _ => PUBLISH_PERIOD,
            };
            match self.controls.recv_timeout(wait) {
                Ok(Control::Shutdown) => break,
                Ok(control) => self.handle(control),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            self.check_estop();
            for _ in 1..CONTROLS_PER_TURN {
                let Ok(control) = self.controls.try_recv() else {
                    break;
                };
                if matches!(control, Control::Shutdown) {
                    self.shut_down();
                    return;
                }
                self.handle(control);
                self.check_estop();
            }
            self.supervise_robot();
            let event = match &mut self.mission {
                Some(m) if m.hold.is_running() => m.advance(&self.estop_latch),
                Some(m) => m.drain(),
                None => {
                    self.drain_idle();
                    None
                }
            };
            if let Some(event) = event {
                self.event(event.kind, event.message);
            }
            self.save_if_due();
            if let Some(m) = &mut self.mission {
                if !m.hold.is_active() && m.recorder.is_some() {
                    if let Some(sink) = &self.sink {
                        sink.attach(None);
                    }
                    m.close_recording("mission over");
                }
            }
            // Stepping ends early when the latch is engaged: stop before anything else.
            self.check_estop();
            if last_publish.elapsed() >= PUBLISH_PERIOD {
                self.publish(false);
                last_publish = Instant::now();
            }
            // At a real-time factor, sleep off the rest of the period instead of spinning.
            if let Some(m) = &self.mission {
                if m.hold.is_running() && !m.is_real() && m.speed != Speed::Max {
                    let spare = PUBLISH_PERIOD.saturating_sub(last_publish.elapsed());
                    std::thread::sleep(spare.min(Duration::from_millis(20)));
                }
            }
        }
        self.shut_down();
    }

    fn shut_down(&mut self) {
        self.stop_robot();
        if self.mission.as_ref().is_some_and(|m| m.hold.is_active()) {
            self.save_now("shutdown");
        }
        if let Some(saver) = &mut self.saver {
            saver.writer.finish();
        }
        if let Some(m) = &mut self.mission {
            m.hold.shut_down(&mut m.drive);
            if let Some(sink) = &self.sink {
                sink.attach(None);
            }
            m.close_recording_now("server shut down");
        }
        self.publish(true);
    }

    /// The driver of the robot, wherever it is now (idle, or held by the mission).
    fn driver(&mut self) -> Option<&mut dyn RobotDriver> {
        if let Some(d) = self.robot.as_mut().and_then(|r| r.idle.as_mut()) {
            return Some(d.as_mut());
        }
        self.mission.as_mut().map(|m| m.drive.driver())
    }

    /// An event of the server's own (a command, a hold, a fault): to the clients, and into
    /// the mission's log.
    fn event(&mut self, kind: EventKind, message: String) {
        let event = self.journal(kind, message);
        if let Some(channels) = self.mission.as_mut().and_then(|m| m.recorded.as_mut()) {
            channels.event(&event);
        }
    }

    /// To the server's log and the clients (the engine's events are already in the mission's
    /// log, from its recorded channels).
    fn journal(&mut self, kind: EventKind, message: String) -> Arc<EventMsg> {
        let t = self.mission.as_ref().map_or(0.0, |m| m.drive.time_s());
        // The mission's journal goes to the server's log too, for whoever reads it later.
        tracing::info!(t_s = t, kind = ?kind, "{message}");
        let event = Arc::new(EventMsg { t, kind, message });
        self.recent.push(&event);
        // No receiver is not an error: nobody is watching.
        let _ = self.events.send(event.clone());
        event
    }

    fn status(&self) -> MissionStatus {
        (*self.publication.status).clone()
    }

    /// Builds and sends the next publication; `force` counts as a change of state.
    fn publish(&mut self, force: bool) {
        self.version += 1;
        let version = self.version;
        let mut events = Vec::new();
        let previous = std::mem::take(&mut self.publication);
        let mut next = previous.clone();
        let mut status = match &mut self.mission {
            None => MissionStatus {
                speed: self.idle_speed,
                ..MissionStatus::default()
            },
            Some(m) => {
                m.publish_into(&mut next, version, &mut events);
                m.status()
            }
        };
        self.update_rooms(&mut next);
        next.version = version;
        status.estop = self.last_estop_stop.is_some();
        status.estop_delivery_ms = self
            .estop_latch
            .delivery_delay()
            .map(|d| d.as_secs_f64() * 1e3);
        status.robot = self.robot_status.clone();
        if force
            || status.state != previous.status.state
            || status.mission_id != previous.mission_id
            || !status.robot.same_links(&previous.status.robot)
            || status.estop != previous.status.estop
            || status.operator_goal != previous.status.operator_goal
            || status.home != previous.status.home
        {
            next.status_seq = previous.status_seq + 1;
        }
        next.mission_id = status.mission_id;
        next.status = Arc::new(status);
        self.recent.publish_into(&mut next);
        if let Some(channels) = self.mission.as_mut().and_then(|m| m.recorded.as_mut()) {
            channels.set_status(next.status.clone(), next.status_seq);
            channels.set_rooms(next.rooms.clone(), next.rooms_seq);
        }
        self.publication = next;
        for (kind, message) in events {
            self.journal(kind, message);
        }
        // No receiver left only happens at shutdown.
        let _ = self.live.send(Arc::new(self.publication.clone()));
    }
}

#[cfg(test)]
mod tests;
