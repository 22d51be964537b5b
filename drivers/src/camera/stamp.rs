//! When an image was taken, on the robot driver's clock.
//!
//! Images arrive on the grab thread with a wall-clock `Instant`; the driver's frames carry
//! its own clock. Reading that clock when the image is handed on, and going back by how long
//! ago it arrived and by the capture latency (exposure to arrival), puts the image on the
//! driver's clock without assuming the two clocks share an epoch.

use std::time::Duration;

/// The stamp of an image that arrived `since_arrival` ago, when the driver's clock reads
/// `driver_now_s`, from a camera with `latency_s` between exposure and arrival.
pub fn image_stamp_s(driver_now_s: f64, since_arrival: Duration, latency_s: f64) -> f64 {
    driver_now_s - since_arrival.as_secs_f64() - latency_s
}
