//! The unit table: VISCA position units per head model, from Sony's technical manuals and
//! the drivers that read them (docs/hardware.md, "Sources"; the EVI-D100 row as Fawkes'
//! `evid100p.cpp` has it: `MAX_TILT = 360` for 25°).
//!
//! | model      | pan range   | pan units        | tilt range   | tilt units       | max speed pan / tilt |
//! |------------|-------------|------------------|--------------|------------------|------|
//! | `evi_d70`  | ±170°       | 0xF725 – 0x08DB (±2267) | −30° – +90° | 0xFE70 – 0x04B0 (−400 – 1200) | 0x18 / 0x17 |
//! | `evi_d100` | ±100°       | 0xFA60 – 0x05A0 (±1440) | ±25°        | 0xFE98 – 0x0168 (±360)        | 0x18 / 0x14 |
//! | `evi_d30`  | ±100°       | 0xFC90 – 0x0370 (±880)  | ±25°        | 0xFED4 – 0x012C (±300)        | 0x18 / 0x14 |
//!
//! Positions are linear in angle between the limits. Sign: Sony's positive pan turns the
//! head to the right (clockwise seen from above), ours (CCW positive, as everywhere in
//! mission control) to the left, so `pan_sign` is −1 for these heads. Check it on a new
//! head model: command +10° and see that it looks left.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeadModel {
    EviD70,
    EviD100,
    EviD30,
}

/// One row of the table in this module's docs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadUnits {
    pub pan_max_deg: f64,
    pub pan_max_units: i16,
    pub tilt_min_deg: f64,
    pub tilt_min_units: i16,
    pub tilt_max_deg: f64,
    pub tilt_max_units: i16,
    pub max_pan_speed: u8,
    pub max_tilt_speed: u8,
    /// +1 if VISCA's positive pan is counter-clockwise, −1 if clockwise.
    pub pan_sign: f64,
}

impl HeadModel {
    pub fn units(self) -> HeadUnits {
        let (pan_max_deg, pan_max_units, tilt, max_tilt_speed) = match self {
            Self::EviD70 => (170.0, 2267, (-30.0, -400, 90.0, 1200), 0x17),
            Self::EviD100 => (100.0, 1440, (-25.0, -360, 25.0, 360), 0x14),
            Self::EviD30 => (100.0, 880, (-25.0, -300, 25.0, 300), 0x14),
        };
        HeadUnits {
            pan_max_deg,
            pan_max_units,
            tilt_min_deg: tilt.0,
            tilt_min_units: tilt.1,
            tilt_max_deg: tilt.2,
            tilt_max_units: tilt.3,
            max_pan_speed: 0x18,
            max_tilt_speed,
            pan_sign: -1.0,
        }
    }
}

impl HeadUnits {
    pub fn pan_max_rad(&self) -> f64 {
        self.pan_max_deg.to_radians()
    }

    /// Our pan angle (CCW positive) to VISCA units, limited to the head's range.
    pub fn pan_to_units(&self, pan_rad: f64) -> i16 {
        let deg = (self.pan_sign * pan_rad.to_degrees()).clamp(-self.pan_max_deg, self.pan_max_deg);
        let per_deg = f64::from(self.pan_max_units) / self.pan_max_deg;
        // Within ±pan_max_units by the clamp above.
        (deg * per_deg).round() as i16
    }

    pub fn pan_from_units(&self, units: i16) -> f64 {
        let per_deg = f64::from(self.pan_max_units) / self.pan_max_deg;
        (self.pan_sign * f64::from(units) / per_deg).to_radians()
    }

    pub fn tilt_to_units(&self, tilt_rad: f64) -> i16 {
        let deg = tilt_rad
            .to_degrees()
            .clamp(self.tilt_min_deg, self.tilt_max_deg);
        let per_deg = f64::from(self.tilt_max_units) / self.tilt_max_deg;
        (deg * per_deg).round() as i16
    }

    pub fn tilt_from_units(&self, units: i16) -> f64 {
        let per_deg = f64::from(self.tilt_max_units) / self.tilt_max_deg;
        (f64::from(units) / per_deg).to_radians()
    }
}
