//! Configuration of a [`HardwareRobot`](super::HardwareRobot): which devices, where they are
//! wired, which models, limits and timeouts. Deserialisable (serde, unknown fields are
//! errors) so a robot file can carry it; [`HardwareConfig::validate`] names any bad field.

use serde::{Deserialize, Serialize};

use super::link::LinkConfig;
use super::p2os::BaseModel;
use super::sick::{Dialect, LaserModel};
use super::visca::HeadModel;
use crate::field_check::{self, FieldError};
use crate::spec::RobotSpec;
use crate::types::Pose2;

/// The whole robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardwareConfig {
    pub base: BaseConfig,
    pub laser: LaserConfig,
    /// The pan-tilt head; without one, `Pan` commands are rejected.
    #[serde(default)]
    pub head: Option<HeadConfig>,
    /// Our own speed limits; the driver uses the lower of these and `spec`'s.
    #[serde(default)]
    pub limits: Limits,
    /// The base is stopped when no velocity command came for this long. Default 0.5 s.
    #[serde(default = "default_command_timeout_s")]
    pub command_timeout_s: f64,
    #[serde(default)]
    pub backoff: Backoff,
    /// What the engine plans with. Default: [`RobotSpec::default`] (Pioneer 3-DX class); the
    /// laser's mounting pose and range are taken from `laser`.
    #[serde(default)]
    pub spec: RobotSpec,
}

/// The Pioneer base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseConfig {
    /// Usually a serial port at 9600 (P2OS) or 38400/115200 baud, or a serial bridge's TCP port.
    pub link: LinkConfig,
    pub model: BaseModel,
    /// The base is Silent when no SIP came for this long (P2OS sends one every 100 ms).
    /// Default 0.5 s.
    #[serde(default = "default_base_silent_s")]
    pub silent_timeout_s: f64,
    /// Time between PULSE keep-alives. Default 0.5 s (P2OS's own watchdog is about 2 s).
    #[serde(default = "default_pulse_s")]
    pub pulse_period_s: f64,
    /// Battery voltage below which the base reports a low battery (an operator event), for
    /// firmware that sends its voltage. Default 11.5 V: our choice for a 12 V lead-acid
    /// Pioneer, not a value from a MobileRobots source (docs/hardware.md, "Unconfirmed").
    #[serde(default = "default_low_battery_v")]
    pub low_battery_v: f64,
}

/// The SICK scanner.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LaserConfig {
    /// Usually TCP: LMS1xx default `192.168.0.1:2111` (CoLa A) or `:2112` (CoLa B).
    pub link: LinkConfig,
    pub model: LaserModel,
    pub dialect: Dialect,
    /// Mounting pose of the scanner on the robot (`robot_from_laser`).
    pub laser_in_robot: Pose2,
    /// If set, scans with another number of beams are rejected.
    #[serde(default)]
    pub expected_beams: Option<usize>,
    /// Silent when no valid scan came for this long. Default 0.5 s.
    #[serde(default = "default_laser_silent_s")]
    pub silent_timeout_s: f64,
}

/// The VISCA pan-tilt head.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeadConfig {
    /// Usually a serial port at 9600 baud; `udp` for VISCA over IP (port 52381).
    pub link: LinkConfig,
    pub model: HeadModel,
    /// VISCA camera address, 1-7. Default 1.
    #[serde(default = "default_address")]
    pub address: u8,
    /// Time between position inquiries (each gives one camera frame). Default 0.1 s.
    #[serde(default = "default_inquiry_s")]
    pub inquiry_period_s: f64,
    /// Silent when no position reply came for this long. Default 1.0 s.
    #[serde(default = "default_head_silent_s")]
    pub silent_timeout_s: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Limits {
    /// Default 0.4 m/s.
    pub max_linear_m_s: f64,
    /// Default 1.0 rad/s.
    pub max_angular_rad_s: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_linear_m_s: 0.4,
            max_angular_rad_s: 1.0,
        }
    }
}

/// Reconnection: wait `initial_s`, doubling after each failure up to `max_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Backoff {
    /// Default 0.1 s.
    pub initial_s: f64,
    /// Default 5 s.
    pub max_s: f64,
    /// How long one connect and handshake may take. Default 2 s.
    pub handshake_timeout_s: f64,
}

