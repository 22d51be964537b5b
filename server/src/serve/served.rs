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
        Self {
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
        }
    }

    pub(super) fn is_real(&self) -> bool {
        matches!(self.drive, Drive::Real(_))
    }

    /// Steps toward the wall-clock target (the simulator) or takes what the robot sent (a
    /// real robot); returns an event when the mission fails.
    pub(super) fn advance(&mut self, estop: &drivers::EstopLatch) -> Option<EventMsg> {
        let result = match &mut self.drive {
            Drive::Sim(s) => {
                let now = Instant::now();
                let elapsed_s = now
                    .duration_since(s.last_advance)
                    .as_secs_f64()
                    .min(MAX_CATCH_UP_S);
                s.last_advance = now;
                let sim_now = s.sim.time_s();
                s.target_s = match self.speed {
                    Speed::Factor(f) => {
                        s.target_s.max(sim_now - f * MAX_CATCH_UP_S) + f * elapsed_s
                    }
                    Speed::Max => f64::INFINITY,
                };
                let started = Instant::now();
                let mut result = Ok(());
                // The latch is read before every step: a press waits for one step at most.
                while s.sim.time_s() < s.target_s
                    && started.elapsed() < STEP_BUDGET
                    && self.engine.outcome().is_none()
                    && !estop.is_engaged()
                {
                    s.sim.step();
                    let step =
                        crate::runner::pump(&mut s.sim, &mut self.engine, &mut self.frames, |_| {
                            true
                        });
                    if let Err(e) = step {
                        result = Err(e);
                        break;
                    }
                    remember_scan(&mut self.last_scan, &self.frames);
                }
                result
            }
            Drive::Real(r) => {
                let step = r.step(&mut self.engine, &mut self.frames).map(|_| ());
                remember_scan(&mut self.last_scan, &self.frames);
                step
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
            ..MissionStatus::default()
        }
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
