//! The robot file (`mission-control serve --robot robot.yaml`, docs/robot-file.md): which
//! driver talks to the robot and how it is wired. Exactly one of `hardware` (a P2OS base, a
//! SICK laser and an optional VISCA head) and `rosbridge` (a ROS robot); an optional
//! `camera` whose frames go to the object recogniser. Parsed from text here (the caller
//! reads the file), so every error names the field and what is wrong with it.

use serde::{Deserialize, Serialize};

use crate::driver::RobotDriver;
use crate::hardware::{HardwareConfig, HardwareRobot};
use crate::rosbridge::{RosbridgeConfig, RosbridgeRobot};

/// The whole file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    /// Shown to the operator and in results. Default `robot`.
    #[serde(default = "default_name")]
    pub name: String,
    #[serde(default)]
    pub hardware: Option<HardwareConfig>,
    #[serde(default)]
    pub rosbridge: Option<RosbridgeConfig>,
    /// A camera whose frames are recognised (OpenCV) and tagged with the head's pan angle
    /// and the robot's pose at the moment each was taken (docs/hardware.md, Camera).
    #[cfg(feature = "vision")]
    #[serde(default)]
    pub camera: Option<crate::camera::CameraConfig>,
}

/// Largest robot file, bytes (the shipped examples are under 2 KB). Its nesting is bounded by
/// [`crate::input::MAX_YAML_FLOW_DEPTH`] and [`crate::input::MAX_YAML_INDENT_COLUMNS`].
pub const MAX_ROBOT_FILE_BYTES: u64 = 64 << 10;

fn default_name() -> String {
    "robot".into()
}

/// Why a robot file cannot be used; the message names the field.
#[derive(Debug, thiserror::Error)]
pub enum RobotFileError {
    #[error("{0}")]
    Parse(String),
    #[error("{0}")]
    Invalid(String),
    #[error("cannot start the driver: {0}")]
    Start(String),
}

/// Which driver the file chose.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriverKind {
    Hardware,
    Rosbridge,
}

impl DriverKind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Hardware => "hardware",
            Self::Rosbridge => "rosbridge",
        }
    }
}

impl RobotFile {
    /// Reads (at most [`MAX_ROBOT_FILE_BYTES`], a regular file), parses and validates a
    /// robot file; the error is the reason, the caller names the file.
    pub fn read(path: &std::path::Path) -> Result<Self, RobotFileError> {
        let text = crate::input::read_text_bounded(path, MAX_ROBOT_FILE_BYTES)
            .map_err(RobotFileError::Parse)?;
        Self::parse(&text)
    }

