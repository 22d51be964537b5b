//! SICK LMS1xx / TiM scanners over SOPAS: CoLa A (ASCII between STX and ETX) or CoLa B
//! (binary, `02 02 02 02`, length, payload, XOR checksum).
//!
//! - [`framing`]: cutting a byte stream into telegrams, both dialects.
//! - [`fields`]: reading and writing typed fields in either dialect.
//! - [`messages`]: the requests this driver sends and the replies it reads, `sFA` errors.
//! - [`telegram`]: the `LMDscandata` scan telegram and its conversion to a [`LaserScan`].
//! - [`models`]: range limits and angle origin per scanner model.
//!
//! [`LaserScan`]: crate::types::LaserScan

pub mod fields;
pub mod framing;
pub mod messages;
pub mod models;
pub mod telegram;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_recorded;

use serde::{Deserialize, Serialize};

pub use framing::Decoder;
pub use messages::{sopas_error_name, Reply, Request};
pub use models::LaserModel;
pub use telegram::{Channel, ScanTelegram};

/// The SOPAS dialect a scanner speaks on its port (LMS1xx: CoLa A on 2111, CoLa B on 2112;
/// TiM: as configured).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Dialect {
    ColaA,
    ColaB,
}

/// A telegram this driver cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SickError {
    #[error("SICK telegram: {what} missing (telegram truncated)")]
    Missing { what: &'static str },
    #[error("SICK telegram: {what} is not a valid number: {token:?}")]
    BadNumber { what: &'static str, token: String },
    #[error("SICK telegram: {what} = {value} does not fit in {bytes} bytes")]
    Range {
        what: &'static str,
        value: i64,
        bytes: usize,
    },
    #[error("SICK telegram: {what} = {count}, more than the {max} a scanner sends")]
    TooMany {
        what: &'static str,
        count: u32,
        max: u32,
    },
    #[error("SICK telegram: not a SOPAS message: {0:?}")]
    NotSopas(String),
    #[error("SICK scanner error reply sFA {code} ({name})")]
    Sopas { code: u16, name: &'static str },
    #[error("SICK scan rejected: {0}")]
    BadScan(String),
    #[error("SICK device status {status:#06x}: {meaning}")]
    DeviceStatus { status: u16, meaning: String },
}
