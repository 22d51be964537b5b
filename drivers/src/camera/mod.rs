//! A camera on a real robot (feature `vision`): frames from OpenCV's camera source, each
//! given the pan angle and odometry pose at which it was taken, recognised, and delivered
//! as `Detections` frames by any [`RobotDriver`]. See `docs/hardware.md`, "Camera".
//!
//! - [`config`]: [`CameraConfig`], the `camera:` block of a robot file, and [`CameraError`].
//! - [`source`]: the [`FrameSource`] trait (OpenCV's [`CameraSource`] is one).
//! - [`WithCamera`] (`robot.rs`): the wrapping driver; the grab thread (`grab.rs`), the
//!   recognition thread (`worker.rs`), the pan and pose history (a
//!   [`StampedHistory`](crate::stamped_history::StampedHistory) of `HeadSample`s), the
//!   stamping (`stamp.rs`), the camera's health (`link.rs`) and its counters (`stats.rs`).
//! - [`attach`]: all of it from a configuration.

pub mod config;
mod grab;
mod link;
mod mailbox;
mod robot;
pub mod source;
pub mod stamp;
mod stats;
mod worker;

#[cfg(test)]
mod tests;

use std::time::Duration;

pub use config::{CameraBackoff, CameraConfig, CameraError};
pub use link::DEVICE;
pub use robot::{HeadSample, WithCamera, MAX_HOLD_S};
pub use source::{FrameSource, OpenSource};
pub use stats::CameraStats;

use crate::driver::RobotDriver;
use crate::spec::CameraSpec;
use crate::vision::{CameraSource, Intrinsics, ObjectLibrary, Recogniser};

/// A stream that takes longer than this (or twice `silent_timeout_s`) to open or to give its
/// next frame is reopened; until then the camera reports Silent.
const MIN_STREAM_TIMEOUT_S: f64 = 5.0;

/// The recogniser for `config`'s library and image size, with its field of view or else
/// `camera`'s.
pub fn recogniser(config: &CameraConfig, camera: &CameraSpec) -> Result<Recogniser, CameraError> {
    config.validate()?;
    let library = match &config.library_dir {
        Some(dir) => ObjectLibrary::load(dir)?,
        None => ObjectLibrary::builtin()?,
    };
    let intrinsics = Intrinsics::from_hfov(
        config.image_width_px,
        config.image_height_px,
        config.hfov_rad.unwrap_or(camera.hfov_rad),
    )?;
    Ok(Recogniser::new(library, intrinsics)?)
}

/// Opens `config.source` with OpenCV, with the stream timeout. `config` must be valid.
pub fn open_source(config: &CameraConfig) -> OpenSource {
    let source = config.source.clone();
    // `validate` bounds `silent_timeout_s` to (0, 3600]; the fallback is for an unvalidated one.
    let timeout =
        Duration::try_from_secs_f64((2.0 * config.silent_timeout_s).max(MIN_STREAM_TIMEOUT_S))
            .unwrap_or(Duration::from_secs_f64(MIN_STREAM_TIMEOUT_S));
    Box::new(move || {
        CameraSource::open_with_timeout(&source, Some(timeout))
            .map(|s| Box::new(s) as Box<dyn FrameSource>)
    })
}

/// `inner` with the camera `config` describes: validates it, loads the object library,
/// and starts reading the camera (opened on its own thread: until it opens, the `camera`
/// device is Connecting with the reason). For [`WithCamera::stats`], build the
/// [`WithCamera`] yourself from [`recogniser`] and [`open_source`].
pub fn attach(
    inner: Box<dyn RobotDriver>,
    config: &CameraConfig,
) -> Result<Box<dyn RobotDriver>, CameraError> {
    let recogniser = recogniser(config, &inner.spec().camera)?;
    let open = open_source(config);
    Ok(Box::new(WithCamera::new(inner, config, recogniser, open)?))
}
