//! Sony VISCA pan-tilt heads: messages ([`packet`]), the unit table per head ([`models`]) and
//! the VISCA-over-IP header ([`ip`]).
//!
//! A command is `8x ... FF` (x: camera address 1-7); replies start `y0` with y = x + 8.

pub mod interface;
pub mod ip;
pub mod models;
pub mod packet;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_interface;

pub use models::{HeadModel, HeadUnits};
pub use packet::{Command, Decoder, Reply, ViscaErrorCode};

/// A VISCA message this driver cannot use.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ViscaError {
    #[error("VISCA message {0:02X?}: not a reply (y0 ... FF)")]
    NotReply(Vec<u8>),
    #[error("VISCA message {0:02X?}: not a command this driver knows")]
    UnknownCommand(Vec<u8>),
    #[error("VISCA message {0:02X?}: position nibbles out of range")]
    BadNibble(Vec<u8>),
    #[error("VISCA-over-IP header: {0}")]
    Header(String),
}
