//! Newer firmware's motor SIP and the unit rows, against ARIA (reedhedges/AriaCoda):
//! `src/ArRobot.cpp`, `ArRobot::processMotorPacket` (which types it takes, the order and
//! size of the fields after the sonar block, `myRotVel = bufToByte2() / 10.0` else
//! `(rightVel - leftVel) / 2 * DiffConvFactor`), and `params/*.p`, section "Conversion
//! factors". The SIP bytes are written out by hand in ARIA's field order, not made by our
//! encoder.

use super::models::BaseModel;
use super::sip::MotorSip;
use super::sip_extras::charge_state_name;
use super::{OdometryTracker, P2osError};
use crate::hardware::device::HealthCell;
use crate::health::PowerHealth;

/// Type, x, y, th, left and right velocity, battery byte, stall, control, flags, compass,
/// one sonar reading: the fixed part ARIA reads first.
#[rustfmt::skip]
const FIXED: [u8; 23] = [
    0x33,                   // motor SIP, moving
    0x00, 0x01, 0x00, 0x02, // x 0x0100, y 0x0200
    0x00, 0x04,             // th 1024 (90°)
    0x9C, 0xFF, 0x64, 0x00, // left -100, right +100 (mm/s)
    0x7D,                   // battery 12.5 V
    0x00, 0x00, 0x00, 0x00, // stall and bumpers, control
    0x01, 0x00, 0x00,       // flags (motors on), compass
    0x01, 0x00, 0xF4, 0x01, // one sonar reading: number 0, range 500
];

/// What ARCOS appends, in `processMotorPacket`'s order.
#[rustfmt::skip]
const EXTRAS: [u8; 18] = [
    0x00, 0x00, 0x00, 0xFF, 0x00, // analog port selected (2), analog, digin, digout
    0x71, 0x00,                   // battery x10: 113 = 11.3 V
    0x01,                         // charge state: bulk
    0x84, 0x03,                   // rotvel: 900 = 90.0 °/s
    0x04, 0x00,                   // fault flags 0x0004
    0x00, 0x00,                   // lateral velocity
    0x1E,                         // temperature 30 °C
    0x50,                         // state of charge 80 %
    0x00, 0x00,                   // (the µs time begins: not read)
];

fn sip(extras: &[u8]) -> MotorSip {
    let mut p = FIXED.to_vec();
    p.extend_from_slice(extras);
    MotorSip::parse(&p).unwrap().unwrap()
}

#[test]
fn optional_sip_fields_are_read_in_aria_order() {
    let s = sip(&EXTRAS[..16]);
    assert_eq!(s.sonar, vec![(0, 500)]);
    let x = s.extras;
    assert_eq!(x.io, Some((0, 0, 0xFF, 0)));
    assert_eq!(x.battery_dv, Some(113));
    assert_eq!(x.charge_state.map(charge_state_name), Some("bulk"));
    assert_eq!(x.rot_vel_ddeg_s, Some(900));
    assert_eq!(x.fault_flags, Some(4));
    assert_eq!(x.lat_vel_mm_s, Some(0));
    assert_eq!(
        (x.temperature_c, x.state_of_charge_pct),
        (Some(30), Some(80))
    );
    assert_eq!(x.cut, None);
    // Older firmware ends after the sonar block: nothing optional.
    assert_eq!(sip(&[]).extras, Default::default());
}

/// The turn rate came from DiffConvFactor, which the parameter files call "unused in newer
/// firmware that calculates and returns this": newer firmware's own rotvel is used.
#[test]
fn turn_rate_comes_from_the_sip_rotvel_when_present() {
    let mut t = OdometryTracker::new(BaseModel::P3dx.factors());
    let with = t.update(&sip(&EXTRAS[..10]), 0.0);
    // 900 tenths of a degree a second.
    assert!((with.angular_rad_s - 90f64.to_radians()).abs() < 1e-12);
    // Without it, as ARIA: (100 - (-100)) / 2 mm/s * 0.0056 (p3dx DiffConvFactor).
    let without = t.update(&sip(&[]), 0.1);
    assert!((without.angular_rad_s - 0.56).abs() < 1e-12);
}

