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

use drivers::{ActuatorCommand, EstopLatch, RobotDriver};
use tokio::sync::{broadcast, oneshot, watch};

use super::drive::{Drive, RealDrive, SimDrive};
use super::error::ApiError;
use super::live::Live;
use super::messages::{EventKind, EventMsg, RoomsMsg};
use super::rooms_worker::{Job, RoomsWorker};
use super::served::Mission;
use super::setup::MissionSetup;
use super::speed::Speed;
use super::status::{MissionStatus, RobotStatus};
use crate::engine::Weights;
use crate::mission::{engine_for, Stepper};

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
    estopped: bool,
    last_estop_stop: Option<Instant>,
    rooms: RoomsWorker,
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
            idle_speed,
            robot: robot.map(|r| RobotSlot {
                name: r.name,
                idle: Some(r.driver),
                last_error: None,
            }),
            robot_status,
            estop_latch,
            estopped: false,
            last_estop_stop: None,
            rooms: RoomsWorker::spawn()?,
        })
    }

    /// Runs until `Shutdown` or until every sender is gone; stops the robot on the way out.
    pub fn run(mut self) {
        self.publish(true);
        let mut last_publish = Instant::now();
        loop {
            let wait = match &self.mission {
                Some(m) if m.is_running() && !m.is_real() => Duration::ZERO,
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
                Some(m) if m.is_running() => m.advance(&self.estop_latch),
                Some(m) => m.drain(),
                None => {
                    self.drain_idle();
                    None
                }
            };
            if let Some(event) = event {
                let _ = self.events.send(Arc::new(event));
            }
            // Stepping ends early when the latch is engaged: stop before anything else.
            self.check_estop();
            if last_publish.elapsed() >= PUBLISH_PERIOD {
                self.publish(false);
                last_publish = Instant::now();
            }
            // At a real-time factor, sleep off the rest of the period instead of spinning.
            if let Some(m) = &self.mission {
                if m.is_running() && !m.is_real() && m.speed != Speed::Max {
                    let spare = PUBLISH_PERIOD.saturating_sub(last_publish.elapsed());
                    std::thread::sleep(spare.min(Duration::from_millis(20)));
                }
            }
        }
        self.shut_down();
    }

    fn shut_down(&mut self) {
        self.stop_robot();
        if let Some(m) = &mut self.mission {
            m.stopped = m.stopped || m.is_running();
            m.paused = false;
            m.update_hold();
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

    /// Best effort: a driver that cannot send now is down, and holds its base stopped itself.
    fn stop_robot(&mut self) {
        let sent = self
            .driver()
            .is_some_and(|d| d.send(&ActuatorCommand::Stop).is_ok());
        // Without a robot (no mission, simulator) nothing can move: delivered.
        if sent || self.robot.is_none() {
            self.estop_latch.mark_delivered();
        }
    }

    /// Without a mission, the robot's frames are dropped; a poll error is logged once
    /// until it changes (the loop turns 100 times a second).
    fn drain_idle(&mut self) {
        let Some(slot) = self.robot.as_mut() else {
            return;
        };
        let Some(d) = slot.idle.as_mut() else {
            return;
        };
        let mut frames = Vec::new();
        match d.poll(&mut frames) {
            Ok(()) => slot.last_error = None,
            Err(e) => {
                let message = e.to_string();
                if slot.last_error.as_deref() != Some(message.as_str()) {
                    tracing::warn!("robot {}: {message}", slot.name);
                    slot.last_error = Some(message);
                }
            }
        }
    }

    /// Engages the emergency stop the moment its latch is set, and keeps the robot stopped.
    fn check_estop(&mut self) {
        let latched = self.estop_latch.is_engaged();
        if latched && !self.estopped {
            // The robot first; the bookkeeping and the publication after.
            self.stop_robot();
            self.last_estop_stop = Some(Instant::now());
            self.estopped = true;
            if let Some(m) = &mut self.mission {
                m.estopped = true;
                m.update_hold();
            }
            self.event(
                EventKind::EstopEngaged,
                "emergency stop: the robot is stopped and held until released".into(),
            );
            self.publish(true);
        }
        if self.estopped
            && self
                .last_estop_stop
                .is_none_or(|at| at.elapsed() >= ESTOP_REPEAT)
        {
            self.stop_robot();
            self.last_estop_stop = Some(Instant::now());
        }
    }

    /// Reads the real robot's health: a fault holds the mission (robot stopped), recovery
    /// releases it where it was.
    fn supervise_robot(&mut self) {
        if self.robot.is_none() {
            return;
        }
        let Some(health) = self.driver().map(|d| d.health()) else {
            return;
        };
        let ok = health.is_ok();
        let reason = fault_reason(&health);
        self.robot_status.ok = ok;
        self.robot_status.devices = health.devices;
        let Some(m) = self
            .mission
            .as_mut()
            .filter(|m| m.is_active() && m.is_real())
        else {
            return;
        };
        let mut event = None;
        match (&m.fault, ok) {
            (None, false) => {
                let _ = m.drive.stop_robot();
                m.fault = Some(reason.clone());
                event = Some((
                    EventKind::RobotFault,
                    format!("robot stopped, waiting for it: {reason}"),
                ));
            }
            (Some(_), true) => {
                m.fault = None;
                event = Some((
                    EventKind::RobotRecovered,
                    if m.is_held() {
                        "every link is up again".to_string()
                    } else {
                        "every link is up again: the mission goes on".to_string()
                    },
                ));
            }
            (Some(old), false) if *old != reason => m.fault = Some(reason),
            _ => {}
        }
        m.update_hold();
        if let Some((kind, message)) = event {
            self.event(kind, message);
            self.publish(true);
        }
    }

    fn event(&self, kind: EventKind, message: String) {
        let t = self.mission.as_ref().map_or(0.0, |m| m.drive.time_s());
        // No receiver is not an error: nobody is watching.
        let _ = self.events.send(Arc::new(EventMsg { t, kind, message }));
    }

    /// Answers `reply` with `result` and, when it succeeded, publishes and sends the status.
    fn answer(
        &mut self,
        reply: Reply<MissionStatus>,
        result: Result<Option<(EventKind, String)>, ApiError>,
    ) {
        let result = result.map(|event| {
            if let Some((kind, message)) = event {
                self.event(kind, message);
            }
            self.publish(true);
            self.status()
        });
        let _ = reply.send(result);
    }

    fn handle(&mut self, control: Control) {
        match control {
            Control::Start(setup, reply) => {
                let result = self.start(*setup);
                let _ = reply.send(result);
            }
            Control::Stop(reply) => {
                let result = match &mut self.mission {
                    Some(m) if m.is_active() => {
                        let r = m.drive.stop_robot();
                        m.stopped = true;
                        m.paused = false;
                        m.update_hold();
                        match r {
                            Ok(()) => Ok(Some((
                                EventKind::MissionStopped,
                                "stopped by the operator".into(),
                            ))),
                            Err(e) => Err(ApiError::internal(format!("stopping the robot: {e}"))),
                        }
                    }
                    _ => Err(ApiError::conflict("no mission is running")),
                };
                self.answer(reply, result);
            }
            Control::Pause(reply) => {
                let result = match &mut self.mission {
                    Some(m) if m.is_active() && !m.paused => {
                        m.paused = true;
                        let _ = m.drive.stop_robot();
                        m.update_hold();
                        Ok(Some((EventKind::MissionPaused, "paused".into())))
                    }
                    Some(m) if m.is_active() => {
                        Err(ApiError::conflict("the mission is already paused"))
                    }
                    _ => Err(ApiError::conflict("no mission is running")),
                };
                self.answer(reply, result);
            }
            Control::Resume(reply) => {
                let result = match &mut self.mission {
                    Some(m) if m.is_active() && m.estopped => Err(ApiError::conflict(
                        "the emergency stop is engaged: release it first (POST /api/mission/release)",
                    )),
                    Some(m) if m.is_active() && m.paused => {
                        m.paused = false;
                        m.update_hold();
                        let message = match &m.fault {
                            Some(f) => format!("resumed; still waiting for the robot: {f}"),
                            None => "resumed".into(),
                        };
                        Ok(Some((EventKind::MissionResumed, message)))
                    }
                    _ => Err(ApiError::conflict("no mission is paused")),
                };
                self.answer(reply, result);
            }
            Control::Estop(reply) => {
                // The latch was set by the caller; act on it now rather than next turn.
                self.check_estop();
                self.answer(reply, Ok(None));
            }
            Control::Release(reply) => {
                let result = if self.estopped {
                    self.estop_latch.release();
                    self.estopped = false;
                    let mut message = "emergency stop released".to_string();
                    if let Some(m) = self.mission.as_mut().filter(|m| m.is_active()) {
                        // Released is not resumed: the operator says when the robot moves.
                        m.estopped = false;
                        m.paused = true;
                        m.update_hold();
                        message.push_str(": the mission is paused, resume it to go on");
                    }
                    Ok(Some((EventKind::EstopReleased, message)))
                } else {
                    Err(ApiError::conflict("the emergency stop is not engaged"))
                };
                self.answer(reply, result);
            }
            Control::Patch {
                weights,
                speed,
                reply,
            } => {
                let result = match &mut self.mission {
                    Some(m) if m.is_active() => patch(m, weights, speed).map(|()| None),
                    _ => Err(ApiError::conflict("no mission is running")),
                };
                self.answer(reply, result);
            }
            Control::Shutdown => {}
        }
    }

    fn start(&mut self, setup: MissionSetup) -> Result<MissionStatus, ApiError> {
        if self.mission.as_ref().is_some_and(Mission::is_active) {
            return Err(ApiError::conflict(
                "a mission is already running: stop it first",
            ));
        }
        if self.estopped {
            return Err(ApiError::conflict(
                "the emergency stop is engaged: release it first (POST /api/mission/release)",
            ));
        }
        let (label, engine, drive) = match &self.robot {
            None => {
                let stepper =
                    Stepper::new(&setup.spec).map_err(|e| ApiError::bad_request(e.to_string()))?;
                let (sim, engine) = stepper.into_parts();
                let resolution_m = engine.grid().params().resolution_m;
                let truth = setup.spec.world.truth_grid(resolution_m);
                let drive = Drive::Sim(Box::new(SimDrive {
                    sim,
                    truth,
                    target_s: 0.0,
                    last_advance: Instant::now(),
                }));
                (setup.spec.world.name.clone(), engine, drive)
            }
            Some(slot) => {
                let name = slot.name.clone();
                let (engine, drive) = self.start_real(&setup)?;
                (name, engine, drive)
            }
        };
        self.missions_started += 1;
        self.mission = Some(Mission::new(
            setup,
            label.clone(),
            engine,
            drive,
            self.missions_started,
            false,
        ));
        // A new mission: every client starts over from a snapshot.
        self.publication = Live::default();
        self.event(
            EventKind::MissionStarted,
            format!("mission {} on {label}", self.missions_started),
        );
        self.publish(true);
        Ok(self.status())
    }

    /// Takes the real robot's driver for a new mission; only when every link is up.
    fn start_real(
        &mut self,
        setup: &MissionSetup,
    ) -> Result<(crate::engine::Engine, Drive), ApiError> {
        let health = self
            .driver()
            .map(|d| d.health())
            .ok_or_else(|| ApiError::internal("the robot's driver is gone"))?;
        if !health.is_ok() {
            return Err(ApiError::conflict(format!(
                "the robot is not ready: {}",
                fault_reason(&health)
            )));
        }
        let driver = match self.robot.as_mut().and_then(|r| r.idle.take()) {
            Some(d) => d,
            None => match self.mission.take().map(|m| m.drive) {
                Some(Drive::Real(r)) => r.into_driver(),
                _ => return Err(ApiError::internal("the robot's driver is gone")),
            },
        };
        let drive = RealDrive::new(driver);
        match engine_for(&setup.spec, drive.driver.spec().clone()) {
            Ok(engine) => Ok((engine, Drive::Real(drive))),
            Err(e) => {
                // The driver goes back where the next start finds it.
                if let Some(slot) = &mut self.robot {
                    slot.idle = Some(drive.into_driver());
                }
                Err(ApiError::bad_request(e.to_string()))
            }
        }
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
        status.estop = self.estopped;
        status.estop_delivery_ms = self
            .estop_latch
            .delivery_delay()
            .map(|d| d.as_secs_f64() * 1e3);
        status.robot = self.robot_status.clone();
        if force
            || status.state != previous.status.state
            || status.mission_id != previous.mission_id
            || status.robot != previous.status.robot
            || status.estop != previous.status.estop
        {
            next.status_seq = previous.status_seq + 1;
        }
        next.mission_id = status.mission_id;
        next.status = Arc::new(status);
        self.publication = next;
        for (kind, message) in events {
            self.event(kind, message);
        }
        // No receiver left only happens at shutdown.
        let _ = self.live.send(Arc::new(self.publication.clone()));
    }
}

impl MissionThread {
    /// Picks up a finished room segmentation, and hands the worker the grid about to be
    /// published when the next one is due: every `ROOMS_PERIOD` while the mission is
    /// active, and once more when it is over.
    fn update_rooms(&mut self, next: &mut Live) {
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
        let due = if m.is_active() {
            m.last_rooms.is_none_or(|at| at.elapsed() >= ROOMS_PERIOD)
        } else {
            !m.final_rooms_submitted
        };
        if due && !self.rooms.is_busy() {
            let job = Job {
                mission_id: m.id,
                grid: next.grid.clone(),
                params: m.engine.config().rooms,
            };
            if self.rooms.submit(job) {
                m.last_rooms = Some(Instant::now());
                m.final_rooms_submitted = !m.is_active();
            }
        }
    }
}

/// `PATCH /api/mission` on an active mission.
fn patch(m: &mut Mission, weights: Option<Weights>, speed: Option<Speed>) -> Result<(), ApiError> {
    if speed.is_some_and(|s| s != Speed::Factor(1.0)) && m.is_real() {
        return Err(ApiError::bad_request(
            "speed: a real robot runs in real time (1x only)",
        ));
    }
    if let Some(w) = weights {
        m.engine
            .set_weights(w)
            .map_err(|e| ApiError::bad_request(e.to_string()))?;
        m.setup.spec.weights = w;
    }
    if let Some(s) = speed {
        m.speed = s;
        // From now on at the new speed, without catching up.
        m.drive.set_held(false);
    }
    Ok(())
}

/// The devices that are not up, for the operator: `laser: silent (no scan for 0.6 s)`.
fn fault_reason(health: &drivers::DriverHealth) -> String {
    let parts: Vec<String> = health
        .faults()
        .map(|d| {
            let state = match d.state {
                drivers::LinkState::Up => "up",
                drivers::LinkState::Connecting => "connecting",
                drivers::LinkState::Silent => "silent",
            };
            match &d.last_error {
                Some(e) => format!("{}: {state} ({e})", d.device),
                None => format!("{}: {state}", d.device),
            }
        })
        .collect();
    if parts.is_empty() {
        "no device reported".into()
    } else {
        parts.join("; ")
    }
}
