//! VISCA interface messages, which address the bus rather than move the camera, sent at start
//! as libvisca does (`visca/libvisca.c`: `VISCA_set_address` then `VISCA_clear`):
//!
//! - AddressSet, broadcast: `88 30 01 FF`; each camera on the daisy chain takes the next
//!   address and the last one's reply, `88 30 0w FF`, tells how many there are (w − 1).
//! - IF_Clear to our camera: `8x 01 00 01 FF` (clears its command buffers); answered with a
//!   completion `y0 50 FF`, or as the broadcast `88 01 00 01 FF` echoes it.
//! - Network Change, from a camera: `z0 38 FF` when a device joined or left the chain; the
//!   addresses must be set again.

use super::packet::TERMINATOR;

pub fn address_set() -> Vec<u8> {
    vec![0x88, 0x30, 0x01, TERMINATOR]
}

pub fn if_clear(address: u8) -> Vec<u8> {
    vec![0x80 | (address & 0x7), 0x01, 0x00, 0x01, TERMINATOR]
}

/// An interface message from the bus.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceReply {
    /// `88 30 0w FF`: the address the next camera would take (cameras on the chain + 1).
    AddressSet { next_address: u8 },
    /// `88 01 00 01 FF`: a broadcast IF_Clear passed round the chain.
    IfClearBroadcast,
    /// `z0 38 FF` from the camera at `address`.
    NetworkChange { address: u8 },
}

impl InterfaceReply {
    pub fn decode(m: &[u8]) -> Option<Self> {
        match *m {
            [0x88, 0x30, w, TERMINATOR] if w <= 0x0F => Some(Self::AddressSet { next_address: w }),
            [0x88, 0x01, 0x00, 0x01, TERMINATOR] => Some(Self::IfClearBroadcast),
            [z, 0x38, TERMINATOR] if (0x90..=0xF0).contains(&z) && z & 0x0F == 0 => {
                Some(Self::NetworkChange {
                    address: (z >> 4) - 8,
                })
            }
            _ => None,
        }
    }

    /// The bytes a bus sends (for the simulated head).
    pub fn encode(self) -> Vec<u8> {
        match self {
            Self::AddressSet { next_address } => vec![0x88, 0x30, next_address & 0x0F, TERMINATOR],
            Self::IfClearBroadcast => vec![0x88, 0x01, 0x00, 0x01, TERMINATOR],
            Self::NetworkChange { address } => {
                vec![((address & 0x7) + 8) << 4, 0x38, TERMINATOR]
            }
        }
    }
}

/// An interface command, as a camera reads it (for the simulated head).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceCommand {
    AddressSet { first: u8 },
    IfClear { address: u8 },
}

impl InterfaceCommand {
    pub fn decode(m: &[u8]) -> Option<Self> {
        match *m {
            [0x88, 0x30, first, TERMINATOR] => Some(Self::AddressSet { first }),
            [x, 0x01, 0x00, 0x01, TERMINATOR] if x & 0xF0 == 0x80 => {
                Some(Self::IfClear { address: x & 0x0F })
            }
            _ => None,
        }
    }
}
