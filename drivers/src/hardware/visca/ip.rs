//! VISCA over IP (Sony's UDP framing, port 52381): an 8-byte header before each VISCA
//! message: payload type (2 bytes), payload length (2 bytes), sequence number (4 bytes), all
//! big-endian. Only the codec is here; the head thread speaks VISCA over a byte stream.

use super::ViscaError;

pub const HEADER_LEN: usize = 8;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayloadType {
    Command,
    Inquiry,
    Reply,
    /// VISCA device setting (IF_Clear, CAM_VersionInq), 0x0120.
    DeviceSetting,
    /// Control command (RESET, and the camera's error messages), 0x0200.
    ControlCommand,
    /// Control reply (the RESET's acknowledgement), 0x0201.
    ControlReply,
    Other(u16),
}

/// RESET: the control command that restarts the sequence numbers (libvisca-ip
/// `visca/libvisca_udp.c`, `visca_udp_control_reset`: type 0x0200, payload `01`, sequence 0).
pub const RESET: [u8; 1] = [0x01];

/// What a control message says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    /// `01`: RESET, or its acknowledgement.
    Reset,
    /// `0F 01`: "abnormality in the sequence number" (libvisca-ip: "sequence number").
    SequenceError,
    /// `0F 02`: "abnormality in the message (message type)" (libvisca-ip: "message type").
    MessageError,
    Other,
}

impl Control {
    pub fn decode(payload: &[u8]) -> Self {
        match payload {
            [0x01] => Self::Reset,
            [0x0F, 0x01] => Self::SequenceError,
            [0x0F, 0x02] => Self::MessageError,
            _ => Self::Other,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Reset => "reset",
            Self::SequenceError => "sequence number error",
            Self::MessageError => "message type error",
            Self::Other => "unknown control message",
        }
    }
}

impl PayloadType {
    pub fn code(self) -> u16 {
        match self {
            Self::Command => 0x0100,
            Self::Inquiry => 0x0110,
            Self::Reply => 0x0111,
            Self::DeviceSetting => 0x0120,
            Self::ControlCommand => 0x0200,
            Self::ControlReply => 0x0201,
            Self::Other(c) => c,
        }
    }

    pub fn from_code(c: u16) -> Self {
        match c {
            0x0100 => Self::Command,
            0x0110 => Self::Inquiry,
            0x0111 => Self::Reply,
            0x0120 => Self::DeviceSetting,
            0x0200 => Self::ControlCommand,
            0x0201 => Self::ControlReply,
            other => Self::Other(other),
        }
    }
}

/// One datagram: header and VISCA message.
pub fn encode(kind: PayloadType, sequence: u32, message: &[u8]) -> Result<Vec<u8>, ViscaError> {
    let len = u16::try_from(message.len())
        .map_err(|_| ViscaError::Header(format!("payload of {} bytes", message.len())))?;
    let mut out = Vec::with_capacity(HEADER_LEN + message.len());
    out.extend_from_slice(&kind.code().to_be_bytes());
    out.extend_from_slice(&len.to_be_bytes());
    out.extend_from_slice(&sequence.to_be_bytes());
    out.extend_from_slice(message);
    Ok(out)
}

/// Type, sequence number and message of one datagram.
pub fn decode(datagram: &[u8]) -> Result<(PayloadType, u32, &[u8]), ViscaError> {
    if datagram.len() < HEADER_LEN {
        return Err(ViscaError::Header(format!(
            "{} bytes, shorter than the header",
            datagram.len()
        )));
    }
    let kind = PayloadType::from_code(u16::from_be_bytes([datagram[0], datagram[1]]));
    let len = usize::from(u16::from_be_bytes([datagram[2], datagram[3]]));
    let sequence = u32::from_be_bytes([datagram[4], datagram[5], datagram[6], datagram[7]]);
    let body = &datagram[HEADER_LEN..];
    if body.len() != len {
        return Err(ViscaError::Header(format!(
            "length field {len}, payload {} bytes",
            body.len()
        )));
    }
    Ok((kind, sequence, body))
}
