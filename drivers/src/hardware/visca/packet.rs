//! VISCA messages: the commands this driver sends and the replies a head gives.
//!
//! - Pan-tiltDrive AbsolutePosition: `8x 01 06 02 VV WW 0Y 0Y 0Y 0Y 0Z 0Z 0Z 0Z FF`
//!   (VV pan speed, WW tilt speed, Y pan and Z tilt position nibbles, 16-bit two's complement).
//! - Pan-tiltPosInq: `8x 09 06 12 FF`, answered `y0 50 0p 0p 0p 0p 0t 0t 0t 0t FF`.
//! - ACK `y0 4z FF`, completion `y0 5z FF` (z: socket), error `y0 6z ee FF`.

use super::ViscaError;
use crate::hardware::stream_buf::StreamBuf;

pub const TERMINATOR: u8 = 0xFF;
/// The longest VISCA message (16 bytes, terminator included).
pub const MAX_MESSAGE: usize = 16;

/// Error codes of `y0 6z ee FF` replies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViscaErrorCode {
    MessageLength,
    Syntax,
    CommandBufferFull,
    CommandCancelled,
    NoSocket,
    NotExecutable,
    Other(u8),
}

impl ViscaErrorCode {
    pub fn from_byte(b: u8) -> Self {
        match b {
            0x01 => Self::MessageLength,
            0x02 => Self::Syntax,
            0x03 => Self::CommandBufferFull,
            0x04 => Self::CommandCancelled,
            0x05 => Self::NoSocket,
            0x41 => Self::NotExecutable,
            other => Self::Other(other),
        }
    }

    pub fn byte(self) -> u8 {
        match self {
            Self::MessageLength => 0x01,
            Self::Syntax => 0x02,
            Self::CommandBufferFull => 0x03,
            Self::CommandCancelled => 0x04,
            Self::NoSocket => 0x05,
            Self::NotExecutable => 0x41,
            Self::Other(b) => b,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::MessageLength => "message length error",
            Self::Syntax => "syntax error",
            Self::CommandBufferFull => "command buffer full",
            Self::CommandCancelled => "command cancelled",
            Self::NoSocket => "no socket (to be cancelled)",
            Self::NotExecutable => "command not executable",
            Self::Other(_) => "unknown error",
        }
    }
}

/// Commands to a head at `address` (1-7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    AbsolutePosition {
        address: u8,
        pan_speed: u8,
        tilt_speed: u8,
        pan: i16,
        tilt: i16,
    },
    PanTiltPosInquiry {
        address: u8,
    },
}

fn nibbles(v: i16) -> [u8; 4] {
    let u = v as u16;
    [
        (u >> 12) as u8 & 0xF,
        (u >> 8) as u8 & 0xF,
        (u >> 4) as u8 & 0xF,
        u as u8 & 0xF,
    ]
}

fn from_nibbles(b: &[u8]) -> Option<i16> {
    b.iter()
        .try_fold(0u16, |a, &n| (n <= 0xF).then_some((a << 4) | u16::from(n)))
        .map(|u| u as i16)
}

impl Command {
    pub fn encode(self) -> Vec<u8> {
        match self {
            Self::AbsolutePosition {
                address,
                pan_speed,
                tilt_speed,
                pan,
                tilt,
            } => {
                let mut m = vec![
                    0x80 | (address & 0x7),
                    0x01,
                    0x06,
                    0x02,
                    pan_speed,
                    tilt_speed,
                ];
                m.extend_from_slice(&nibbles(pan));
                m.extend_from_slice(&nibbles(tilt));
                m.push(TERMINATOR);
                m
            }
            Self::PanTiltPosInquiry { address } => {
                vec![0x80 | (address & 0x7), 0x09, 0x06, 0x12, TERMINATOR]
            }
        }
    }

    /// A command from its bytes (for the simulated head).
    pub fn decode(m: &[u8]) -> Result<Self, ViscaError> {
        let unknown = || ViscaError::UnknownCommand(m.to_vec());
        let (&first, _) = m.split_first().ok_or_else(unknown)?;
        if first & 0xF0 != 0x80 {
            return Err(unknown());
        }
        let address = first & 0x07;
        match m {
            [_, 0x01, 0x06, 0x02, vv, ww, pos @ .., TERMINATOR] if pos.len() == 8 => {
                let bad = || ViscaError::BadNibble(m.to_vec());
                Ok(Self::AbsolutePosition {
                    address,
                    pan_speed: *vv,
                    tilt_speed: *ww,
                    pan: from_nibbles(&pos[..4]).ok_or_else(bad)?,
                    tilt: from_nibbles(&pos[4..]).ok_or_else(bad)?,
                })
            }
            [_, 0x09, 0x06, 0x12, TERMINATOR] => Ok(Self::PanTiltPosInquiry { address }),
            _ => Err(unknown()),
        }
    }
}

