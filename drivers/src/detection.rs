//! What an object detector reports for one camera image.
//!
//! A detector (the simulator's error model, or the vision pipeline on real pixels) turns each
//! image into a [`Detections`] frame, with an empty list when it recognised nothing: an empty
//! frame is evidence too, since the engine removes objects that were not seen where they
//! should have been.

use serde::{Deserialize, Serialize};

use crate::types::Pose2;

/// One recognised object in one image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    pub label: String,
    /// Direction of the object's centre in the camera frame, counter-clockwise from the
    /// optical axis.
    pub bearing_rad: f64,
    /// Distance from the camera to the object's centre, from the scale between the image and
    /// the reference image.
    pub range_m: f64,
    /// The detector's own estimate of its errors (one standard deviation): it knows how
    /// blurred the image was and how small the object appeared.
    pub bearing_sigma_rad: f64,
    pub range_sigma_m: f64,
    /// Recognition score in [0, 1].
    pub confidence: f64,
    /// The object's crop of the image, where the detector has one.
    pub image: Option<ImageCrop>,
}

/// A small RGB image, row-major, 3 bytes per pixel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImageCrop {
    pub width_px: u32,
    pub height_px: u32,
    pub rgb: Vec<u8>,
}

/// Everything the detector found in one image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Detections {
    pub stamp_s: f64,
    /// Pose of the head's pan axis in the odometry frame when the image was taken (the
    /// robot's pose composed with `CameraSpec::head_in_robot`).
    pub pose_in_odom: Pose2,
    /// Pan angle of the head for this image, relative to the robot's heading.
    pub pan_rad: f64,
    pub detections: Vec<Detection>,
}

impl Detection {
    /// Whether every number is finite and in range (sigmas positive, range positive,
    /// confidence in [0, 1]). The engine counts and drops a detection that is not.
    pub fn is_valid(&self) -> bool {
        self.bearing_rad.is_finite()
            && self.range_m.is_finite()
            && self.range_m > 0.0
            && self.bearing_sigma_rad.is_finite()
            && self.bearing_sigma_rad > 0.0
            && self.range_sigma_m.is_finite()
            && self.range_sigma_m > 0.0
            && (0.0..=1.0).contains(&self.confidence)
            && !self.label.is_empty()
    }
}