impl Default for Backoff {
    fn default() -> Self {
        Self {
            initial_s: 0.1,
            max_s: 5.0,
            handshake_timeout_s: 2.0,
        }
    }
}

fn default_command_timeout_s() -> f64 {
    0.5
}
fn default_base_silent_s() -> f64 {
    0.5
}
fn default_pulse_s() -> f64 {
    0.5
}
fn default_low_battery_v() -> f64 {
    11.5
}
fn default_laser_silent_s() -> f64 {
    0.5
}
fn default_address() -> u8 {
    1
}
fn default_inquiry_s() -> f64 {
    0.1
}
fn default_head_silent_s() -> f64 {
    1.0
}

/// A bad setting, naming the field and its value.
pub type ConfigError = FieldError;

const SECTION: &str = "hardware config";

fn check(field: &'static str, value: f64, rule: &'static str, ok: bool) -> Result<(), ConfigError> {
    field_check::check(SECTION, field, value, rule, ok)
}

/// `udp`: whether the device speaks datagrams (only the VISCA head does).
fn check_link(field: &'static str, link: &LinkConfig, udp: bool) -> Result<(), ConfigError> {
    let bad = |rule| FieldError::new(SECTION, field, rule, link);
    match link {
        LinkConfig::Tcp { address } if !address.contains(':') => Err(bad("host:port")),
        LinkConfig::Serial { path, .. } if path.is_empty() => Err(bad("a tty path")),
        LinkConfig::Serial { baud: 0, .. } => Err(bad("a baud rate above 0")),
        LinkConfig::Udp { .. } if !udp => Err(bad("tcp or serial (only the head speaks UDP)")),
        LinkConfig::Udp { address } if !address.contains(':') => Err(bad("host:port")),
        _ => Ok(()),
    }
}

impl HardwareConfig {
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = "positive and finite";
        check_link("base.link", &self.base.link, false)?;
        check_link("laser.link", &self.laser.link, false)?;
        for (field, v) in [
            ("limits.max_linear_m_s", self.limits.max_linear_m_s),
            ("limits.max_angular_rad_s", self.limits.max_angular_rad_s),
            ("command_timeout_s", self.command_timeout_s),
            ("base.silent_timeout_s", self.base.silent_timeout_s),
            ("base.pulse_period_s", self.base.pulse_period_s),
            ("base.low_battery_v", self.base.low_battery_v),
            ("laser.silent_timeout_s", self.laser.silent_timeout_s),
            ("backoff.initial_s", self.backoff.initial_s),
            (
                "backoff.handshake_timeout_s",
                self.backoff.handshake_timeout_s,
            ),
            ("spec.max_linear_m_s", self.spec.max_linear_m_s),
            ("spec.max_angular_rad_s", self.spec.max_angular_rad_s),
        ] {
            check(field, v, positive, v > 0.0)?;
        }
        let b = &self.backoff;
        check(
            "backoff.max_s",
            b.max_s,
            "finite and at least backoff.initial_s",
            b.max_s >= b.initial_s,
        )?;
        field_check::check_pose(SECTION, "laser.laser_in_robot", &self.laser.laser_in_robot)?;
        let head = &self.spec.camera.head_in_robot;
        field_check::check_pose(SECTION, "spec.camera.head_in_robot", head)?;
        if let Some(n) = self.laser.expected_beams {
            check(
                "laser.expected_beams",
                n as f64,
                "2 to 10000",
                (2..=10_000).contains(&n),
            )?;
        }
        if let Some(h) = &self.head {
            check_link("head.link", &h.link, true)?;
            check(
                "head.address",
                f64::from(h.address),
                "1 to 7",
                (1..=7).contains(&h.address),
            )?;
            check(
                "head.inquiry_period_s",
                h.inquiry_period_s,
                positive,
                h.inquiry_period_s > 0.0,
            )?;
            check(
                "head.silent_timeout_s",
                h.silent_timeout_s,
                positive,
                h.silent_timeout_s > 0.0,
            )?;
        }
        Ok(())
    }
}