#[test]
fn a_sip_cut_inside_an_optional_field_keeps_the_fields_before_it() {
    let x = sip(&EXTRAS[..9]).extras;
    assert_eq!((x.battery_dv, x.charge_state), (Some(113), Some(1)));
    assert_eq!(x.rot_vel_ddeg_s, None);
    assert_eq!(x.cut, Some("rotational velocity"));
    let x = sip(&EXTRAS[..3]).extras;
    assert_eq!((x.io, x.cut), (None, Some("digital I/O")));
}

/// ARIA: `if (packet->getID() != 0x32 && packet->getID() != 0x33) return false;`. Any 0x3s
/// type was read as a motor SIP.
#[test]
fn only_the_motor_sip_types_aria_accepts_are_read() {
    let mut p = FIXED.to_vec();
    for kind in [0x32, 0x33] {
        p[0] = kind;
        assert!(matches!(MotorSip::parse(&p), Ok(Some(_))), "{kind:#x}");
    }
    for kind in [0x30, 0x31, 0x34, 0x3F] {
        p[0] = kind;
        assert_eq!(MotorSip::parse(&p), Err(P2osError::UnknownSipType(kind)));
    }
    p[0] = 0x20; // a configuration packet: not a SIP at all
    assert_eq!(MotorSip::parse(&p), Ok(None));
}

/// `params/p2at.p`, `powerbot.p`, `p2pb.p`, `peoplebot-sh.p` (AriaCoda): DistConvFactor,
/// RangeConvFactor, DiffConvFactor; AngleConvFactor 0.00153 (2π/4096) and VelConvFactor 1 in
/// each.
#[test]
fn unit_rows_are_arias_parameter_files() {
    for (model, name, dist, range, diff) in [
        (BaseModel::P2at, "p2at", 1.32, 0.268, 0.0034),
        (BaseModel::Powerbot, "powerbot", 0.5813, 1.0, 0.00373),
        (BaseModel::P2pb, "p2pb", 0.424, 0.268, 0.0056),
        (BaseModel::PeoplebotSh, "peoplebot-sh", 1.0, 1.0, 0.006),
    ] {
        let f = model.factors();
        assert_eq!(model.subtype(), name);
        assert_eq!(
            (f.dist_mm_per_unit, f.range_mm_per_unit, f.diff_per_mm),
            (dist, range, diff),
            "{name}"
        );
        assert_eq!(f.vel_mm_s_per_unit, 1.0);
        assert!((f.angle_rad_per_unit - 0.00153).abs() < 5e-6, "{name}");
        assert_eq!(BaseModel::from_subtype(name), Some(model));
    }
}

/// A low battery and fault flags reach the base's health once (a voltage that wanders below
/// the limit is one warning, not one per SIP), and go into `last_error` for the operator.
#[test]
fn low_battery_and_fault_flags_are_noted_once() {
    let h = HealthCell::new("base");
    let power = |battery_v: f64, fault_flags| PowerHealth {
        battery_v,
        low_battery: battery_v < 11.5,
        charge_state: None,
        state_of_charge_pct: None,
        temperature_c: None,
        fault_flags: Some(fault_flags),
    };
    h.set_power(power(12.4, 0));
    assert_eq!(h.get().faults, 0);
    h.set_power(power(11.3, 0));
    h.set_power(power(11.2, 0));
    let got = h.get();
    assert_eq!(got.faults, 1);
    assert_eq!(
        got.last_error.as_deref(),
        Some("base: battery low (11.3 V)")
    );
    assert_eq!(got.power.as_ref().map(|p| p.battery_v), Some(11.2));
    h.set_power(power(11.2, 4));
    let got = h.get();
    assert_eq!(got.faults, 2);
    assert!(got.last_error.unwrap().contains("fault flags 0x0004"));
}
