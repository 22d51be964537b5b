//! The robot-facing side of mission control.
//!
//! - [`types`]: sensor frames and actuator commands, in SI units.
//! - [`detection`]: what an object detector reports for one image.
//! - [`spec`]: what a robot is (size, limits, sensors).
//! - [`driver`]: the [`RobotDriver`] trait, the only way to a robot.
//! - [`estop`]: the emergency stop's latch and the drivers' any-thread [`StopHandle`].
//! - [`odometry_noise`]: the odometry drift model (simulator and log replay).
//! - [`health`]: how a driver's links stand (up, reconnecting, silent).
//! - [`stamped_history`]: recent stamped samples, giving a frame the pose (or head angle) at
//!   its own stamp, with the one gap policy every driver shares.
//! - [`hardware`]: the real robot: [`HardwareRobot`](hardware::HardwareRobot) over a P2OS
//!   base, a SICK laser and a VISCA head (TCP or serial), the protocol codecs, and (feature
//!   `test-support`) simulated peers of each device for tests (`docs/hardware.md`).
//! - [`robot_file`]: the robot file (`serve --robot`): which driver, wiring, limits.
//! - [`world`]: world files (JSON or ROS map_server YAML) and their ground truth.
//! - [`input`]: bounded file reads and the YAML nesting check every input format uses.
//! - [`sim`]: the built-in simulator, a [`RobotDriver`] over a [`World`].
//! - [`rosbridge`]: a ROS robot (ROS 1 or 2) through a rosbridge v2 WebSocket server, a
//!   [`RobotDriver`] ([`RosbridgeRobot`]); with (feature `test-support`) a simulated
//!   rosbridge peer for tests.
//! - [`vision`] (feature `vision`, on by default): object recognition on camera images with
//!   OpenCV, the synthetic camera, real camera sources.
//! - [`camera`] (feature `vision`): a real camera on any driver: each frame given the pan
//!   angle and pose at which it was taken and recognised ([`camera::attach`],
//!   `docs/hardware.md`, "Camera").

// Tests may unwrap: a panic there is a failed test, which is what we want.

#[cfg(feature = "vision")]
pub mod camera;
pub mod detection;
pub mod driver;
pub mod estop;
pub mod field_check;
pub mod hardware;
pub mod health;
pub mod input;
pub mod odometry_noise;
pub mod robot_file;
pub mod rosbridge;
pub mod scan_guard;
pub mod sim;
pub mod spec;
pub mod stamped_history;
#[cfg(any(test, feature = "test-support"))]
pub mod test_support;
pub mod types;
#[cfg(feature = "vision")]
pub mod vision;
pub mod world;

pub use detection::{Detection, Detections, ImageCrop};
pub use driver::{DriverError, RobotDriver};
pub use estop::{EstopLatch, StopHandle};
pub use health::{DeviceHealth, DriverHealth, FrameCounts, LinkState, PowerHealth};
pub use odometry_noise::{relative_pose, OdometryNoise};
pub use robot_file::{DriverKind, RobotFile, RobotFileError};
pub use rosbridge::{RosbridgeConfig, RosbridgeRobot};
pub use scan_guard::ScanGuard;
pub use sim::{CameraImageConfig, DetectorModel, SimConfig, SimError, SimResume, Simulator};
pub use spec::{CameraSpec, LaserSpec, RobotSpec};
pub use types::{
    lerp_angle, wrap_angle, ActuatorCommand, CameraState, LaserScan, Odometry, Pose2, SensorFrame,
    VelocityCommand,
};
pub use world::{TruthGrid, World, WorldError, WorldObject, WorldRoom, WorldZone, WorldZoneKind};
