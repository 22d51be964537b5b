//! The unit table: how each Pioneer model's raw SIP and command units convert to SI.
//!
//! Values are those of ARIA's robot parameter files (`params/<model>.p`, "Conversion
//! factors"). The "-sh" models (and every robot with ARCOS/AROS firmware) report distances in
//! millimetres already; older P2OS firmware reports raw encoder units.
//!
//! | model     | DistConvFactor (mm/unit) | AngleConvFactor (rad/unit) | VelConvFactor (mm/s per unit) | RangeConvFactor (mm/unit) | DiffConvFactor (1/mm) |
//! |-----------|------|----------|-----|-------|--------|
//! | `p2dx`    | 0.840 | 0.001534 | 1.0 | 0.268 | 0.0056 |
//! | `p3dx`    | 0.485 | 0.001534 | 1.0 | 1.0   | 0.0056 |
//! | `p3dx-sh` | 1.0   | 0.001534 | 1.0 | 1.0   | 0.0056 |
//! | `p3at`    | 0.465 | 0.001534 | 1.0 | 1.0   | 0.0034 |
//! | `p3at-sh` | 1.0   | 0.001534 | 1.0 | 1.0   | 0.0034 |
//! | `p2at`    | 1.32  | 0.001534 | 1.0 | 0.268 | 0.0034 |
//! | `powerbot`| 0.5813 | 0.001534 | 1.0 | 1.0  | 0.00373 |
//! | `p2pb`    | 0.424 | 0.001534 | 1.0 | 0.268 | 0.0056 |
//! | `peoplebot-sh` | 1.0 | 0.001534 | 1.0 | 1.0 | 0.006 |
//!
//! The last four rows are from reedhedges/AriaCoda `params/p2at.p`, `powerbot.p`, `p2pb.p`
//! and `peoplebot-sh.p`, section "Conversion factors". DiffConvFactor is only used when the
//! SIP has no rotational velocity field: newer firmware sends it (ARIA,
//! `ArRobot::processMotorPacket`; the `.p` files say "unused in newer firmware that
//! calculates and returns this").
//!
//! AngleConvFactor is 2π/4096. DiffConvFactor turns half the wheel speed difference (mm/s)
//! into a turn rate (rad/s). VEL takes mm/s and RVEL degrees/s on every model.

use serde::{Deserialize, Serialize};

/// A Pioneer base model, named as ARIA and the SYNC2 subtype name it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BaseModel {
    P2dx,
    P3dx,
    P3dxSh,
    P3at,
    P3atSh,
    P2at,
    Powerbot,
    P2pb,
    PeoplebotSh,
}

/// Conversion factors of one model (see the table in this module's docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConvFactors {
    pub dist_mm_per_unit: f64,
    pub angle_rad_per_unit: f64,
    pub vel_mm_s_per_unit: f64,
    pub range_mm_per_unit: f64,
    pub diff_per_mm: f64,
}

const fn factors(dist: f64, range: f64, diff: f64) -> ConvFactors {
    ConvFactors {
        dist_mm_per_unit: dist,
        angle_rad_per_unit: 0.001534,
        vel_mm_s_per_unit: 1.0,
        range_mm_per_unit: range,
        diff_per_mm: diff,
    }
}

/// The one table: model, subtype name, factors.
const TABLE: [(BaseModel, &str, ConvFactors); 9] = [
    (BaseModel::P2dx, "p2dx", factors(0.840, 0.268, 0.0056)),
    (BaseModel::P3dx, "p3dx", factors(0.485, 1.0, 0.0056)),
    (BaseModel::P3dxSh, "p3dx-sh", factors(1.0, 1.0, 0.0056)),
    (BaseModel::P3at, "p3at", factors(0.465, 1.0, 0.0034)),
    (BaseModel::P3atSh, "p3at-sh", factors(1.0, 1.0, 0.0034)),
    (BaseModel::P2at, "p2at", factors(1.32, 0.268, 0.0034)),
    (
        BaseModel::Powerbot,
        "powerbot",
        factors(0.5813, 1.0, 0.00373),
    ),
    (BaseModel::P2pb, "p2pb", factors(0.424, 0.268, 0.0056)),
    (
        BaseModel::PeoplebotSh,
        "peoplebot-sh",
        factors(1.0, 1.0, 0.006),
    ),
];

impl BaseModel {
    fn row(self) -> &'static (BaseModel, &'static str, ConvFactors) {
        // Every variant has a row (the table is indexed in variant order; tests check it).
        &TABLE[self as usize]
    }

    pub fn factors(self) -> ConvFactors {
        self.row().2
    }

    /// The subtype name the robot reports in its SYNC2 reply.
    pub fn subtype(self) -> &'static str {
        self.row().1
    }

    pub fn from_subtype(name: &str) -> Option<Self> {
        TABLE
            .iter()
            .find(|(_, n, _)| n.eq_ignore_ascii_case(name))
            .map(|(m, _, _)| *m)
    }

    pub fn all() -> impl Iterator<Item = Self> {
        TABLE.iter().map(|(m, _, _)| *m)
    }
}
