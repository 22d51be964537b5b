//! What a [`RosbridgeRobot`](super::RosbridgeRobot) connects to and how it behaves, and the
//! errors a bad setting gives.

use serde::{Deserialize, Serialize};

use crate::field_check::{self, FieldError};
use crate::spec::CameraSpec;
use crate::types::Pose2;

/// Where the robot's odometry comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OdomSource {
    /// `nav_msgs/Odometry` on `odom_topic`.
    Odometry,
    /// The `odom_frame` → `base_frame` transform on `/tf` (`tf2_msgs/TFMessage`).
    Tf,
}

/// Exponential reconnect backoff: `initial_s`, then times `factor` per failed attempt, at most
/// `max_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BackoffConfig {
    /// Default 0.5 s.
    pub initial_s: f64,
    /// Default 5 s.
    pub max_s: f64,
    /// Default 2.
    pub factor: f64,
}

impl Default for BackoffConfig {
    fn default() -> Self {
        Self {
            initial_s: 0.5,
            max_s: 5.0,
            factor: 2.0,
        }
    }
}

impl BackoffConfig {
    /// The wait after `failures` failed attempts in a row (at least 1).
    pub fn delay_s(&self, failures: u32) -> f64 {
        let exponent = failures.saturating_sub(1).min(64) as i32;
        (self.initial_s * self.factor.powi(exponent)).min(self.max_s)
    }
}

/// A ROS robot behind a rosbridge v2 server. Every field has a default
/// ([`RosbridgeConfig::default`]); see `docs/rosbridge.md`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RosbridgeConfig {
    /// The rosbridge WebSocket server. Default `ws://127.0.0.1:9090` (plain `ws://` only).
    pub url: String,
    /// `sensor_msgs/LaserScan` topic. Default `/scan`.
    pub scan_topic: String,
    /// Default [`OdomSource::Odometry`].
    pub odom_source: OdomSource,
    /// `nav_msgs/Odometry` topic when `odom_source` is `odometry`. Default `/odom`.
    pub odom_topic: String,
    /// `tf2_msgs/TFMessage` topic when `odom_source` is `tf`. Default `/tf`.
    pub tf_topic: String,
    /// Parent frame of the odometry transform. Default `odom`.
    pub odom_frame: String,
    /// Child frame of the odometry transform. Default `base_link`.
    pub base_frame: String,
    /// `geometry_msgs/Twist` topic the base listens on. Default `/cmd_vel`.
    pub cmd_vel_topic: String,
    /// Mounting pose of the scanner on the robot (`robot_from_laser`). Default at the centre.
    pub laser_in_robot: Pose2,
    /// Take the mount from static TF instead: the chain from the scan's `header.frame_id`
    /// to `base_frame` on `tf_static_topic` (an upside-down scanner is turned upright).
    /// Scans are refused until it is known. Default false.
    pub laser_from_tf: bool,
    /// Default `/tf_static`.
    pub tf_static_topic: String,
    /// Radius of the robot's circular footprint. Default 0.25 m.
    pub radius_m: f64,
    /// Commands are clamped to ±this. Default 0.4 m/s.
    pub max_linear_m_s: f64,
    /// Commands are clamped to ±this. Default 1.0 rad/s.
    pub max_angular_rad_s: f64,
    /// A zero Twist goes out when no command came for this long. Default 0.5 s.
    pub command_timeout_s: f64,
    /// The last command is published again every this often, as base controllers expect a
    /// steady stream. Default 0.1 s (10 Hz).
    pub command_period_s: f64,
    /// A topic silent for longer than this is reported `Silent`. Default 1.0 s.
    pub silence_timeout_s: f64,
    /// rosbridge `throttle_rate` of the subscriptions, in milliseconds; 0 for none. Default 0.
    pub throttle_rate_ms: u32,
    /// rosbridge `queue_length` of the subscriptions; 0 leaves it to the server. Default 1.
    pub queue_length: u32,
    /// Nothing at all received for this long (no message, no pong to our pings, sent after
    /// a third of it): the link is taken as dead and reconnected. Default 3 s.
    pub link_timeout_s: f64,
    /// TCP connect and WebSocket handshake limit. Default 2 s.
    pub connect_timeout_s: f64,
    pub backoff: BackoffConfig,
    /// A pan head is not part of a generic ROS robot. With this set, its pan angle (radians,
    /// positive left, relative to the base) is read from a `std_msgs/Float64` here, and
    /// reported in `CameraState`s; without, the camera is reported fixed at pan 0. Default
    /// none.
    pub pan_topic: Option<String>,
    /// Where `Pan` commands go, as a `std_msgs/Float64` target angle clamped to
    /// `camera.pan_min_rad ..= camera.pan_max_rad`; without, they are ignored. Default none.
    pub pan_command_topic: Option<String>,
    /// The camera's optics and pan limits. Default [`crate::RobotSpec::default`]'s camera.
    pub camera: CameraSpec,
}

