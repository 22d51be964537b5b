//! A telegram recorded from a real LMS111, not written by our encoder: SICKAG/sick_scan_xd
//! (Apache-2.0), `test/emulator/scandata/20210302_lms111.pcapng.json`, the first
//! `sSN LMDscandata` payload (TCP, 1191 bytes, `tcp.time_relative` 1.6268670558929443),
//! copied byte for byte into `fixtures/lms111_scandata.hex`. Expected values are read off the
//! bytes at the offsets sick_scan_xd's parser uses (`driver/src/sick_lmd_scandata_parser.cpp`,
//! `parseCommonBinaryResultTelegram`: SystemCountScan at 0x26, scan frequency at 52,
//! measurement frequency at 56, encoders at 60, channel header of 21 bytes with scale at +5,
//! offset at +9, start angle at +13, step at +17, count at +19), and the range rule of its
//! `process_dist`: `data * scaleFactor * 0.001 + scaleFactorOffset` metres.

use super::framing::Decoder;
use super::messages::Reply;
use super::telegram::ScanTelegram;
use super::{Dialect, LaserModel};
use crate::types::Pose2;

fn recorded() -> Vec<u8> {
    include_str!("fixtures/lms111_scandata.hex")
        .trim()
        .split(':')
        .map(|b| u8::from_str_radix(b, 16).unwrap())
        .collect()
}

fn telegram() -> ScanTelegram {
    let mut d = Decoder::new(Dialect::ColaB);
    d.push(&recorded());
    let payload = d
        .next_telegram()
        .expect("framing and XOR as the scanner sent them");
    let Reply::Scan { event, telegram } = Reply::decode(Dialect::ColaB, &payload).unwrap() else {
        panic!("not a scan")
    };
    assert!(event, "sSN: the event stream");
    *telegram
}

#[test]
fn recorded_lms111_scan_decodes_at_sick_scan_xd_offsets() {
    let t = telegram();
    assert_eq!((t.version, t.device_number), (1, 1));
    assert_eq!(t.serial_number, 0x0114_097A);
    assert_eq!((t.telegram_counter, t.scan_counter), (0xF768, 4));
    // SystemCountScan (0x26) and SystemCountTransmit (0x2A), µs.
    assert_eq!(t.time_since_start_us, 0x7428_7D59);
    assert_eq!(t.time_of_transmission_us, 0x7428_8993);
    // 50 Hz (scanFrequencyX100 = 5000) and 36 kHz (measurementFrequencyDiv100 = 360).
    assert_eq!((t.scan_frequency, t.measurement_frequency), (5000, 360));
    assert!(t.encoders.is_empty());
    let c = &t.channels16[0];
    assert_eq!(c.content, "DIST1");
    assert_eq!((c.scale, c.offset), (1.0, 0.0));
    // -45° start (-450000), 0.5° step (5000), 541 values: the LMS111's 270°.
    assert_eq!((c.start_angle, c.angular_step), (-450_000, 5000));
    assert_eq!(c.values.len(), 541);
    assert_eq!(
        (c.values[0], c.values[1], c.values[540]),
        (0x5D, 0x50, 0x4D)
    );
    assert!(t.channels8.is_empty());

    let scan = t
        .to_scan(LaserModel::Lms1xx, Pose2::default(), Some(541))
        .unwrap();
    // Our laser frame: the telegram's angle minus 90° (the scanner's 90° is ahead).
    assert!((scan.angle_min_rad - (-135f64).to_radians()).abs() < 1e-12);
    assert!((scan.angle_increment_rad - 0.5f64.to_radians()).abs() < 1e-12);
    assert_eq!(scan.ranges_m.len(), 541);
    assert!((scan.ranges_m[0] - 0.093).abs() < 1e-6);
    assert!((scan.ranges_m[540] - 0.077).abs() < 1e-6);
}

/// The recorded LMS111 reports device status bytes `01 00` with every good scan. The driver
/// read 2 and 4 as pollution warnings and errors, which no source found says (sick_scan_xd
/// never reads the field), and dropped any other value as "unknown device status": every
/// scan of this scanner would have been rejected.
#[test]
fn recorded_lms111_status_0x0100_is_reported_not_a_reason_to_drop_its_scans() {
    let t = telegram();
    assert_eq!(t.device_status, 0x0100);
    let (usable, meaning) = t.status_problem().unwrap();
    assert!(usable);
    assert_eq!(meaning, "device status 0x0100 (meaning unknown)");
    assert!(t
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .is_ok());
    // 0 and 1 are the two values the sources agree on.
    let mut ok = t.clone();
    ok.device_status = 0;
    assert_eq!(ok.status_problem(), None);
    ok.device_status = 1;
    let err = ok
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .unwrap_err();
    assert!(err.to_string().contains("device error"), "{err}");
    // A 2 is no longer called a pollution warning.
    ok.device_status = 2;
    assert!(!ok.status_problem().unwrap().1.contains("pollution"));
}

/// The channel's offset was added to the millimetres; sick_scan_xd adds it to the metres
/// (`(float) data[i] * scaleFactor_001 + scaleFactorOffset`).
#[test]
fn scale_offset_is_added_in_metres_as_sick_scan_xd_does() {
    let mut t = telegram();
    t.channels16[0].offset = 0.25;
    let scan = t
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .unwrap();
    // 93 mm * 1.0 * 0.001 + 0.25 m.
    assert!(
        (scan.ranges_m[0] - 0.343).abs() < 1e-6,
        "{}",
        scan.ranges_m[0]
    );
    t.channels16[0].offset = 0.0;
    t.channels16[0].scale = 2.0;
    let scan = t
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .unwrap();
    assert!((scan.ranges_m[0] - 0.186).abs() < 1e-6);
}

/// A 0 (no echo, dazzled, or closer than the scanner measures) was +inf, free space up to
/// the range maximum. sick_scan_xd publishes it as 0 m, below range_min: not a reading.
#[test]
fn zero_range_from_the_scanner_never_clears_free_space() {
    let mut t = telegram();
    t.channels16[0].values[270] = 0;
    let scan = t
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .unwrap();
    assert!(scan.ranges_m[270].is_nan());
    assert!(scan.ranges_m[269].is_finite());
}
