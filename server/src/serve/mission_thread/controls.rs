//! The commands a client sends the mission thread, each answered on its one-shot channel:
//! start (the simulator or the real robot, once every link is up), stop, pause, resume, the
//! emergency stop and its release, and changes of weights or speed.

use std::time::Instant;

use super::super::drive::{Drive, RealDrive, ReplayDrive, SimDrive};
use super::super::error::ApiError;
use super::super::hold::HoldError;
use super::super::live::Live;
use super::super::messages::EventKind;
use super::super::served::Mission;
use super::super::setup::MissionSetup;
use super::super::speed::Speed;
use super::super::status::MissionStatus;
use super::safety::fault_reason;
use super::{Control, MissionThread, Reply};
use crate::runner::{engine_for, Stepper};
use engine::Weights;

impl MissionThread {
    /// Answers `reply` with `result` and, when it succeeded, publishes and sends the status.
    pub(super) fn answer(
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

    pub(super) fn handle(&mut self, control: Control) {
        match control {
            Control::Start(setup, reply) => {
                let result = self.start(*setup);
                let _ = reply.send(result);
            }
            Control::Stop(reply) => {
                let result = match &mut self.mission {
                    Some(m) => m.hold.stop(&mut m.drive).map(|()| {
                        let message = "stopped by the operator".into();
                        Some((EventKind::MissionStopped, message))
                    }),
                    None => Err(HoldError::NotActive),
                };
                let saved = result.is_ok();
                self.answer(reply, result.map_err(ApiError::from));
                if saved {
                    self.save_now("stopped");
                }
            }
            Control::Pause(reply) => {
                let result = match &mut self.mission {
                    Some(m) => m.hold.pause(&mut m.drive),
                    None => Err(HoldError::NotActive),
                };
                let event = (EventKind::MissionPaused, "paused".into());
                let saved = result.is_ok();
                self.answer(reply, result.map(|()| Some(event)).map_err(ApiError::from));
                if saved {
                    self.save_now("paused");
                }
            }
            Control::Resume(reply) => {
                let result = match &mut self.mission {
                    Some(m) => m.hold.resume(&mut m.drive).map(|()| {
                        let message = match m.hold.fault() {
                            Some(f) => format!("resumed; still waiting for the robot: {f}"),
                            None => "resumed".into(),
                        };
                        Some((EventKind::MissionResumed, message))
                    }),
                    None => Err(HoldError::NotPaused),
                };
                self.answer(reply, result.map_err(ApiError::from));
            }
            Control::Estop(reply) => {
                // The latch was set by the caller; act on it now rather than next turn.
                self.check_estop();
                self.answer(reply, Ok(None));
            }
            Control::Release(reply) => {
                // A latch engaged since the last look is acted on first: a release always
                // follows an engagement the mission has seen.
                self.check_estop();
                let result = if self.last_estop_stop.is_some() {
                    self.estop_latch.release();
                    self.last_estop_stop = None;
                    let mut message = "emergency stop released".to_string();
                    if let Some(m) = &mut self.mission {
                        m.hold.release_estop(&mut m.drive);
                        if m.hold.is_active() {
                            message.push_str(": the mission is paused, resume it to go on");
                        }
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
                    Some(m) if m.hold.is_active() => patch(m, weights, speed).map(|()| None),
                    _ => Err(ApiError::conflict("no mission is running")),
                };
                self.answer(reply, result);
            }
            Control::Zones(edit, reply) => {
                let result = match &mut self.mission {
                    Some(m) if m.hold.is_active() => m.edit_zones(edit),
                    _ => Err(ApiError::conflict("no mission is running")),
                };
                if result.is_ok() {
                    // The engine's ZonesChanged event goes out with this publication.
                    self.publish(true);
                }
                let _ = reply.send(result);
            }
            Control::Parameters(changes, reply) => {
                let result = match &mut self.mission {
                    Some(m) if m.hold.is_active() => m.set_parameters(&changes),
                    _ => Err(ApiError::conflict("no mission is running")),
                };
                self.answer(reply, result);
            }
            Control::Operator(command, reply) => {
                let result = self.operator(command);
                self.answer(reply, result);
            }
            Control::Correct(command, reply) => {
                let result = self.correct(command);
                let _ = reply.send(result);
            }
            Control::Shutdown => {}
        }
    }

    pub(super) fn start(&mut self, setup: MissionSetup) -> Result<MissionStatus, ApiError> {
        if self.mission.as_ref().is_some_and(|m| m.hold.is_active()) {
            return Err(ApiError::conflict(
                "a mission is already running: stop it first",
            ));
        }
        if self.estop_latch.is_engaged() {
            return Err(ApiError::conflict(
                "the emergency stop is engaged: release it first (POST /api/mission/release)",
            ));
        }
        let (label, engine, drive) = match &self.robot {
            None if self.replay.is_some() => self.start_replay()?,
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
        // The previous mission's log, if still open, ends before the next one starts.
        if let Some(m) = &mut self.mission {
            // Detached first, as at a mission's end: nothing logged meanwhile reaches the
            // closed log (it would count as dropped there).
            if let Some(sink) = &self.sink {
                sink.attach(None);
            }
            m.close_recording("next mission started");
        }
        // A replay is not recorded again.
        let record_dir = self
            .record_dir
            .as_deref()
            .filter(|_| !matches!(drive, Drive::Replay(_)));
        let recorder = record_dir.and_then(|dir| {
            let world = matches!(drive, Drive::Sim(_)).then_some(&setup.spec.world);
            let robot = drive_spec(&drive);
            crate::recording::start_served(
                dir,
                self.missions_started,
                &label,
                &setup.spec,
                &engine,
                &robot,
                world,
            )
            .map_err(|e| tracing::warn!("mission {} is not recorded: {e}", self.missions_started))
            .ok()
        });
        if let Some(sink) = &self.sink {
            sink.attach(recorder.as_ref().map(crate::recording::Recorder::queue));
        }
        let head_in_robot = drive_spec(&drive).camera.head_in_robot;
        let mut mission = Mission::new(setup, label.clone(), engine, drive, self.missions_started);
        mission.recorded = recorder.as_ref().map(|r| {
            let sink = crate::recording::McapSink::new(r.queue());
            crate::foxglove::recorded::RecordedChannels::new(sink, head_in_robot)
        });
        mission.recorder = recorder;
        self.mission = Some(mission);
        self.start_saving();
        // A new mission: every client starts over from a snapshot.
        self.publication = Live::default();
        self.event(
            EventKind::MissionStarted,
            format!("mission {} on {label}", self.missions_started),
        );
        self.publish(true);
        Ok(self.status())
    }

    /// The mission of `serve --replay FILE`: the engine the log was recorded with, fed its
    /// frames at the mission's speed.
    fn start_replay(&self) -> Result<(String, engine::Engine, Drive), ApiError> {
        let path = self
            .replay
            .as_deref()
            .ok_or_else(|| ApiError::internal("no log to replay"))?;
        let setup = crate::recording::source::read_setup(path)
            .map_err(|e| ApiError::bad_request(e.to_string()))?;
        let mut engine = engine::Engine::new(setup.config, setup.robot.clone())
            .map_err(|e| ApiError::bad_request(format!("{}: {e}", path.display())))?;
        engine
            .set_zones(setup.zones.clone())
            .map_err(|e| ApiError::bad_request(format!("{}: {e}", path.display())))?;
        let source = crate::recording::source::LogSource::open(path, setup.robot)
            .map_err(|e| ApiError::internal(e.to_string()))?;
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let drive = Drive::Replay(Box::new(ReplayDrive {
            source,
            target_s: 0.0,
            last_advance: Instant::now(),
        }));
        Ok((format!("replay of {name}"), engine, drive))
    }

    /// Takes the real robot's driver for a new mission; only when every link is up.
    pub(super) fn start_real(
        &mut self,
        setup: &MissionSetup,
    ) -> Result<(engine::Engine, Drive), ApiError> {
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
        // A continued mission's clock goes on from the saved mission time.
        let drive = match &setup.spec.start {
            crate::runner::MissionStart::Resume(saved) => {
                RealDrive::continuing(driver, saved.state.now_s)
            }
            _ => RealDrive::new(driver),
        };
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
}

/// `PATCH /api/mission` on an active mission.
pub(super) fn patch(
    m: &mut Mission,
    weights: Option<Weights>,
    speed: Option<Speed>,
) -> Result<(), ApiError> {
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
        // So that a replay of the log changes them at the same frame.
        let t_s = m.drive.time_s();
        if let Some(recorder) = m.recorder.as_mut() {
            recorder.weights(t_s, w);
        }
    }
    if let Some(s) = speed {
        m.speed = s;
        // From now on at the new speed, without catching up; a hold stays a hold.
        m.drive.restart_pacing();
    }
    Ok(())
}

/// The robot a drive drives, as the engine was built for it.
fn drive_spec(drive: &Drive) -> drivers::RobotSpec {
    match drive {
        Drive::Sim(s) => drivers::RobotDriver::spec(&s.sim).clone(),
        Drive::Real(r) => r.driver.spec().clone(),
        Drive::Replay(p) => drivers::RobotDriver::spec(&p.source).clone(),
    }
}