    /// Parses and validates YAML (JSON is YAML too). Text over the size or nesting limits is
    /// refused before the YAML parser sees it (its time grows with the square of the depth).
    pub fn parse(text: &str) -> Result<Self, RobotFileError> {
        if text.len() as u64 > MAX_ROBOT_FILE_BYTES {
            return Err(RobotFileError::Parse(format!(
                "is {} bytes, larger than the limit of {MAX_ROBOT_FILE_BYTES} bytes",
                text.len()
            )));
        }
        crate::input::check_yaml_nesting(text).map_err(RobotFileError::Parse)?;
        let de = serde_yaml_ng::Deserializer::from_str(text);
        let file: RobotFile = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            // Values are quoted in the message; a long one is clipped, not echoed whole.
            let message = crate::input::clip_quoted(&inner.to_string());
            if matches!(path.as_str(), "" | "." | "?") {
                return RobotFileError::Parse(message);
            }
            // serde_yaml_ng starts with the part of the path it knows; ours is longer.
            let rest = match message.split_once(": ") {
                Some((head, rest)) if path.starts_with(head) => rest,
                _ => &message,
            };
            RobotFileError::Parse(format!("{path}: {rest}"))
        })?;
        file.validate()?;
        Ok(file)
    }

    pub fn kind(&self) -> DriverKind {
        if self.hardware.is_some() {
            DriverKind::Hardware
        } else {
            DriverKind::Rosbridge
        }
    }

    /// Checks the choice of driver and every section's values.
    pub fn validate(&self) -> Result<(), RobotFileError> {
        let invalid = |m: String| RobotFileError::Invalid(m);
        if self.name.trim().is_empty() || self.name.len() > 64 {
            return Err(invalid(format!(
                "name must be 1 to 64 characters, got {:?}",
                self.name
            )));
        }
        match (&self.hardware, &self.rosbridge) {
            (Some(_), Some(_)) => {
                return Err(invalid(
                    "give one driver, `hardware` or `rosbridge`, not both".into(),
                ))
            }
            (None, None) => {
                return Err(invalid(
                    "no driver: add a `hardware` section (P2OS base, SICK laser, VISCA head) \
                     or a `rosbridge` section (a ROS robot)"
                        .into(),
                ))
            }
            (Some(h), None) => h.validate().map_err(|e| invalid(e.to_string()))?,
            (None, Some(r)) => r.validate().map_err(|e| invalid(e.to_string()))?,
        }
        #[cfg(feature = "vision")]
        if let Some(c) = &self.camera {
            c.validate().map_err(|e| invalid(e.to_string()))?;
        }
        Ok(())
    }

    /// Starts the driver. It connects (and reconnects) in the background: this returns at
    /// once, and [`RobotDriver::health`] says when every link is up.
    pub fn connect(&self) -> Result<Box<dyn RobotDriver>, RobotFileError> {
        let start = |e: String| RobotFileError::Start(e);
        let driver: Box<dyn RobotDriver> = match (&self.hardware, &self.rosbridge) {
            (Some(h), _) => {
                Box::new(HardwareRobot::new(h.clone()).map_err(|e| start(e.to_string()))?)
            }
            (None, Some(r)) => {
                Box::new(RosbridgeRobot::connect(r.clone()).map_err(|e| start(e.to_string()))?)
            }
            (None, None) => return Err(start("no driver section".into())),
        };
        #[cfg(feature = "vision")]
        if let Some(c) = &self.camera {
            return crate::camera::attach(driver, c).map_err(|e| start(e.to_string()));
        }
        Ok(driver)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HARDWARE: &str = "
name: pioneer
hardware:
  base: {link: {type: serial, path: /dev/ttyUSB0, baud: 9600}, model: p3dx}
  laser:
    link: {type: tcp, address: '192.168.0.1:2112'}
    model: lms1xx
    dialect: cola_b
    laser_in_robot: {x: 0.16, y: 0.0, theta: 0.0}
";

    #[test]
    fn hardware_file_parses() {
        let f = RobotFile::parse(HARDWARE).unwrap();
        assert_eq!(f.name, "pioneer");
        assert_eq!(f.kind(), DriverKind::Hardware);
        let h = f.hardware.unwrap();
        assert!((h.laser.laser_in_robot.x - 0.16).abs() < 1e-12);
    }

    #[test]
    fn rosbridge_file_uses_defaults() {
        let f = RobotFile::parse("rosbridge: {url: 'ws://10.0.0.5:9090'}").unwrap();
        assert_eq!(f.kind(), DriverKind::Rosbridge);
        assert_eq!(f.name, "robot");
        assert_eq!(f.rosbridge.unwrap().scan_topic, "/scan");
    }

    #[test]
    fn errors_name_the_field() {
        let e = RobotFile::parse("rosbridge: {url: 'ws://a:1', scan_topik: /scan}")
            .unwrap_err()
            .to_string();
        assert!(e.contains("rosbridge") && e.contains("scan_topik"), "{e}");
        let e = RobotFile::parse("rosbridge: {url: 'http://a:1'}")
            .unwrap_err()
            .to_string();
        assert!(e.contains("url") && e.contains("http://a:1"), "{e}");
        let e = RobotFile::parse(&HARDWARE.replace("baud: 9600", "baud: fast"))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("hardware.base.link: ") && e.contains("\"fast\""),
            "{e}"
        );
        assert!(e.contains("line 4"), "{e}");
        let e = RobotFile::parse(&HARDWARE.replace("p3dx", "p9"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("hardware.base.model") && e.contains("p9"), "{e}");
    }

    /// The documented examples are valid robot files.
    #[test]
    fn the_shipped_examples_parse() {
        let pioneer = RobotFile::parse(include_str!("../../docs/robots/pioneer-3dx.yaml")).unwrap();
        assert_eq!(pioneer.kind(), DriverKind::Hardware);
        let h = pioneer.hardware.unwrap();
        assert!(h.head.is_some());
        assert_eq!(h.laser.expected_beams, Some(541));
        assert!((h.spec.camera.head_in_robot.x - 0.12).abs() < 1e-12);
        // Unset spec fields keep the defaults.
        assert_eq!(
            h.spec.max_linear_m_s,
            crate::RobotSpec::default().max_linear_m_s
        );
        #[cfg(feature = "vision")]
        assert_eq!(pioneer.camera.unwrap().source, "/dev/video0");
        let ros = RobotFile::parse(include_str!("../../docs/robots/ros-robot.yaml")).unwrap();
        assert_eq!(ros.kind(), DriverKind::Rosbridge);
        let r = ros.rosbridge.unwrap();
        assert!(r.laser_from_tf);
        assert!((r.max_linear_m_s - 0.25).abs() < 1e-12);
        assert!((r.camera.head_in_robot.x - 0.05).abs() < 1e-12);
    }

    #[cfg(feature = "vision")]
    #[test]
    fn a_camera_block_is_checked() {
        let with = format!(
            "{HARDWARE}camera: {{source: 'http://10.0.0.9/video.mjpg', image_width_px: 640, image_height_px: 480}}\n"
        );
        let f = RobotFile::parse(&with).unwrap();
        assert_eq!(f.camera.unwrap().image_width_px, 640);
        let bad = with.replace("640", "0");
        let e = RobotFile::parse(&bad).unwrap_err().to_string();
        assert!(e.contains("camera config: image_width_px"), "{e}");
    }

    #[test]
    fn exactly_one_driver() {
        let both = format!("{HARDWARE}rosbridge: {{}}\n");
        let e = RobotFile::parse(&both).unwrap_err().to_string();
        assert!(e.contains("not both"), "{e}");
        let e = RobotFile::parse("name: x").unwrap_err().to_string();
        assert!(e.contains("no driver"), "{e}");
        let e = RobotFile::parse("").unwrap_err().to_string();
        assert!(!e.is_empty());
        let e = RobotFile::parse("rosbridge: [1, 2")
            .unwrap_err()
            .to_string();
        assert!(!e.is_empty());
    }

    #[test]
    fn a_robot_file_nested_100000_deep_is_refused_at_once() {
        // Regression: the YAML parser took 45 s to refuse 100,000 nested `[`.
        let t0 = std::time::Instant::now();
        let e = RobotFile::parse(&format!("rosbridge: {}", "[".repeat(60_000)))
            .unwrap_err()
            .to_string();
        assert!(e.contains("nested deeper than the limit of 32"), "{e}");
        let e = RobotFile::parse(&"#".repeat(100_000))
            .unwrap_err()
            .to_string();
        assert!(e.contains("larger than the limit of 65536 bytes"), "{e}");
        assert!(t0.elapsed().as_millis() < 1000, "{:?}", t0.elapsed());
        let e = RobotFile::read(std::path::Path::new("/dev/zero"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a regular file"), "{e}");
    }

    mod fuzz {
        use proptest::prelude::*;

        use super::super::RobotFile;
        use crate::test_support::{fuzz, mutate};

        const DOCS: &[&str] = &[
            include_str!("../../docs/robots/pioneer-3dx.yaml"),
            include_str!("../../docs/robots/ros-robot.yaml"),
            "rosbridge: {url: 'ws://10.0.0.5:9090'}\n",
        ];

        /// Parses on a guarded thread; the error's message, checked for shape.
        fn parse(text: String) -> Result<(), TestCaseError> {
            let result = fuzz::within("robot file", move || {
                RobotFile::parse(&text)
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            });
            if let Err(e) = result {
                prop_assert!(!e.is_empty());
                // Values are clipped: an error never carries a document back.
                prop_assert!(e.len() < 1024, "{} bytes: {e}", e.len());
            }
            Ok(())
        }

        #[test]
        fn the_documents_mutated_here_parse() {
            for doc in DOCS {
                RobotFile::parse(doc).unwrap();
            }
        }

        proptest! {
            #![proptest_config(fuzz::config())]

            #[test]
            fn fuzz_robot_file_mutated(doc in mutate::mutated(DOCS)) {
                parse(String::from_utf8_lossy(&doc).into_owned())?;
            }

            #[test]
            fn fuzz_robot_file_raw_bytes(bytes in mutate::raw_bytes(2048)) {
                parse(String::from_utf8_lossy(&bytes).into_owned())?;
            }
        }
    }
}
