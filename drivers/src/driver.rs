//! The one way to a robot. The simulator and every real robot implement [`RobotDriver`];
//! the engine never knows which it is talking to.

use crate::estop::StopHandle;
use crate::health::DriverHealth;
use crate::spec::RobotSpec;
use crate::types::{ActuatorCommand, SensorFrame};

/// A fault reported by a driver.
#[derive(Debug, thiserror::Error)]
pub enum DriverError {
    #[error("robot link lost: {0}")]
    Disconnected(String),
    #[error("device error on {device}: {message}")]
    Device { device: String, message: String },
    #[error("command rejected: {0}")]
    Rejected(String),
}

/// A robot: non-blocking on both sides, so that a real robot whose frames arrive on their own
/// threads and a simulator stepped by its caller fit the same shape.
pub trait RobotDriver: Send + std::fmt::Debug {
    /// Size, limits and sensors of this robot.
    fn spec(&self) -> &RobotSpec;

    /// The driver's clock, in seconds; the stamps of its frames are on this clock.
    fn now_s(&self) -> f64;

    /// Sends one command. Drivers enforce their own limits whatever they are asked
    /// (velocities are clamped, pan angles limited to the head's range).
    fn send(&mut self, command: &ActuatorCommand) -> Result<(), DriverError>;

    /// Appends every frame that arrived since the last call, oldest first. Never blocks.
    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError>;

    /// How the robot's links stand. A real driver reports a dropped or silent link here
    /// (and keeps reconnecting) rather than failing `poll`; the mission stops the robot and
    /// pauses until every link is up. `poll` errors are for faults that cannot heal.
    fn health(&self) -> DriverHealth {
        DriverHealth::default()
    }

    /// A way to stop the base from another thread, for the emergency stop: a driver whose
    /// commands go to a device thread offers one, so that a press reaches the robot even
    /// while the thread that owns the driver is busy. `None` (the simulator, which only moves
    /// when its owner steps it): the owner delivers the stop on its next turn.
    fn stop_handle(&self) -> Option<StopHandle> {
        None
    }
}

/// A boxed driver is a driver, so that wrappers (the camera, say) can hold whichever robot a
/// configuration file named.
impl<D: RobotDriver + ?Sized> RobotDriver for Box<D> {
    fn spec(&self) -> &RobotSpec {
        (**self).spec()
    }

    fn now_s(&self) -> f64 {
        (**self).now_s()
    }

    fn send(&mut self, command: &ActuatorCommand) -> Result<(), DriverError> {
        (**self).send(command)
    }

    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        (**self).poll(frames)
    }

    fn health(&self) -> DriverHealth {
        (**self).health()
    }

    fn stop_handle(&self) -> Option<StopHandle> {
        (**self).stop_handle()
    }
}
