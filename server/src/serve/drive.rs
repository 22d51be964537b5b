//! The robot a served mission drives: the built-in simulator, stepped against wall time at the
//! mission's speed and measured against its ground truth, or a real robot's driver
//! (`serve --robot`), polled in real time.
//!
//! Real time keeps running while a mission is held (paused, faulted, e-stopped). Mission time
//! leaves the held stretches out, and frames stamped in them are dropped, so the engine sees
//! one continuous mission and its timeouts (no progress, a sweep that takes too long) do not
//! fire on resume.

use std::time::Instant;

use drivers::{ActuatorCommand, DriverError, RobotDriver, SensorFrame, Simulator};

use crate::runner::frame_tally::FrameTally;
use crate::runner::{pump_recorded, MissionError, StepReport};
use engine::Engine;

/// The simulator and what only a simulator has.
#[derive(Debug)]
pub(super) struct SimDrive {
    pub sim: Simulator,
    pub truth: drivers::TruthGrid,
    /// Simulated time the mission should have reached by now.
    pub target_s: f64,
    pub last_advance: Instant,
}

/// A real robot, and the clock that maps its time to mission time.
#[derive(Debug)]
pub(super) struct RealDrive {
    pub driver: Box<dyn RobotDriver>,
    clock: MissionClock,
}

/// Mission time on a real robot's clock, and what it lets through to the engine.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct MissionClock {
    /// Driver time at the start of the mission.
    start_s: f64,
    /// Driver time spent held, before the current hold.
    held_total_s: f64,
    held_since_s: Option<f64>,
    /// Frames stamped before this driver time were taken before the start or while held.
    accept_from_s: f64,
    tally: FrameTally,
}

impl MissionClock {
    pub fn new(start_s: f64) -> Self {
        Self {
            start_s,
            held_total_s: 0.0,
            held_since_s: None,
            accept_from_s: start_s,
            tally: FrameTally::default(),
        }
    }

    /// Mission time at driver time `now_s`: time since the start, less the held stretches.
    pub fn time_s(&self, now_s: f64) -> f64 {
        let now_s = self.held_since_s.unwrap_or(now_s);
        (now_s - self.start_s - self.held_total_s).max(0.0)
    }

    /// Starts or ends a hold at driver time `now_s`.
    pub fn set_held(&mut self, held: bool, now_s: f64) {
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

    /// Whether `frame` goes to the engine; if so, restamped in mission time.
    pub fn admit(&mut self, frame: &mut SensorFrame) -> bool {
        if self.held_since_s.is_some() || frame.stamp_s() < self.accept_from_s {
            return false;
        }
        self.tally.observe(frame);
        frame.shift_stamp_s(-(self.start_s + self.held_total_s));
        true
    }
}

impl RealDrive {
    /// A mission starting now; frames already queued in the driver are from before it.
    pub fn new(mut driver: Box<dyn RobotDriver>) -> Self {
        let mut frames = Vec::new();
        // What the driver queued before the mission is not the mission's; a poll error
        // shows again on the first step, where it fails the mission.
        let _ = driver.poll(&mut frames);
        let clock = MissionClock::new(driver.now_s());
        Self { driver, clock }
    }

    /// A continued mission starting now at mission time `mission_s` (its frames stamped from
    /// there on, as the saved engine expects).
    pub fn continuing(driver: Box<dyn RobotDriver>, mission_s: f64) -> Self {
        let mut drive = Self::new(driver);
        let now_s = drive.driver.now_s();
        drive.clock = MissionClock {
            start_s: now_s - mission_s.max(0.0),
            accept_from_s: now_s,
            ..MissionClock::new(now_s)
        };
        drive
    }

    pub fn time_s(&self) -> f64 {
        self.clock.time_s(self.driver.now_s())
    }

    pub fn set_held(&mut self, held: bool) {
        let now_s = self.driver.now_s();
        self.clock.set_held(held, now_s);
    }

    /// One real-time step: the frames that arrived, through the engine, its commands out.
    pub fn step(
        &mut self,
        engine: &mut Engine,
        frames: &mut Vec<SensorFrame>,
        recorder: Option<&mut crate::recording::Recorder>,
    ) -> Result<StepReport, MissionError> {
        let clock = &mut self.clock;
        pump_recorded(
            self.driver.as_mut(),
            engine,
            frames,
            |f| clock.admit(f),
            recorder,
        )
    }

    /// While held or idle: what arrives is dropped, so that queues stay short.
    pub fn drain(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        frames.clear();
        let r = self.driver.poll(frames);
        frames.clear();
        r
    }

    pub fn pan_rad(&self) -> f64 {
        self.clock.tally.pan_rad
    }

    pub fn distance_m(&self) -> f64 {
        self.clock.tally.distance_m
    }

    pub fn into_driver(self) -> Box<dyn RobotDriver> {
        self.driver
    }
}

/// A mission log played back (`serve --replay`), paced like the simulator.
#[derive(Debug)]
pub(super) struct ReplayDrive {
    pub source: crate::recording::source::LogSource,
    pub target_s: f64,
    pub last_advance: Instant,
}

#[derive(Debug)]
pub(super) enum Drive {
    /// Boxed: a simulator is large, a driver handle small.
    Sim(Box<SimDrive>),
    Real(RealDrive),
    Replay(Box<ReplayDrive>),
}

impl Drive {
    pub fn time_s(&self) -> f64 {
        match self {
            Self::Sim(s) => s.sim.time_s(),
            Self::Real(r) => r.time_s(),
            Self::Replay(p) => p.source.time_s(),
        }
    }

