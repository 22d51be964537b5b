//! Simulator settings and the errors a bad setting gives.

use serde::{Deserialize, Serialize};

use crate::field_check::{self, FieldError};

use super::camera_image::CameraImageConfig;
use super::detector::DetectorModel;
use crate::odometry_noise::OdometryNoise;
use crate::spec::RobotSpec;

/// How the simulator runs. Every field has a documented default ([`SimConfig::default`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// The simulated robot. Default: [`RobotSpec::default`] (Pioneer 3-DX, SICK LMS, pan head).
    pub robot: RobotSpec,
    /// Fixed simulation step. Default 0.05 s (20 Hz odometry and camera frames).
    pub dt_s: f64,
    /// Time between laser scans; must be at least `dt_s`. Default 0.1 s (10 Hz).
    pub laser_period_s: f64,
    /// Time between object detector frames (camera images), from t = 0; must be at least
    /// `dt_s`. Default 0.5 s (2 Hz, what the paper's recogniser managed per image).
    pub detection_period_s: f64,
    /// The object detector's error model. Default: [`DetectorModel::default`].
    pub detector: DetectorModel,
    /// Odometry drift (see `odometry_noise.rs` and docs/worlds.md). Default: on, with
    /// [`OdometryNoise::default`]'s values.
    pub odometry: OdometryNoise,
    /// Where detections come from. Default `None`: the error model `detector`, fast. `Some`:
    /// the synthetic camera composes each image and the OpenCV recogniser (feature `vision`)
    /// reads it; `detector.enabled` and `detection_period_s` still apply.
    pub camera: Option<CameraImageConfig>,
    /// Seed of every noise source: the laser draws from stream 0 of a ChaCha8 generator with
    /// this seed, the detector and the odometry from streams of their own. Default 0.
    pub seed: u64,
    /// How fast the base's linear speed may change. Default 1.0 m/s².
    pub max_linear_accel_m_s2: f64,
    /// How fast the base's turn rate may change. Default 3.0 rad/s².
    pub max_angular_accel_rad_s2: f64,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            robot: RobotSpec::default(),
            dt_s: 0.05,
            laser_period_s: 0.1,
            detection_period_s: 0.5,
            detector: DetectorModel::default(),
            odometry: OdometryNoise::default(),
            camera: None,
            seed: 0,
            max_linear_accel_m_s2: 1.0,
            max_angular_accel_rad_s2: 3.0,
        }
    }
}

/// Most beams a scan may have; far above any real scanner, low enough to bound the work.
const MAX_BEAMS: f64 = 100_000.0;

/// Why a simulator could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Config(#[from] FieldError),
    #[error("simulator world {world}: {reason}")]
    World { world: String, reason: String },
    /// The synthetic camera or its recogniser could not be set up (message of the cause).
    #[error("simulator camera: {0}")]
    Camera(String),
}

pub(super) const SECTION: &str = "simulator config";

pub(super) fn require(
    field: &'static str,
    value: f64,
    rule: &'static str,
    ok: bool,
) -> Result<(), SimError> {
    Ok(field_check::check(SECTION, field, value, rule, ok)?)
}

impl SimConfig {
    /// Checks every value the simulator depends on.
    pub fn validate(&self) -> Result<(), SimError> {
        let positive = "positive and finite";
        let r = &self.robot;
        let l = &r.laser;
        let c = &r.camera;
        require("dt_s", self.dt_s, positive, self.dt_s > 0.0)?;
        require(
            "laser_period_s",
            self.laser_period_s,
            "finite and at least dt_s",
            self.laser_period_s >= self.dt_s,
        )?;
        require(
            "detection_period_s",
            self.detection_period_s,
            "finite and at least dt_s",
            self.detection_period_s >= self.dt_s,
        )?;
        for (field, v) in [
            ("max_linear_accel_m_s2", self.max_linear_accel_m_s2),
            ("max_angular_accel_rad_s2", self.max_angular_accel_rad_s2),
            ("robot.radius_m", r.radius_m),
            ("robot.max_linear_m_s", r.max_linear_m_s),
            ("robot.max_angular_rad_s", r.max_angular_rad_s),
            ("robot.laser.fov_rad", l.fov_rad),
            ("robot.laser.angle_increment_rad", l.angle_increment_rad),
            ("robot.laser.range_max_m", l.range_max_m),
            ("robot.camera.pan_rate_rad_s", c.pan_rate_rad_s),
        ] {
            require(field, v, positive, v > 0.0)?;
        }
        let mount = c.head_in_robot;
        require(
            "robot.camera.head_in_robot",
            if mount.is_finite() { 0.0 } else { f64::NAN },
            "finite",
            true,
        )?;
        require(
            "robot.laser.fov_rad",
            l.fov_rad,
            "at most 2 pi",
            l.fov_rad <= std::f64::consts::TAU + 1e-9,
        )?;
        let beams = l.fov_rad / l.angle_increment_rad;
        require(
            "robot.laser.angle_increment_rad",
            l.angle_increment_rad,
            "large enough for at most 100000 beams",
            beams <= MAX_BEAMS,
        )?;
        require(
            "robot.laser.range_min_m",
            l.range_min_m,
            "non-negative and below range_max_m",
            l.range_min_m >= 0.0 && l.range_min_m < l.range_max_m,
        )?;
        require(
            "robot.laser.range_noise_m",
            l.range_noise_m,
            "non-negative and finite",
            l.range_noise_m >= 0.0,
        )?;
        let m = l.laser_in_robot;
        require(
            "robot.laser.laser_in_robot",
            if m.is_finite() { 0.0 } else { f64::NAN },
            "finite",
            true,
        )?;
        require("robot.camera.pan_min_rad", c.pan_min_rad, "finite", true)?;
        require(
            "robot.camera.pan_max_rad",
            c.pan_max_rad,
            "finite and at least pan_min_rad",
            c.pan_max_rad >= c.pan_min_rad,
        )?;
        // The detector's focal length needs tan(hfov / 2) finite and positive.
        require(
            "robot.camera.hfov_rad",
            c.hfov_rad,
            "positive and below pi",
            c.hfov_rad > 0.0 && c.hfov_rad < std::f64::consts::PI,
        )?;
        require(
            "robot.camera.perception_max_m",
            c.perception_max_m,
            positive,
            c.perception_max_m > 0.0,
        )?;
        require(
            "robot.camera.perception_min_m",
            c.perception_min_m,
            "non-negative and below perception_max_m",
            c.perception_min_m >= 0.0 && c.perception_min_m < c.perception_max_m,
        )?;
        self.odometry.check().map_err(|(field, rule, value)| {
            FieldError::new(SECTION, odometry_field(field), rule, value)
        })?;
        if let Some(camera) = &self.camera {
            camera.validate()?;
        }
        self.detector.validate()
    }
}

/// The config path of an odometry field (errors name fields by their full path).
fn odometry_field(field: &str) -> &'static str {
    match field {
        "translation_sigma_per_sqrt_m" => "odometry.translation_sigma_per_sqrt_m",
        "rotation_sigma_per_sqrt_rad" => "odometry.rotation_sigma_per_sqrt_rad",
        "rotation_sigma_per_sqrt_m" => "odometry.rotation_sigma_per_sqrt_m",
        "translation_scale_bias" => "odometry.translation_scale_bias",
        "rotation_scale_bias" => "odometry.rotation_scale_bias",
        _ => "odometry.heading_bias_rad_per_m",
    }
}
