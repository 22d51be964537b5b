//! The simulator as a [`RobotDriver`]: commands in, frames out.

use super::Simulator;
use crate::driver::{DriverError, RobotDriver};
use crate::spec::RobotSpec;
use crate::types::{ActuatorCommand, SensorFrame, VelocityCommand};

impl RobotDriver for Simulator {
    fn spec(&self) -> &RobotSpec {
        &self.config.robot
    }

    fn now_s(&self) -> f64 {
        self.time_s()
    }

    fn send(&mut self, command: &ActuatorCommand) -> Result<(), DriverError> {
        let spec = &self.config.robot;
        match *command {
            ActuatorCommand::Velocity(v) => {
                if !v.is_finite() {
                    self.rejected_commands += 1;
                }
                self.command = v.clamped(spec.max_linear_m_s, spec.max_angular_rad_s);
            }
            ActuatorCommand::Pan { pan_rad } => {
                if pan_rad.is_nan() {
                    self.rejected_commands += 1;
                } else {
                    let cam = &spec.camera;
                    self.pan_target_rad = pan_rad.clamp(cam.pan_min_rad, cam.pan_max_rad);
                }
            }
            // An immediate stop, not limited by deceleration: it is the safety command.
            ActuatorCommand::Stop => {
                self.command = VelocityCommand::STOP;
                self.velocity = VelocityCommand::STOP;
            }
        }
        Ok(())
    }

    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        frames.append(&mut self.queue);
        Ok(())
    }
}
