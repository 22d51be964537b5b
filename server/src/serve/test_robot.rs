//! A real robot for unit tests: its clock moves only when the test says, and it sends
//! nothing. What the mission clock does over it is then exact.

use std::sync::{Arc, Mutex};

use drivers::{ActuatorCommand, DriverError, RobotDriver, RobotSpec, SensorFrame, World};

use super::drive::{Drive, RealDrive};
use super::served::Mission;
use super::setup::MissionSetup;
use super::speed::Speed;
use crate::runner::{engine_for, MissionSpec};
use engine::Strategy;

/// The robot's clock, shared with the test.
#[derive(Debug, Clone)]
pub(super) struct Clock(Arc<Mutex<f64>>);

impl Clock {
    pub fn new(now_s: f64) -> Self {
        Self(Arc::new(Mutex::new(now_s)))
    }

    pub fn set(&self, now_s: f64) {
        *self.0.lock().unwrap() = now_s;
    }

    fn get(&self) -> f64 {
        *self.0.lock().unwrap()
    }
}

#[derive(Debug)]
struct StillRobot {
    spec: RobotSpec,
    clock: Clock,
}

impl RobotDriver for StillRobot {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn now_s(&self) -> f64 {
        self.clock.get()
    }

    fn send(&mut self, _: &ActuatorCommand) -> Result<(), DriverError> {
        Ok(())
    }

    fn poll(&mut self, _: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        Ok(())
    }
}

/// A real robot's drive, its mission starting at the clock's time now.
pub(super) fn real_drive(clock: &Clock) -> Drive {
    let robot = StillRobot {
        spec: RobotSpec::default(),
        clock: clock.clone(),
    };
    Drive::Real(RealDrive::new(Box::new(robot)))
}

/// A mission over [`real_drive`].
pub(super) fn real_mission(clock: &Clock) -> Mission {
    let world = World::builtin("pacom").unwrap().unwrap();
    let spec = MissionSpec::new(world, Strategy::Combined, 1);
    let drive = real_drive(clock);
    let engine = engine_for(&spec, RobotSpec::default()).unwrap();
    let setup = MissionSetup {
        spec,
        speed: Speed::Factor(1.0),
        continues: None,
    };
    Mission::new(setup, "robot".into(), engine, drive, 1)
}