impl Default for RosbridgeConfig {
    fn default() -> Self {
        Self {
            url: "ws://127.0.0.1:9090".into(),
            scan_topic: "/scan".into(),
            odom_source: OdomSource::Odometry,
            odom_topic: "/odom".into(),
            tf_topic: "/tf".into(),
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
            cmd_vel_topic: "/cmd_vel".into(),
            laser_in_robot: Pose2::default(),
            laser_from_tf: false,
            tf_static_topic: "/tf_static".into(),
            radius_m: 0.25,
            max_linear_m_s: 0.4,
            max_angular_rad_s: 1.0,
            command_timeout_s: 0.5,
            command_period_s: 0.1,
            silence_timeout_s: 1.0,
            throttle_rate_ms: 0,
            queue_length: 1,
            link_timeout_s: 3.0,
            connect_timeout_s: 2.0,
            backoff: BackoffConfig::default(),
            pan_topic: None,
            pan_command_topic: None,
            camera: crate::spec::RobotSpec::default().camera,
        }
    }
}

/// A setting the driver cannot work with.
pub type ConfigError = FieldError;

const SECTION: &str = "rosbridge config";

fn check(field: &'static str, value: f64, rule: &'static str, ok: bool) -> Result<(), ConfigError> {
    field_check::check(SECTION, field, value, rule, ok)
}

/// A topic name as ROS accepts it: starts with `/` (we subscribe globally), no spaces.
fn check_topic(field: &'static str, topic: &str) -> Result<(), ConfigError> {
    let ok = topic.len() > 1
        && topic.starts_with('/')
        && topic
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "/_~".contains(c));
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(
            SECTION,
            field,
            "a ROS topic name starting with / (letters, digits, _ and /)",
            format!("{topic:?}"),
        ))
    }
}

