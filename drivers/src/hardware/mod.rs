//! Real robot drivers for the paper's hardware class: a Pioneer base (P2OS/ARCOS), a SICK
//! LMS1xx / TiM laser scanner (SOPAS CoLa A or B) and a Sony VISCA pan-tilt head, each over
//! TCP or a serial port. See `docs/hardware.md`.
//!
//! - [`link`]: the byte stream (TCP or serial) every codec runs over.
//! - [`p2os`], [`sick`], [`visca`]: the protocol codecs, pure functions over bytes.
//! - [`config`]: [`HardwareConfig`], serde-deserialisable and validated.
//! - [`HardwareRobot`] (`robot.rs`): the [`RobotDriver`](crate::RobotDriver); one thread per
//!   device (`base.rs`, `laser.rs`, `head.rs`, sharing `device.rs`), odometry interpolated
//!   to each scan and camera stamp ([`StampedHistory`](crate::stamped_history::StampedHistory)).
//! - `peers` (tests and feature `test-support`): simulated devices speaking the same
//!   protocols over local TCP, backed by one [`Simulator`](crate::Simulator), with fault
//!   injection.

mod base;
pub mod config;
mod device;
mod head;
mod laser;
pub mod link;
pub mod p2os;
// Only tests use the peers (this crate's, and the server's through `test-support`).
#[cfg(any(test, feature = "test-support"))]
pub mod peers;
mod robot;
pub mod sick;
mod stream_buf;
pub mod visca;

pub use config::{
    Backoff, BaseConfig, ConfigError, HardwareConfig, HeadConfig, LaserConfig, Limits,
};
pub use link::{Link, LinkConfig, LinkError};
pub use robot::{HardwareError, HardwareRobot};
