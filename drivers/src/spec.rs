//! What a robot is: its size, speed limits and sensors. Drivers report it; the engine plans with it.

use serde::{Deserialize, Serialize};

use crate::types::Pose2;

/// Laser scanner geometry. In a file, a missing field takes [`RobotSpec::default`]'s value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LaserSpec {
    /// Total field of view, centred on the scanner's x axis.
    pub fov_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
    /// Standard deviation of the Gaussian range noise.
    pub range_noise_m: f64,
    pub laser_in_robot: Pose2,
}

impl LaserSpec {
    pub fn beam_count(&self) -> usize {
        (self.fov_rad / self.angle_increment_rad).round() as usize + 1
    }
}

/// Pan-tilt camera geometry and the distances at which objects can be recognised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraSpec {
    /// Horizontal field of view.
    pub hfov_rad: f64,
    pub pan_min_rad: f64,
    pub pan_max_rad: f64,
    /// Head speed while panning.
    pub pan_rate_rad_s: f64,
    /// Objects closer than this are too large / out of focus to recognise.
    pub perception_min_m: f64,
    /// Objects farther than this are too small in the image to recognise.
    pub perception_max_m: f64,
    /// Where the head's pan axis sits on the robot (`robot_from_head`; its heading is the
    /// camera's direction at pan 0). Default at the centre, facing forward. Drivers report
    /// camera poses through it (`CameraState::pose_in_odom`, `Detections::pose_in_odom`).
    pub head_in_robot: Pose2,
}

/// The robot as a whole. In a file, a missing field takes [`RobotSpec::default`]'s value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotSpec {
    /// Radius of the circular footprint.
    pub radius_m: f64,
    pub max_linear_m_s: f64,
    pub max_angular_rad_s: f64,
    pub laser: LaserSpec,
    pub camera: CameraSpec,
}

impl Default for RobotSpec {
    /// A Pioneer 3-DX with a SICK LMS and a pan-tilt camera, as in the paper.
    fn default() -> Self {
        Self {
            radius_m: 0.25,
            max_linear_m_s: 0.4,
            max_angular_rad_s: 1.0,
            laser: LaserSpec {
                fov_rad: std::f64::consts::PI,
                angle_increment_rad: 0.5_f64.to_radians(),
                range_min_m: 0.05,
                range_max_m: 8.0,
                range_noise_m: 0.01,
                laser_in_robot: Pose2::new(0.0, 0.0, 0.0),
            },
            camera: CameraSpec {
                hfov_rad: 50.0_f64.to_radians(),
                pan_min_rad: -std::f64::consts::FRAC_PI_2,
                pan_max_rad: std::f64::consts::FRAC_PI_2,
                pan_rate_rad_s: 60.0_f64.to_radians(),
                perception_min_m: 0.5,
                perception_max_m: 3.0,
                head_in_robot: Pose2::new(0.0, 0.0, 0.0),
            },
        }
    }
}

impl Default for LaserSpec {
    fn default() -> Self {
        RobotSpec::default().laser
    }
}

impl Default for CameraSpec {
    fn default() -> Self {
        RobotSpec::default().camera
    }
}
