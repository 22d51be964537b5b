//! The P2OS / ARCOS protocol of MobileRobots (Adept) Pioneer bases, as in the Pioneer
//! operations manual: framing and checksum ([`packet`]), client commands ([`commands`]),
//! server information packets ([`sip`]), the unit table per model ([`models`]) and
//! odometry with encoder wrap-around ([`odometry`]).

pub mod commands;
pub mod models;
pub mod odometry;
pub mod packet;
pub mod sip;
pub mod sip_extras;

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_firmware;

pub use commands::{Arg, ClientPacket, Command};
pub use models::{BaseModel, ConvFactors};
pub use odometry::OdometryTracker;
pub use packet::{checksum, frame, Decoder};
pub use sip::{MotorSip, SyncReply};
pub use sip_extras::SipExtras;

/// A packet that is not what P2OS sends or accepts.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum P2osError {
    #[error("P2OS packet: payload of {len} bytes is over the 247 a packet holds")]
    TooLong { len: usize },
    #[error("P2OS packet: empty payload")]
    Empty,
    #[error("P2OS packet: {what} truncated ({len} bytes)")]
    Truncated { what: &'static str, len: usize },
    #[error("P2OS packet: unknown argument type 0x{0:02X}")]
    ArgType(u8),
    #[error("P2OS packet: integer argument {0} outside -65535..=65535")]
    IntRange(i32),
    #[error("P2OS packet: type 0x{0:02X} is not a standard motor SIP (0x3s)")]
    NotMotorSip(u8),
    #[error("P2OS packet: SIP type 0x{0:02X} refused (ARIA takes 0x32 and 0x33 as motor SIPs)")]
    UnknownSipType(u8),
}
