//! The optional fields newer firmware (ARCOS, AROS) appends to the motor SIP after the sonar
//! block, in the order ARIA reads them (reedhedges/AriaCoda `src/ArRobot.cpp`,
//! `ArRobot::processMotorPacket`): each is read only if bytes remain, so a SIP may end after
//! any of them.
//!
//! | field | bytes | ARIA |
//! |-------|-------|------|
//! | analog port selected, analog, digital in, digital out | 2 + 1 + 1 + 1 | `myAnalogPortSelected`, `myAnalog`, `myDigIn`, `myDigOut` |
//! | battery, tenths of a volt | 2 | `myRealBatteryVoltage = bufToUByte2() * .1` |
//! | charge state | 1 | `myChargeState` (0 not charging, 1 bulk, 2 overcharge, 3 float, 4 balance) |
//! | rotational velocity, 0.1°/s | 2, signed | `myRotVel = bufToByte2() / 10.0` |
//! | fault flags | 2 | `myFaultFlags` |
//! | lateral velocity, mm/s | 2, signed | `myLatVel` |
//! | temperature, °C | 1, signed | `myTemperature` |
//! | state of charge, % | 1, signed | `myStateOfCharge` |
//!
//! (More may follow: a µs time and a `flags3` word; not used here.) A field cut short ends
//! the parse; the fields before it are kept and the cut one is named.

/// What a motor SIP carried after its sonar readings; `None` where it ended before.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SipExtras {
    /// Analog port selected, analog value, digital inputs, digital outputs.
    pub io: Option<(u16, u8, u8, u8)>,
    /// Battery voltage, tenths of a volt (the motor SIP's own byte has only 25.5 V of range).
    pub battery_dv: Option<u16>,
    pub charge_state: Option<u8>,
    /// Turn rate as the firmware computes it, tenths of a degree a second (CCW positive).
    pub rot_vel_ddeg_s: Option<i16>,
    pub fault_flags: Option<u16>,
    pub lat_vel_mm_s: Option<i16>,
    pub temperature_c: Option<i8>,
    pub state_of_charge_pct: Option<i8>,
    /// The first field the SIP ended inside of, if one was cut short.
    pub cut: Option<&'static str>,
}

/// ARIA's `ChargeState` names for the charge state byte.
pub fn charge_state_name(state: u8) -> &'static str {
    match state {
        0 => "not charging",
        1 => "bulk",
        2 => "overcharge",
        3 => "float",
        4 => "balance",
        _ => "unknown",
    }
}

struct Reader<'a> {
    rest: &'a [u8],
}

impl Reader<'_> {
    /// `n` bytes if that many remain; `Err(())` if fewer but some do (a cut field);
    /// `Ok(None)` at the end.
    fn take(&mut self, n: usize) -> Result<Option<&[u8]>, ()> {
        if self.rest.is_empty() {
            return Ok(None);
        }
        if self.rest.len() < n {
            return Err(());
        }
        let (field, rest) = self.rest.split_at(n);
        self.rest = rest;
        Ok(Some(field))
    }
}

impl SipExtras {
    /// Reads the bytes after the sonar block.
    pub fn parse(rest: &[u8]) -> Self {
        let mut x = Self::default();
        let mut r = Reader { rest };
        let u16_of = |b: &[u8]| u16::from_le_bytes([b[0], b[1]]);
        // Each arm: the field's size and name, and what to do with its bytes `b`.
        macro_rules! field {
            ($n:expr, $name:literal, |$b:ident| $set:expr) => {
                match r.take($n) {
                    Ok(Some($b)) => $set,
                    Ok(None) => return x,
                    Err(()) => {
                        x.cut = Some($name);
                        return x;
                    }
                }
            };
        }
        field!(5, "digital I/O", |b| x.io =
            Some((u16_of(b), b[2], b[3], b[4])));
        field!(2, "battery", |b| x.battery_dv = Some(u16_of(b)));
        field!(1, "charge state", |b| x.charge_state = Some(b[0]));
        field!(2, "rotational velocity", |b| x.rot_vel_ddeg_s =
            Some(u16_of(b) as i16));
        field!(2, "fault flags", |b| x.fault_flags = Some(u16_of(b)));
        field!(2, "lateral velocity", |b| x.lat_vel_mm_s =
            Some(u16_of(b) as i16));
        field!(1, "temperature", |b| x.temperature_c = Some(b[0] as i8));
        field!(1, "state of charge", |b| x.state_of_charge_pct =
            Some(b[0] as i8));
        x
    }

    /// The bytes of these fields as a robot sends them, up to the last one present (for the
    /// simulated peer; a field after a missing one cannot be sent).
    pub fn payload(&self) -> Vec<u8> {
        let mut p = Vec::new();
        let Some((port, analog, din, dout)) = self.io else {
            return p;
        };
        p.extend_from_slice(&port.to_le_bytes());
        p.extend_from_slice(&[analog, din, dout]);
        let Some(b) = self.battery_dv else { return p };
        p.extend_from_slice(&b.to_le_bytes());
        let Some(c) = self.charge_state else { return p };
        p.push(c);
        let Some(v) = self.rot_vel_ddeg_s else {
            return p;
        };
        p.extend_from_slice(&v.to_le_bytes());
        let Some(f) = self.fault_flags else { return p };
        p.extend_from_slice(&f.to_le_bytes());
        let Some(l) = self.lat_vel_mm_s else { return p };
        p.extend_from_slice(&l.to_le_bytes());
        let Some(t) = self.temperature_c else {
            return p;
        };
        p.push(t as u8);
        let Some(s) = self.state_of_charge_pct else {
            return p;
        };
        p.push(s as u8);
        p
    }
}
