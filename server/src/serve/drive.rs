//! The robot a served mission drives: the built-in simulator, stepped against wall time at the
//! mission's speed and measured against its ground truth, or a real robot's driver
//! (`serve --robot`), polled in real time.
//!
//! Real time keeps running while a mission is held (paused, faulted, e-stopped). Mission time
//! leaves the held stretches out, and frames stamped in them are dropped, so the engine sees
//! one continuous mission and its timeouts (no progress, a sweep that takes too long) do not
//! fire on resume.

use std::time::Instant;

use drivers::{ActuatorCommand, DriverError, Pose2, RobotDriver, SensorFrame, Simulator};

use crate::engine::Engine;
use crate::mission::{pump, MissionError, StepReport};

/// The simulator and what only a simulator has.
#[derive(Debug)]
pub(super) struct SimDrive {
    pub sim: Simulator,
    pub truth: drivers::TruthGrid,
    /// Simulated time the mission should have reached by now.
    pub target_s: f64,
    pub last_advance: Instant,
}

/// A real robot, with the bookkeeping that maps its clock to mission time.
#[derive(Debug)]
pub(super) struct RealDrive {
    pub driver: Box<dyn RobotDriver>,
    /// Driver time at the start of the mission.
    start_s: f64,
    /// Driver time spent held, before the current hold.
    held_total_s: f64,
    held_since_s: Option<f64>,
    /// Frames stamped before this driver time were taken while held: dropped.
    accept_from_s: f64,
    pan_rad: f64,
    distance_m: f64,
    last_odom: Option<Pose2>,
}

#[derive(Debug)]
pub(super) enum Drive {
    Sim(SimDrive),
    Real(RealDrive),
}

impl RealDrive {
    /// A mission starting now; frames already queued in the driver are from before it.
    pub fn new(mut driver: Box<dyn RobotDriver>) -> Self {
        let mut frames = Vec::new();
        // What the driver queued before the mission is not the mission's; a poll error
        // shows again on the first step, where it fails the mission.
        let _ = driver.poll(&mut frames);
        let start_s = driver.now_s();
        Self {
            driver,
            start_s,
            held_total_s: 0.0,
            held_since_s: None,
            accept_from_s: start_s,
            pan_rad: 0.0,
            distance_m: 0.0,
            last_odom: None,
        }
    }

    /// Mission time: driver time since the start, less the held stretches.
    pub fn time_s(&self) -> f64 {
        let now_s = self.held_since_s.unwrap_or_else(|| self.driver.now_s());
        (now_s - self.start_s - self.held_total_s).max(0.0)
    }

    /// Starts or ends a hold.
    pub fn set_held(&mut self, held: bool) {
        let now_s = self.driver.now_s();
        match (held, self.held_since_s) {
            (true, None) => self.held_since_s = Some(now_s),
            (false, Some(since_s)) => {
                self.held_total_s += (now_s - since_s).max(0.0);
                self.held_since_s = None;
                self.accept_from_s = now_s;
            }
            _ => {}
        }
    }

    /// One real-time step: the frames that arrived, through the engine, its commands out.
    pub fn step(
        &mut self,
        engine: &mut Engine,
        frames: &mut Vec<SensorFrame>,
    ) -> Result<StepReport, MissionError> {
        let offset_s = self.start_s + self.held_total_s;
        let accept_from_s = self.accept_from_s;
        let (pan, distance, last_odom) =
            (&mut self.pan_rad, &mut self.distance_m, &mut self.last_odom);
        pump(self.driver.as_mut(), engine, frames, |frame| {
            if frame.stamp_s() < accept_from_s {
                return false;
            }
            match frame {
                SensorFrame::Camera(c) => *pan = c.pan_rad,
                SensorFrame::Odometry(o) => {
                    if let Some(p) = last_odom {
                        *distance += p.distance_to(&o.pose);
                    }
                    *last_odom = Some(o.pose);
                }
                _ => {}
            }
            frame.shift_stamp_s(-offset_s);
            true
        })
    }

    /// While held or idle: what arrives is dropped, so that queues stay short.
    pub fn drain(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        frames.clear();
        let r = self.driver.poll(frames);
        frames.clear();
        r
    }

    pub fn pan_rad(&self) -> f64 {
        self.pan_rad
    }

    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    pub fn into_driver(self) -> Box<dyn RobotDriver> {
        self.driver
    }
}

impl Drive {
    pub fn time_s(&self) -> f64 {
        match self {
            Self::Sim(s) => s.sim.time_s(),
            Self::Real(r) => r.time_s(),
        }
    }

    pub fn pan_rad(&self) -> f64 {
        match self {
            Self::Sim(s) => s.sim.pan_rad(),
            Self::Real(r) => r.pan_rad(),
        }
    }

    pub fn distance_m(&self) -> f64 {
        match self {
            Self::Sim(s) => s.sim.distance_travelled_m(),
            Self::Real(r) => r.distance_m(),
        }
    }

    /// Contacts; a real robot does not report them.
    pub fn collisions(&self) -> u64 {
        match self {
            Self::Sim(s) => s.sim.collisions(),
            Self::Real(_) => 0,
        }
    }

    pub fn truth(&self) -> Option<&drivers::TruthGrid> {
        match self {
            Self::Sim(s) => Some(&s.truth),
            Self::Real(_) => None,
        }
    }

    pub fn driver(&mut self) -> &mut dyn RobotDriver {
        match self {
            Self::Sim(s) => &mut s.sim,
            Self::Real(r) => r.driver.as_mut(),
        }
    }

    pub fn stop_robot(&mut self) -> Result<(), DriverError> {
        self.driver().send(&ActuatorCommand::Stop)
    }

    /// Starts or ends a hold. The simulator does not step while held; a real robot's clock
    /// keeps running and mission time leaves the hold out.
    pub fn set_held(&mut self, held: bool) {
        match self {
            Self::Sim(s) => {
                if !held {
                    s.target_s = s.sim.time_s();
                    s.last_advance = Instant::now();
                }
            }
            Self::Real(r) => r.set_held(held),
        }
    }
}
