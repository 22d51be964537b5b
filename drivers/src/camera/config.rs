//! The `camera:` block of a robot file: which camera, its image size and optics, and how
//! its frames are stamped, thinned and watched. Unknown fields are errors;
//! [`CameraConfig::validate`] names any bad field as `camera.<name>`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::field_check::{self, FieldError};

/// A camera on the robot, read through OpenCV ([`crate::vision::CameraSource`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// What OpenCV opens: a device index (`0`), a device path (`/dev/video0`), a stream URL
    /// (`http://10.0.0.5/video.mjpg`, `rtsp://…`) or a video file. Required.
    pub source: String,
    /// Object library folder (docs/object-library.md). Default: none, the built-in library.
    #[serde(default)]
    pub library_dir: Option<PathBuf>,
    /// Image size the camera delivers; frames of another size are counted and skipped.
    /// Required (the focal length follows from it and the field of view).
    pub image_width_px: u32,
    pub image_height_px: u32,
    /// Horizontal field of view. Default: the robot spec's `camera.hfov_rad`.
    #[serde(default)]
    pub hfov_rad: Option<f64>,
    /// Time from exposure to the frame reaching us (sensor readout, encoding, network),
    /// subtracted from the arrival time. Default 0.05 s.
    #[serde(default = "default_latency_s")]
    pub latency_s: f64,
    /// At most one frame is recognised per this period; the others are dropped and counted.
    /// Default 0.5 s (what the recogniser manages per image).
    #[serde(default = "default_recognise_period_s")]
    pub recognise_period_s: f64,
    /// The camera is Silent when no frame came for this long. Default 2 s.
    #[serde(default = "default_silent_timeout_s")]
    pub silent_timeout_s: f64,
    #[serde(default)]
    pub backoff: CameraBackoff,
}

/// Reopening the camera after an error: wait `initial_s`, doubling after each failure up to
/// `max_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraBackoff {
    /// Default 0.1 s.
    pub initial_s: f64,
    /// Default 5 s.
    pub max_s: f64,
}

impl Default for CameraBackoff {
    fn default() -> Self {
        Self {
            initial_s: 0.1,
            max_s: 5.0,
        }
    }
}

fn default_latency_s() -> f64 {
    0.05
}

fn default_recognise_period_s() -> f64 {
    0.5
}

fn default_silent_timeout_s() -> f64 {
    2.0
}

/// Why the camera could not be attached.
#[derive(Debug, thiserror::Error)]
pub enum CameraError {
    #[error(transparent)]
    Config(#[from] FieldError),
    #[error("camera: {0}")]
    Vision(#[from] crate::vision::VisionError),
    #[error("camera: could not start its {thread} thread: {reason}")]
    Thread {
        thread: &'static str,
        reason: String,
    },
}

const SECTION: &str = "camera config";

fn require(
    field: &'static str,
    value: f64,
    rule: &'static str,
    ok: bool,
) -> Result<(), CameraError> {
    Ok(field_check::check(SECTION, field, value, rule, ok)?)
}

impl CameraConfig {
    /// A camera at `source` giving `width_px` x `height_px` frames, every other field at its
    /// default.
    pub fn new(source: impl Into<String>, width_px: u32, height_px: u32) -> Self {
        Self {
            source: source.into(),
            library_dir: None,
            image_width_px: width_px,
            image_height_px: height_px,
            hfov_rad: None,
            latency_s: default_latency_s(),
            recognise_period_s: default_recognise_period_s(),
            silent_timeout_s: default_silent_timeout_s(),
            backoff: CameraBackoff::default(),
        }
    }

    /// Checks every field; errors name it (`camera config: latency_s …`) with the bad value.
    pub fn validate(&self) -> Result<(), CameraError> {
        if self.source.trim().is_empty() {
            return Err(FieldError::new(
                SECTION,
                "source",
                "a device, URL or video file",
                format!("{:?}", self.source),
            )
            .into());
        }
        for (field, v) in [
            ("image_width_px", self.image_width_px),
            ("image_height_px", self.image_height_px),
        ] {
            require(
                field,
                f64::from(v),
                "1 to 16384 pixels",
                (1..=16_384).contains(&v),
            )?;
        }
        if let Some(h) = self.hfov_rad {
            require(
                "hfov_rad",
                h,
                "in (0, pi)",
                h > 0.0 && h < std::f64::consts::PI,
            )?;
        }
        let l = self.latency_s;
        require(
            "latency_s",
            l,
            "in [0, 2] seconds",
            (0.0..=2.0).contains(&l),
        )?;
        for (field, v) in [
            ("recognise_period_s", self.recognise_period_s),
            ("silent_timeout_s", self.silent_timeout_s),
            ("backoff.initial_s", self.backoff.initial_s),
        ] {
            require(field, v, "in (0, 3600] seconds", v > 0.0 && v <= 3600.0)?;
        }
        require(
            "backoff.max_s",
            self.backoff.max_s,
            "at least camera.backoff.initial_s and at most 3600 s",
            self.backoff.max_s >= self.backoff.initial_s && self.backoff.max_s <= 3600.0,
        )
    }
}
