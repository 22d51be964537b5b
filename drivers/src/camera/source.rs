//! Where images come from: anything that blocks until its next frame. The real one is
//! OpenCV's [`CameraSource`]; tests use simulated ones.

use opencv::core::Mat;

use crate::vision::{CameraSource, VisionError};

/// A camera, stream or video file, read on the camera's grab thread.
pub trait FrameSource: Send {
    /// What it is, for health reports and errors (`http://10.0.0.5/video.mjpg`).
    fn name(&self) -> &str;

    /// Blocks until the next frame; `None` at the end of a video file. An error means the
    /// source is gone and must be reopened.
    fn grab(&mut self) -> Result<Option<Mat>, VisionError>;
}

impl FrameSource for CameraSource {
    fn name(&self) -> &str {
        CameraSource::name(self)
    }

    fn grab(&mut self) -> Result<Option<Mat>, VisionError> {
        self.read()
    }
}

/// Opens (and, after an error, reopens) the source; called on the grab thread, so it may block.
pub type OpenSource = Box<dyn FnMut() -> Result<Box<dyn FrameSource>, VisionError> + Send>;
