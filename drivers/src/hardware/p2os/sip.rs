//! Server information packets: the standard motor SIP (type 0x32 stopped or 0x33 moving, the
//! two ARIA's `ArRobot::processMotorPacket` accepts; sent every 100 ms once the connection is
//! open) and the SYNC2 reply naming the robot. Integers are least significant byte first.
//! The fields newer firmware appends after the sonar block are [`super::sip_extras`].

use super::commands::SYNC2;
use super::sip_extras::SipExtras;
use super::P2osError;

/// Bit of `MotorSip::flags`: motors enabled.
pub const FLAG_MOTORS_ENABLED: u16 = 0x0001;
/// Bits of `MotorSip::stall_bumpers`: left wheel stalled (bit 0), right wheel (bit 8).
pub const STALL_LEFT: u16 = 0x0001;
pub const STALL_RIGHT: u16 = 0x0100;

/// Bytes of a motor SIP up to and including the sonar count.
const FIXED_LEN: usize = 20;

/// The standard motor SIP, raw robot units (see [`super::models`] for the conversions).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MotorSip {
    /// Type 0x33 (moving) rather than 0x32 (stopped).
    pub moving: bool,
    /// Position in encoder units, 15 bits that wrap around.
    pub x_raw: u16,
    pub y_raw: u16,
    /// Heading in angle units (4096 a turn).
    pub theta_raw: i16,
    pub left_vel_raw: i16,
    pub right_vel_raw: i16,
    /// Battery charge, tenths of a volt.
    pub battery_dv: u8,
    pub stall_bumpers: u16,
    /// Setpoint of the server's heading servo, angle units.
    pub control_raw: i16,
    pub flags: u16,
    /// Compass heading, 2° units (0 without a compass).
    pub compass: u8,
    /// Sonar readings that changed: (sonar number, range in sonar units).
    pub sonar: Vec<(u8, u16)>,
    /// What newer firmware sends after the sonar block.
    pub extras: SipExtras,
}

fn u16_at(p: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([p[i], p[i + 1]])
}

impl MotorSip {
    /// `Ok(None)` for packets of other types (configuration, encoder, ...); an error for a
    /// SIP type (0x3s) other than 0x32 and 0x33, which ARIA does not read as a motor SIP.
    pub fn parse(payload: &[u8]) -> Result<Option<Self>, P2osError> {
        let Some(&kind) = payload.first() else {
            return Err(P2osError::Empty);
        };
        if kind & 0xF0 != 0x30 {
            return Ok(None);
        }
        if kind != 0x32 && kind != 0x33 {
            return Err(P2osError::UnknownSipType(kind));
        }
        let truncated = P2osError::Truncated {
            what: "motor SIP",
            len: payload.len(),
        };
        if payload.len() < FIXED_LEN {
            return Err(truncated);
        }
        let count = usize::from(payload[19]);
        if payload.len() < FIXED_LEN + 3 * count {
            return Err(truncated);
        }
        let sonar = (0..count)
            .map(|k| {
                let i = FIXED_LEN + 3 * k;
                (payload[i], u16_at(payload, i + 1))
            })
            .collect();
        Ok(Some(Self {
            moving: kind == 0x33,
            x_raw: u16_at(payload, 1) & 0x7FFF,
            y_raw: u16_at(payload, 3) & 0x7FFF,
            theta_raw: u16_at(payload, 5) as i16,
            left_vel_raw: u16_at(payload, 7) as i16,
            right_vel_raw: u16_at(payload, 9) as i16,
            battery_dv: payload[11],
            stall_bumpers: u16_at(payload, 12),
            control_raw: u16_at(payload, 14) as i16,
            flags: u16_at(payload, 16),
            compass: payload[18],
            sonar,
            extras: SipExtras::parse(&payload[FIXED_LEN + 3 * count..]),
        }))
    }

    /// The payload a robot sends (used by the simulated peer). At most 75 sonar readings fit.
    pub fn payload(&self) -> Result<Vec<u8>, P2osError> {
        let count = u8::try_from(self.sonar.len())
            .ok()
            .filter(|&c| FIXED_LEN + 3 * usize::from(c) <= super::packet::MAX_PAYLOAD)
            .ok_or(P2osError::TooLong {
                len: FIXED_LEN + 3 * self.sonar.len(),
            })?;
        let mut p = vec![if self.moving { 0x33 } else { 0x32 }];
        for v in [
            self.x_raw & 0x7FFF,
            self.y_raw & 0x7FFF,
            self.theta_raw as u16,
        ] {
            p.extend_from_slice(&v.to_le_bytes());
        }
        for v in [self.left_vel_raw, self.right_vel_raw] {
            p.extend_from_slice(&v.to_le_bytes());
        }
        p.push(self.battery_dv);
        p.extend_from_slice(&self.stall_bumpers.to_le_bytes());
        p.extend_from_slice(&self.control_raw.to_le_bytes());
        p.extend_from_slice(&self.flags.to_le_bytes());
        p.push(self.compass);
        p.push(count);
        for (n, r) in &self.sonar {
            p.push(*n);
            p.extend_from_slice(&r.to_le_bytes());
        }
        p.extend(self.extras.payload());
        if p.len() > super::packet::MAX_PAYLOAD {
            return Err(P2osError::TooLong { len: p.len() });
        }
        Ok(p)
    }

    pub fn motors_enabled(&self) -> bool {
        self.flags & FLAG_MOTORS_ENABLED != 0
    }

    pub fn stalled(&self) -> bool {
        self.stall_bumpers & (STALL_LEFT | STALL_RIGHT) != 0
    }
}

/// The robot's answer to SYNC2: `0x02`, then name, type and subtype, each NUL-terminated.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SyncReply {
    pub name: String,
    pub kind: String,
    pub subtype: String,
}

impl SyncReply {
    /// `None` if the payload is not a SYNC2 reply.
    pub fn parse(payload: &[u8]) -> Option<Self> {
        let (&code, rest) = payload.split_first()?;
        if code != SYNC2 {
            return None;
        }
        let mut parts = rest
            .split(|&b| b == 0)
            .map(|s| String::from_utf8_lossy(s).into_owned());
        Some(Self {
            name: parts.next().unwrap_or_default(),
            kind: parts.next().unwrap_or_default(),
            subtype: parts.next().unwrap_or_default(),
        })
    }

    pub fn payload(&self) -> Vec<u8> {
        let mut p = vec![SYNC2];
        for s in [&self.name, &self.kind, &self.subtype] {
            // NULs inside a name would end it early; a robot never sends them.
            p.extend(s.bytes().filter(|&b| b != 0).take(60));
            p.push(0);
        }
        p
    }
}
