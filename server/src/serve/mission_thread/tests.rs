use std::sync::{Arc, Mutex};

use drivers::{ActuatorCommand, DriverError, RobotDriver, RobotSpec, SensorFrame, World};

use super::controls::patch;
use crate::runner::{engine_for, MissionSpec};
use crate::serve::drive::{Drive, RealDrive};
use crate::serve::served::Mission;
use crate::serve::setup::MissionSetup;
use crate::serve::speed::Speed;
use engine::Strategy;

/// A robot whose clock the test moves by hand, and that sends nothing.
#[derive(Debug)]
struct StillRobot {
    spec: RobotSpec,
    now_s: Arc<Mutex<f64>>,
}

impl RobotDriver for StillRobot {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn now_s(&self) -> f64 {
        *self.now_s.lock().unwrap()
    }

    fn send(&mut self, _: &ActuatorCommand) -> Result<(), DriverError> {
        Ok(())
    }

    fn poll(&mut self, _: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        Ok(())
    }
}

fn real_mission(now_s: Arc<Mutex<f64>>) -> Mission {
    let world = World::builtin("pacom").unwrap().unwrap();
    let spec = MissionSpec::new(world, Strategy::Combined, 1);
    let robot = StillRobot {
        spec: RobotSpec::default(),
        now_s,
    };
    let engine = engine_for(&spec, robot.spec.clone()).unwrap();
    let drive = Drive::Real(RealDrive::new(Box::new(robot)));
    let setup = MissionSetup {
        spec,
        speed: Speed::Factor(1.0),
    };
    Mission::new(setup, "robot".into(), engine, drive, 1, false)
}

/// Regression: a PATCH of the speed on a paused real robot called `drive.set_held(false)`,
/// ending the mission clock's hold, so the rest of the pause counted as mission time.
#[test]
fn patching_the_speed_of_a_paused_real_robot_keeps_the_pause_out_of_mission_time() {
    let now_s = Arc::new(Mutex::new(100.0));
    let mut m = real_mission(now_s.clone());
    *now_s.lock().unwrap() = 110.0;
    assert_eq!(m.drive.time_s(), 10.0);
    m.paused = true;
    m.update_hold();
    *now_s.lock().unwrap() = 115.0;
    patch(&mut m, None, Some(Speed::Factor(1.0))).unwrap();
    *now_s.lock().unwrap() = 130.0;
    assert_eq!(m.drive.time_s(), 10.0, "still paused: mission time stands");
    m.paused = false;
    m.update_hold();
    *now_s.lock().unwrap() = 135.0;
    assert_eq!(m.drive.time_s(), 15.0, "the whole pause is left out");
}