/// Replies from the head at `address`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reply {
    Ack {
        address: u8,
        socket: u8,
    },
    Completion {
        address: u8,
        socket: u8,
    },
    Error {
        address: u8,
        socket: u8,
        code: ViscaErrorCode,
    },
    PanTiltPosition {
        address: u8,
        pan: i16,
        tilt: i16,
    },
}

impl Reply {
    pub fn encode(self) -> Vec<u8> {
        let y0 = |a: u8| ((a & 0x7) + 8) << 4;
        match self {
            Self::Ack { address, socket } => vec![y0(address), 0x40 | (socket & 0xF), TERMINATOR],
            Self::Completion { address, socket } => {
                vec![y0(address), 0x50 | (socket & 0xF), TERMINATOR]
            }
            Self::Error {
                address,
                socket,
                code,
            } => {
                vec![y0(address), 0x60 | (socket & 0xF), code.byte(), TERMINATOR]
            }
            Self::PanTiltPosition { address, pan, tilt } => {
                let mut m = vec![y0(address), 0x50];
                m.extend_from_slice(&nibbles(pan));
                m.extend_from_slice(&nibbles(tilt));
                m.push(TERMINATOR);
                m
            }
        }
    }

    pub fn decode(m: &[u8]) -> Result<Self, ViscaError> {
        let not_reply = || ViscaError::NotReply(m.to_vec());
        let (&first, _) = m.split_first().ok_or_else(not_reply)?;
        if first & 0x8F != 0x80 || first < 0x90 {
            return Err(not_reply());
        }
        let address = (first >> 4) - 8;
        match m {
            [_, z, TERMINATOR] if z & 0xF0 == 0x40 => Ok(Self::Ack {
                address,
                socket: z & 0xF,
            }),
            [_, z, TERMINATOR] if z & 0xF0 == 0x50 => Ok(Self::Completion {
                address,
                socket: z & 0xF,
            }),
            [_, z, e, TERMINATOR] if z & 0xF0 == 0x60 => Ok(Self::Error {
                address,
                socket: z & 0xF,
                code: ViscaErrorCode::from_byte(*e),
            }),
            [_, 0x50, pos @ .., TERMINATOR] if pos.len() == 8 => {
                let bad = || ViscaError::BadNibble(m.to_vec());
                Ok(Self::PanTiltPosition {
                    address,
                    pan: from_nibbles(&pos[..4]).ok_or_else(bad)?,
                    tilt: from_nibbles(&pos[4..]).ok_or_else(bad)?,
                })
            }
            _ => Err(not_reply()),
        }
    }
}

/// Cuts a byte stream into messages: a first byte with bit 7 set, up to the `FF`
/// terminator. Over-long messages and stray bytes are skipped and counted.
#[derive(Debug, Default)]
pub struct Decoder {
    buf: StreamBuf,
}

impl Decoder {
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.push(bytes);
    }

    /// Over-long messages and runs of stray bytes seen so far.
    pub fn faults(&self) -> u64 {
        self.buf.faults()
    }

    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Bytes held for a message not yet whole (bounded: see the fuzz targets).
    pub fn buffered(&self) -> usize {
        self.buf.bytes().len()
    }

    pub fn next_message(&mut self) -> Option<Vec<u8>> {
        loop {
            let start = self
                .buf
                .bytes()
                .iter()
                .position(|&b| b & 0x80 != 0 && b != TERMINATOR);
            let Some(start) = start else {
                self.buf.skip(self.buf.bytes().len());
                return None;
            };
            self.buf.skip(start);
            // Inside a message every byte is below 0x80: one with bit 7 set is its end (FF)
            // or the start of the next message, this one having been cut short.
            let bytes = self.buf.bytes();
            match bytes.iter().skip(1).position(|&b| b & 0x80 != 0) {
                Some(i) if bytes[i + 1] == TERMINATOR && i + 1 < MAX_MESSAGE => {
                    return Some(self.buf.take(i + 2))
                }
                Some(i) if bytes[i + 1] != TERMINATOR => self.buf.skip(i + 1),
                Some(_) => self.buf.skip(1),
                None if bytes.len() >= MAX_MESSAGE => self.buf.skip(1),
                None => return None,
            }
        }
    }
}
