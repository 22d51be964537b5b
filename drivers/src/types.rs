//! Sensor frames and actuator commands exchanged between a robot driver and the engine.
//!
//! Frames: world/odometry frame is x right, y up, angles counter-clockwise in radians.
//! Every frame carries `stamp_s`, the driver's clock in seconds.

use nalgebra::{Isometry2, Point2, Vector2};
use serde::{Deserialize, Serialize};

/// A planar pose: position in metres, heading in radians (counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose2 {
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    pub fn position(&self) -> Point2<f64> {
        Point2::new(self.x, self.y)
    }

    /// `parent_from_self` as an isometry: maps points in this pose's frame to the parent frame.
    pub fn to_isometry(&self) -> Isometry2<f64> {
        Isometry2::new(Vector2::new(self.x, self.y), self.theta)
    }

    pub fn from_isometry(iso: &Isometry2<f64>) -> Self {
        Self::new(iso.translation.x, iso.translation.y, iso.rotation.angle())
    }

    /// `self ∘ other`: `other` expressed in this pose's frame, composed into the parent frame.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        Self::from_isometry(&(self.to_isometry() * other.to_isometry()))
    }

    pub fn distance_to(&self, other: &Pose2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }

    /// The pose a fraction `f` of the way to `to`: position on the straight line, heading on
    /// the shortest arc (interpolating two stamped poses).
    pub fn lerp(&self, to: &Pose2, f: f64) -> Pose2 {
        Pose2::new(
            self.x + f * (to.x - self.x),
            self.y + f * (to.y - self.y),
            lerp_angle(self.theta, to.theta, f),
        )
    }
}

/// `a + f (b - a)` on the shortest arc, wrapped to (-pi, pi].
pub fn lerp_angle(a_rad: f64, b_rad: f64, f: f64) -> f64 {
    wrap_angle(a_rad + f * wrap_angle(b_rad - a_rad))
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_angle(angle_rad: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut a = angle_rad % two_pi;
    if a <= -std::f64::consts::PI {
        a += two_pi;
    } else if a > std::f64::consts::PI {
        a -= two_pi;
    }
    a
}

/// One planar laser scan, beams ordered counter-clockwise (right to left).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LaserScan {
    pub stamp_s: f64,
    /// Robot pose in the odometry frame at `stamp_s` (drivers interpolate odometry to the scan
    /// time, as CARMEN logs do), so the engine never has to synchronise two streams.
    pub pose_in_odom: Pose2,
    /// Mounting pose of the scanner on the robot (`robot_from_laser`).
    pub laser_in_robot: Pose2,
    /// Angle of the first beam in the laser frame.
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
    /// One range per beam. `+inf` or a value `>= range_max_m` means no return: the beam saw
    /// free space up to `range_max_m`. NaN (or a value below `range_min_m`) is unknown: the
    /// beam may have been stopped by something too close to measure; it never clears cells,
    /// and many of them ahead slow or stop the robot ([`crate::scan_guard`]).
    pub ranges_m: Vec<f32>,
}

impl LaserScan {
    pub fn beam_angle_rad(&self, index: usize) -> f64 {
        self.angle_min_rad + self.angle_increment_rad * index as f64
    }
}

/// Wheel odometry: pose in the odometry frame and measured velocities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Odometry {
    pub stamp_s: f64,
    pub pose: Pose2,
    pub linear_m_s: f64,
    pub angular_rad_s: f64,
}

/// Where the pan-tilt head points, relative to the robot's heading (positive pan = left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CameraState {
    pub stamp_s: f64,
    pub pan_rad: f64,
    pub tilt_rad: f64,
    /// Pose of the head's pan axis in the odometry frame when the head was at this angle:
    /// the robot's pose composed with `CameraSpec::head_in_robot` (the robot's own pose for
    /// a head at the centre).
    pub pose_in_odom: Pose2,
}

/// Everything a driver reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum SensorFrame {
    Odometry(Odometry),
    Laser(LaserScan),
    Camera(CameraState),
    /// The object detector's output for one image.
    Detections(crate::detection::Detections),
}

impl SensorFrame {
    /// Moves the frame's stamp by `dt_s` (onto another clock).
    pub fn shift_stamp_s(&mut self, dt_s: f64) {
        match self {
            Self::Odometry(o) => o.stamp_s += dt_s,
            Self::Laser(l) => l.stamp_s += dt_s,
            Self::Camera(c) => c.stamp_s += dt_s,
            Self::Detections(d) => d.stamp_s += dt_s,
        }
    }