impl RosbridgeConfig {
    /// Checks every value the driver depends on.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !self.url.starts_with("ws://") || super::connection::host_port(&self.url).is_none() {
            return Err(FieldError::new(
                SECTION,
                "url",
                "a ws://host:port URL (wss:// is not supported)",
                format!("{:?}", self.url),
            ));
        }
        check_topic("scan_topic", &self.scan_topic)?;
        check_topic("odom_topic", &self.odom_topic)?;
        check_topic("tf_topic", &self.tf_topic)?;
        check_topic("tf_static_topic", &self.tf_static_topic)?;
        check_topic("cmd_vel_topic", &self.cmd_vel_topic)?;
        if let Some(t) = &self.pan_topic {
            check_topic("pan_topic", t)?;
        }
        if let Some(t) = &self.pan_command_topic {
            check_topic("pan_command_topic", t)?;
        }
        let cam = &self.camera;
        check("camera.pan_min_rad", cam.pan_min_rad, "finite", true)?;
        let finite = if cam.head_in_robot.is_finite() {
            0.0
        } else {
            f64::NAN
        };
        check("camera.head_in_robot", finite, "finite", true)?;
        check(
            "camera.pan_max_rad",
            cam.pan_max_rad,
            "finite and at least camera.pan_min_rad",
            cam.pan_max_rad >= cam.pan_min_rad,
        )?;
        for (field, frame) in [
            ("odom_frame", &self.odom_frame),
            ("base_frame", &self.base_frame),
        ] {
            if frame.trim_matches('/').is_empty() {
                return Err(FieldError::new(
                    SECTION,
                    field,
                    "a TF frame name",
                    format!("{frame:?}"),
                ));
            }
        }
        let positive = "positive and finite";
        for (field, v) in [
            ("radius_m", self.radius_m),
            ("max_linear_m_s", self.max_linear_m_s),
            ("max_angular_rad_s", self.max_angular_rad_s),
            ("command_timeout_s", self.command_timeout_s),
            ("command_period_s", self.command_period_s),
            ("silence_timeout_s", self.silence_timeout_s),
            ("connect_timeout_s", self.connect_timeout_s),
            ("link_timeout_s", self.link_timeout_s),
            ("backoff.initial_s", self.backoff.initial_s),
            ("backoff.max_s", self.backoff.max_s),
        ] {
            check(field, v, positive, v > 0.0)?;
        }
        // Durations are made from these; bound them so no conversion can overflow.
        for (field, v) in [
            ("connect_timeout_s", self.connect_timeout_s),
            ("backoff.max_s", self.backoff.max_s),
        ] {
            check(field, v, "at most 3600 s", v <= 3600.0)?;
        }
        let f = self.backoff.factor;
        check("backoff.factor", f, "at least 1 and finite", f >= 1.0)?;
        field_check::check_pose(SECTION, "laser_in_robot", &self.laser_in_robot)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_parse_from_empty_json() {
        RosbridgeConfig::default().validate().unwrap();
        let c: RosbridgeConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(c, RosbridgeConfig::default());
        assert_eq!(c.command_timeout_s, 0.5);
    }

    #[test]
    fn unknown_fields_are_refused() {
        let e = serde_json::from_str::<RosbridgeConfig>(r#"{"scan_topc": "/scan"}"#).unwrap_err();
        assert!(e.to_string().contains("scan_topc"), "{e}");
    }

    #[test]
    fn errors_name_field_and_value() {
        let bad = |f: fn(&mut RosbridgeConfig)| {
            let mut c = RosbridgeConfig::default();
            f(&mut c);
            c.validate().unwrap_err()
        };
        let e = bad(|c| c.url = "wss://robot:9090".into());
        assert_eq!(e.field, "url");
        assert!(e.to_string().contains("wss://robot:9090"), "{e}");
        let e = bad(|c| c.max_linear_m_s = -1.0);
        assert_eq!((e.field, e.value.as_str()), ("max_linear_m_s", "-1"));
        let e = bad(|c| c.scan_topic = "scan".into());
        assert_eq!(e.field, "scan_topic");
        let e = bad(|c| c.pan_topic = Some("/pan head".into()));
        assert_eq!((e.field, e.value.as_str()), ("pan_topic", "\"/pan head\""));
        let e = bad(|c| c.camera.pan_max_rad = -3.0);
        assert_eq!(e.field, "camera.pan_max_rad");
        let e = bad(|c| c.backoff.factor = 0.5);
        assert_eq!(e.field, "backoff.factor");
        let e = bad(|c| c.laser_in_robot.x = f64::NAN);
        assert_eq!(e.field, "laser_in_robot");
        let e = bad(|c| c.connect_timeout_s = 1e30);
        assert_eq!(e.field, "connect_timeout_s");
        let e = bad(|c| c.command_timeout_s = f64::INFINITY);
        assert_eq!(e.field, "command_timeout_s");
    }

    #[test]
    fn backoff_grows_to_its_limit() {
        let b = BackoffConfig::default();
        let d: Vec<f64> = (1..=6).map(|n| b.delay_s(n)).collect();
        assert_eq!(d, vec![0.5, 1.0, 2.0, 4.0, 5.0, 5.0]);
        assert_eq!(b.delay_s(u32::MAX), 5.0);
    }
}