    pub fn pan_rad(&self) -> f64 {
        match self {
            Self::Sim(s) => s.sim.pan_rad(),
            Self::Real(r) => r.pan_rad(),
            Self::Replay(p) => p.source.pan_rad(),
        }
    }

    pub fn distance_m(&self) -> f64 {
        match self {
            Self::Sim(s) => s.sim.distance_travelled_m(),
            Self::Real(r) => r.distance_m(),
            Self::Replay(p) => p.source.distance_m(),
        }
    }

    /// Contacts; a real robot does not report them.
    pub fn collisions(&self) -> u64 {
        match self {
            Self::Sim(s) => s.sim.collisions(),
            Self::Real(_) | Self::Replay(_) => 0,
        }
    }

    pub fn truth(&self) -> Option<&drivers::TruthGrid> {
        match self {
            Self::Sim(s) => Some(&s.truth),
            Self::Real(_) | Self::Replay(_) => None,
        }
    }

    pub fn driver(&mut self) -> &mut dyn RobotDriver {
        match self {
            Self::Sim(s) => &mut s.sim,
            Self::Real(r) => r.driver.as_mut(),
            Self::Replay(p) => &mut p.source,
        }
    }

    pub fn stop_robot(&mut self) -> Result<(), DriverError> {
        self.driver().send(&ActuatorCommand::Stop)
    }

    /// From now on at a new speed, without catching up on the old one. Holds are left as
    /// they are (a real robot's clock has no pace to restart).
    pub fn restart_pacing(&mut self) {
        match self {
            Self::Sim(s) => {
                s.target_s = s.sim.time_s();
                s.last_advance = Instant::now();
            }
            Self::Replay(p) => {
                p.target_s = p.source.time_s();
                p.last_advance = Instant::now();
            }
            Self::Real(_) => {}
        }
    }

    /// Starts or ends a hold. The simulator does not step while held; a real robot's clock
    /// keeps running and mission time leaves the hold out.
    pub fn set_held(&mut self, held: bool) {
        match self {
            Self::Sim(_) | Self::Replay(_) if !held => self.restart_pacing(),
            Self::Sim(_) | Self::Replay(_) => {}
            Self::Real(r) => r.set_held(held),
        }
    }
}

#[cfg(test)]
mod tests {
    use drivers::{CameraState, Odometry, Pose2};

    use super::*;

    fn odometry(stamp_s: f64, x: f64) -> SensorFrame {
        SensorFrame::Odometry(Odometry {
            stamp_s,
            pose: Pose2::new(x, 0.0, 0.0),
            linear_m_s: 0.0,
            angular_rad_s: 0.0,
        })
    }

    #[test]
    fn mission_time_leaves_holds_out_and_frames_from_a_hold_are_dropped() {
        let mut clock = MissionClock::new(100.0);
        let mut f = odometry(99.9, 0.0);
        assert!(!clock.admit(&mut f), "queued before the start");
        let mut f = odometry(102.0, 1.0);
        assert!(clock.admit(&mut f));
        assert!((f.stamp_s() - 2.0).abs() < 1e-12);
        assert!((clock.time_s(103.0) - 3.0).abs() < 1e-12);

        // Held from 103 to 110: mission time stands still, nothing gets through.
        clock.set_held(true, 103.0);
        assert!((clock.time_s(108.0) - 3.0).abs() < 1e-12);
        assert!(!clock.admit(&mut odometry(104.0, 5.0)));
        clock.set_held(false, 110.0);
        // A frame stamped inside the hold but delivered late is dropped too.
        assert!(!clock.admit(&mut odometry(109.0, 5.0)));
        let mut f = odometry(111.0, 1.5);
        assert!(clock.admit(&mut f));
        assert!((f.stamp_s() - 4.0).abs() < 1e-12, "{}", f.stamp_s());
        assert!((clock.time_s(112.0) - 5.0).abs() < 1e-12);
        // The distance counts admitted odometry only: 1.0 -> 1.5.
        assert!((clock.tally.distance_m - 0.5).abs() < 1e-12);
    }

    #[test]
    fn holds_do_not_nest_and_the_pan_follows_camera_frames() {
        let mut clock = MissionClock::new(0.0);
        clock.set_held(true, 1.0);
        clock.set_held(true, 2.0);
        clock.set_held(false, 4.0);
        clock.set_held(false, 5.0);
        assert!((clock.time_s(6.0) - 3.0).abs() < 1e-12);
        let mut c = SensorFrame::Camera(CameraState {
            stamp_s: 6.0,
            pan_rad: 0.7,
            tilt_rad: 0.0,
            pose_in_odom: Pose2::default(),
        });
        assert!(clock.admit(&mut c));
        assert!((clock.tally.pan_rad - 0.7).abs() < 1e-12);
    }
}