    pub fn stamp_s(&self) -> f64 {
        match self {
            Self::Odometry(o) => o.stamp_s,
            Self::Laser(l) => l.stamp_s,
            Self::Camera(c) => c.stamp_s,
            Self::Detections(d) => d.stamp_s,
        }
    }
}

/// Base velocity in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct VelocityCommand {
    pub linear_m_s: f64,
    pub angular_rad_s: f64,
}

impl VelocityCommand {
    pub const STOP: Self = Self {
        linear_m_s: 0.0,
        angular_rad_s: 0.0,
    };

    pub fn is_finite(&self) -> bool {
        self.linear_m_s.is_finite() && self.angular_rad_s.is_finite()
    }

    /// What a driver sends for this command, the one rule of every driver: a stop when any
    /// component is not finite (NaN or infinite is a fault upstream, never a wish for full
    /// speed), else each component clamped to plus or minus its limit. A limit that is
    /// negative or NaN allows no motion (configurations refuse such limits; this must not
    /// panic either way).
    pub fn clamped(&self, max_linear_m_s: f64, max_angular_rad_s: f64) -> Self {
        if !self.is_finite() {
            return Self::STOP;
        }
        // `>=` is false for NaN, so `f64::clamp` always gets `-limit <= limit`.
        let limit = |max: f64| if max >= 0.0 { max } else { 0.0 };
        let (lin, ang) = (limit(max_linear_m_s), limit(max_angular_rad_s));
        Self {
            linear_m_s: self.linear_m_s.clamp(-lin, lin),
            angular_rad_s: self.angular_rad_s.clamp(-ang, ang),
        }
    }
}

/// Everything the engine can ask of a robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ActuatorCommand {
    /// Drive the base; drivers clamp to the robot's limits.
    Velocity(VelocityCommand),
    /// Move the camera head to an absolute pan angle (relative to the robot's heading);
    /// the head moves at its own rate and reports its angle in [`CameraState`] frames.
    Pan { pan_rad: f64 },
    /// Stop the base now.
    Stop,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(linear_m_s: f64, angular_rad_s: f64) -> VelocityCommand {
        VelocityCommand {
            linear_m_s,
            angular_rad_s,
        }
    }

    #[test]
    fn velocities_are_clamped_to_the_limits() {
        assert_eq!(v(5.0, -9.0).clamped(0.4, 1.0), v(0.4, -1.0));
        assert_eq!(v(-3.0, 0.2).clamped(0.4, 1.0), v(-0.4, 0.2));
        assert_eq!(v(0.1, -0.5).clamped(0.4, 1.0), v(0.1, -0.5));
        assert_eq!(v(0.3, 0.3).clamped(f64::INFINITY, 0.1), v(0.3, 0.1));
        // Bad limits never panic and never let the robot move.
        assert_eq!(v(0.3, 0.3).clamped(-1.0, f64::NAN), VelocityCommand::STOP);
    }

    #[test]
    fn any_component_that_is_not_finite_stops() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(
                v(bad, 0.5).clamped(0.4, 1.0),
                VelocityCommand::STOP,
                "{bad}"
            );
            assert_eq!(
                v(0.2, bad).clamped(0.4, 1.0),
                VelocityCommand::STOP,
                "{bad}"
            );
            assert_eq!(
                v(bad, bad).clamped(0.4, 1.0),
                VelocityCommand::STOP,
                "{bad}"
            );
            assert!(!v(bad, 0.0).is_finite() && !v(0.0, bad).is_finite());
        }
        assert!(v(1e300, -1e300).is_finite());
    }

    /// The simulator and the rosbridge driver clamped infinity to the limit: full speed.
    #[test]
    fn an_infinite_velocity_stops_instead_of_driving_at_the_limit() {
        assert_eq!(
            v(f64::INFINITY, 0.0).clamped(0.4, 1.0),
            VelocityCommand::STOP
        );
        assert_eq!(
            v(0.0, f64::NEG_INFINITY).clamped(0.4, 1.0),
            VelocityCommand::STOP
        );
    }

    /// The hardware driver zeroed only the bad component and kept the other.
    #[test]
    fn a_nan_in_one_component_stops_both() {
        assert_eq!(v(f64::NAN, 0.8).clamped(0.4, 1.0), VelocityCommand::STOP);
        assert_eq!(v(0.3, f64::NAN).clamped(0.4, 1.0), VelocityCommand::STOP);
    }
}
