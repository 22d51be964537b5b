//! A real camera through OpenCV's video capture: a V4L2 device (`/dev/video0` or its index),
//! an RTSP or HTTP stream, or a video file.

use std::path::Path;
use std::time::Duration;

use opencv::core::{Mat, Vector};
use opencv::prelude::*;
use opencv::videoio::{
    VideoCapture, CAP_ANY, CAP_PROP_OPEN_TIMEOUT_MSEC, CAP_PROP_READ_TIMEOUT_MSEC, CAP_V4L2,
};

use super::error::VisionError;

/// An open camera. A live source that stops giving frames is an error (the camera
/// disappeared); a video file that ends gives `None`.
pub struct CameraSource {
    name: String,
    capture: VideoCapture,
    is_file: bool,
    frames: u64,
}

impl std::fmt::Debug for CameraSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CameraSource")
            .field("name", &self.name)
            .field("frames", &self.frames)
            .finish_non_exhaustive()
    }
}

fn camera_error(name: &str, reason: impl Into<String>) -> VisionError {
    VisionError::Camera {
        source_name: name.to_owned(),
        reason: reason.into(),
    }
}

impl CameraSource {
    /// Opens `name`: a device index (`0`), a device path (`/dev/video0`), a URL
    /// (`rtsp://…`, `http://…`) or a video file.
    pub fn open(name: &str) -> Result<Self, VisionError> {
        Self::open_with_timeout(name, None)
    }

    /// The same; a stream (a URL) that takes longer than `timeout` to open or to give its
    /// next frame is an error rather than a read that blocks (FFmpeg's own default is 30 s).
    pub fn open_with_timeout(name: &str, timeout: Option<Duration>) -> Result<Self, VisionError> {
        let is_file = Path::new(name).is_file() && !name.starts_with("/dev/");
        let capture = if let Ok(index) = name.parse::<i32>() {
            VideoCapture::new(index, CAP_V4L2)?
        } else if name.starts_with("/dev/video") {
            VideoCapture::from_file(name, CAP_V4L2)?
        } else {
            if !is_file && !name.contains("://") {
                return Err(camera_error(name, "no such file, device or URL"));
            }
            match timeout {
                Some(t) if name.contains("://") => {
                    let ms = i32::try_from(t.as_millis()).unwrap_or(i32::MAX).max(1);
                    let params = Vector::from_slice(&[
                        CAP_PROP_OPEN_TIMEOUT_MSEC,
                        ms,
                        CAP_PROP_READ_TIMEOUT_MSEC,
                        ms,
                    ]);
                    VideoCapture::from_file_with_params(name, CAP_ANY, &params)?
                }
                _ => VideoCapture::from_file(name, CAP_ANY)?,
            }
        };
        if !capture.is_opened()? {
            return Err(camera_error(
                name,
                "OpenCV could not open it (unsupported format, or no such device or stream)",
            ));
        }
        Ok(Self {
            name: name.to_owned(),
            capture,
            is_file,
            frames: 0,
        })
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// Frames delivered so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The next frame (BGR); `None` at the end of a video file.
    pub fn read(&mut self) -> Result<Option<Mat>, VisionError> {
        let mut frame = Mat::default();
        let ok = self
            .capture
            .read(&mut frame)
            .map_err(|e| camera_error(&self.name, format!("read failed: {e}")))?;
        if !ok || frame.empty() {
            if self.is_file {
                return Ok(None);
            }
            return Err(camera_error(
                &self.name,
                format!("gave no frame after {} (disconnected?)", self.frames),
            ));
        }
        self.frames += 1;
        Ok(Some(frame))
    }
}
