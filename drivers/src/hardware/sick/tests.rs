//! SICK codec tests: hand-written telegrams in both dialects, errors, resync, properties.

use proptest::prelude::*;

use super::fields::{AsciiReader, BinaryReader};
use super::framing::{frame, Decoder, ETX, MAX_TELEGRAM, STX};
use super::messages::{Reply, Request};
use super::telegram::{Channel, ScanTelegram};
use super::{Dialect, LaserModel, SickError};
use crate::test_support::fuzz;
use crate::types::Pose2;

/// An LMS1xx scan as the telegram listing shows one, cut to five values: -45° start,
/// 0.5° step, 50 Hz, values 0 (no echo), 1000, 2000, 4000, 8000 mm.
const COLA_A_SCAN: &[u8] = b"sSN LMDscandata 1 1 89A27F 0 0 343 347 27477BA9 2747813B 0 0 7 0 0 \
1388 168 0 1 DIST1 3F800000 00000000 FFF92230 1388 5 0 3E8 7D0 FA0 1F40 0 0 0 0 0 0";

fn cola_b_scan() -> Vec<u8> {
    let mut p = b"sSN LMDscandata ".to_vec();
    #[rustfmt::skip]
    p.extend_from_slice(&[
        0x00, 0x01, 0x00, 0x01, 0x00, 0x89, 0xA2, 0x7F, // version, device, serial
        0x00, 0x00, 0x03, 0x43, 0x03, 0x47,             // status, telegram and scan counters
        0x27, 0x47, 0x7B, 0xA9, 0x27, 0x47, 0x81, 0x3B, // times, µs
        0x00, 0x00, 0x07, 0x00, 0x00, 0x00,             // inputs, outputs, layer angle
        0x00, 0x00, 0x13, 0x88, 0x00, 0x00, 0x01, 0x68, // scan and measurement frequency
        0x00, 0x00, 0x00, 0x01,                         // no encoder, one 16-bit channel
        b'D', b'I', b'S', b'T', b'1',
        0x3F, 0x80, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, // scale 1.0, offset 0
        0xFF, 0xF9, 0x22, 0x30, 0x13, 0x88, 0x00, 0x05, // start -45°, step 0.5°, 5 values
        0x00, 0x00, 0x03, 0xE8, 0x07, 0xD0, 0x0F, 0xA0, 0x1F, 0x40,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    ]);
    p
}

fn check_scan(telegram: &ScanTelegram) {
    assert_eq!(telegram.serial_number, 0x89A27F);
    assert_eq!(telegram.scan_counter, 0x347);
    assert_eq!(telegram.time_since_start_us, 0x27477BA9);
    assert_eq!(telegram.scan_frequency, 5000);
    let scan = telegram
        .to_scan(LaserModel::Lms1xx, Pose2::new(0.1, 0.0, 0.0), None)
        .unwrap();
    assert!((scan.angle_min_rad - (-135f64).to_radians()).abs() < 1e-12);
    assert!((scan.angle_increment_rad - 0.5f64.to_radians()).abs() < 1e-12);
    // 0 is no measurement: unknown (NaN), never free space.
    assert!(scan.ranges_m[0].is_nan());
    assert_eq!(scan.ranges_m[1..], [1.0, 2.0, 4.0, 8.0]);
    assert_eq!(scan.range_max_m, 20.0);
    assert_eq!(scan.laser_in_robot, Pose2::new(0.1, 0.0, 0.0));
}

fn decode_one(dialect: Dialect, wire: &[u8]) -> Reply {
    let mut d = Decoder::new(dialect);
    d.push(wire);
    Reply::decode(dialect, &d.next_telegram().unwrap()).unwrap()
}

#[test]
fn cola_a_scan_telegram_parses() {
    let Reply::Scan { event, telegram } =
        decode_one(Dialect::ColaA, &frame(Dialect::ColaA, COLA_A_SCAN))
    else {
        panic!("not a scan");
    };
    assert!(event);
    check_scan(&telegram);
    // Written back, it is the same telegram.
    let again = Reply::Scan {
        event: true,
        telegram,
    }
    .encode(Dialect::ColaA);
    assert_eq!(again, frame(Dialect::ColaA, COLA_A_SCAN));
}

#[test]
fn cola_b_scan_telegram_parses_and_checks_the_xor() {
    let wire = frame(Dialect::ColaB, &cola_b_scan());
    let Reply::Scan { telegram, .. } = decode_one(Dialect::ColaB, &wire) else {
        panic!("not a scan");
    };
    check_scan(&telegram);
    assert_eq!(
        Reply::Scan {
            event: true,
            telegram
        }
        .encode(Dialect::ColaB),
        wire
    );
    let mut bad = wire.clone();
    let last = bad.len() - 1;
    bad[last] ^= 0x55;
    let mut d = Decoder::new(Dialect::ColaB);
    d.push(&[bad, wire].concat());
    assert!(d.next_telegram().is_some());
    assert!(d.next_telegram().is_none());
    assert!(d.faults() >= 1);
}

#[test]
fn requests_are_the_manual_telegrams() {
    let a = Dialect::ColaA;
    assert_eq!(
        Request::Login {
            level: 3,
            password: 0xF4724744
        }
        .encode(a),
        b"\x02sMN SetAccessMode 03 F4724744\x03"
    );
    assert_eq!(
        Request::ScanStream(true).encode(a),
        b"\x02sEN LMDscandata 1\x03"
    );
    assert_eq!(Request::ReadScan.encode(a), b"\x02sRN LMDscandata\x03");
    let b = Request::ScanStream(true).encode(Dialect::ColaB);
    let mut expected = vec![2, 2, 2, 2, 0, 0, 0, 17];
    expected.extend_from_slice(b"sEN LMDscandata \x01");
    expected.push(expected[8..].iter().fold(0, |x, y| x ^ y));
    assert_eq!(b, expected);
    assert_eq!(expected[expected.len() - 1], 0x33);
}

#[test]
fn sfa_errors_are_named() {
    let reply = decode_one(Dialect::ColaA, b"\x02sFA 5\x03");
    let err = reply.error().unwrap();
    assert_eq!(
        err,
        SickError::Sopas {
            code: 5,
            name: "INVALID_DATA"
        }
    );
    assert!(err.to_string().contains("sFA 5 (INVALID_DATA)"), "{err}");
    let b = decode_one(
        Dialect::ColaB,
        &Reply::Error { code: 0x0D }.encode(Dialect::ColaB),
    );
    assert_eq!(b, Reply::Error { code: 13 });
}

#[test]
fn truncated_wrong_and_faulty_scans_are_rejected() {
    let cut = &COLA_A_SCAN[..COLA_A_SCAN.len() - 20];
    assert!(Reply::decode(Dialect::ColaA, cut).is_err());
    let Reply::Scan { telegram, .. } = Reply::decode(Dialect::ColaA, COLA_A_SCAN).unwrap() else {
        panic!()
    };
    let wrong_count = telegram.to_scan(LaserModel::Lms1xx, Pose2::default(), Some(541));
    assert!(matches!(wrong_count, Err(SickError::BadScan(m)) if m.contains("expected 541")));
    let mut nan = (*telegram).clone();
    nan.channels16[0].scale = f32::NAN;
    assert!(nan
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .is_err());
    let mut broken = (*telegram).clone();
    broken.device_status = 1;
    let err = broken
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .unwrap_err();
    assert!(err.to_string().contains("device error"), "{err}");
    broken.device_status = 2;
    assert!(broken
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .is_ok());
}

#[test]
fn cola_a_resyncs_on_a_telegram_cut_short_and_reassembles_bytes() {
    let wire = [
        &b"\x02sSN LMDsc"[..],
        b"junk",
        &frame(Dialect::ColaA, b"sEA LMDscandata 1"),
    ]
    .concat();
    let mut d = Decoder::new(Dialect::ColaA);
    let mut got = Vec::new();
    for b in wire {
        d.push(&[b]);
        while let Some(t) = d.next_telegram() {
            got.push(t);
        }
    }
    assert_eq!(got, vec![b"sEA LMDscandata 1".to_vec()]);
    assert_eq!(d.faults(), 1);
}

fn arb_channel(bits8: bool) -> impl Strategy<Value = Channel> {
    let max = if bits8 { 255u16 } else { u16::MAX };
    (
        any::<f32>().prop_filter("finite", |f| f.is_finite()),
        any::<i32>(),
        any::<u16>(),
        proptest::collection::vec(0..=max, 0..50),
    )
        .prop_map(move |(scale, start_angle, angular_step, values)| Channel {
            content: if bits8 {
                "RSSI1".into()
            } else {
                "DIST1".into()
            },
            scale,
            offset: 0.0,
            start_angle,
            angular_step,
            values,
        })
}

fn arb_telegram() -> impl Strategy<Value = ScanTelegram> {
    (
        any::<(u16, u32, u16, u16, u32, u32)>(),
        proptest::collection::vec(arb_channel(false), 0..3),
        proptest::collection::vec(arb_channel(true), 0..2),
        proptest::collection::vec(any::<(u32, u16)>(), 0..2),
    )
        .prop_map(
            |((version, serial_number, device_status, scan_counter, t, f), c16, c8, encoders)| {
                ScanTelegram {
                    version,
                    serial_number,
                    device_status,
                    scan_counter,
                    time_since_start_us: t,
                    scan_frequency: f,
                    channels16: c16,
                    channels8: c8,
                    encoders,
                    ..ScanTelegram::default()
                }
            },
        )
}

proptest! {
    #[test]
    fn scan_telegrams_round_trip(telegram in arb_telegram(), event in any::<bool>(), b in any::<bool>()) {
        let dialect = if b { Dialect::ColaB } else { Dialect::ColaA };
        let reply = Reply::Scan { event, telegram: Box::new(telegram) };
        prop_assert_eq!(decode_one(dialect, &reply.encode(dialect)), reply);
    }

    #[test]
    fn requests_and_small_replies_round_trip(level in any::<u8>(), password in any::<u32>(), on in any::<bool>(),
        code in any::<u16>(), b in any::<bool>()) {
        let dialect = if b { Dialect::ColaB } else { Dialect::ColaA };
        for req in [Request::Login { level, password }, Request::ScanStream(on), Request::ReadScan] {
            let mut d = Decoder::new(dialect);
            d.push(&req.encode(dialect));
            prop_assert_eq!(Request::decode(dialect, &d.next_telegram().unwrap()).unwrap(), Some(req));
        }
        for reply in [Reply::Login { granted: on }, Reply::ScanStream { enabled: on }, Reply::Error { code }] {
            prop_assert_eq!(decode_one(dialect, &reply.encode(dialect)), reply);
        }
    }
}

#[test]
fn nine_encoders_were_read_as_eight_and_the_rest_as_the_wrong_fields() {
    // 9 encoders used to read 8 and take the ninth's fields as the channel count.
    let text =
        String::from_utf8_lossy(COLA_A_SCAN).replace("1388 168 0 1 DIST1", "1388 168 9 1 DIST1");
    let err = Reply::decode(Dialect::ColaA, text.as_bytes()).unwrap_err();
    assert_eq!(
        err,
        SickError::TooMany {
            what: "number of encoders",
            count: 9,
            max: 8
        }
    );
    assert!(err.to_string().contains("number of encoders = 9"), "{err}");
}

#[test]
fn subnormal_scale_factor_gave_zero_ranges() {
    // Found by fuzz_sick_scan_fields_that_lie at 20000 cases: scale `1` is the f32 bits
    // 0x00000001 (1.4e-45), positive and finite, so accepted; every range became 0 m.
    let text = String::from_utf8_lossy(COLA_A_SCAN).replace("DIST1 3F800000", "DIST1 1");
    let Reply::Scan { telegram, .. } = Reply::decode(Dialect::ColaA, text.as_bytes()).unwrap()
    else {
        panic!("not a scan");
    };
    let err = telegram
        .to_scan(LaserModel::Lms1xx, Pose2::default(), None)
        .unwrap_err();
    assert!(err.to_string().contains("scale"), "{err}");
}

#[test]
fn framers_hold_at_most_one_telegram_of_garbage() {
    let mut a = Decoder::new(Dialect::ColaA);
    a.push(&[STX]);
    for _ in 0..3 {
        a.push(&[b'x'; 30_000]);
        assert!(a.next_telegram().is_none());
        assert!(a.buffered() <= MAX_TELEGRAM, "{}", a.buffered());
    }
    let mut b = Decoder::new(Dialect::ColaB);
    // The longest length accepted, then more bytes than it: the checksum decides.
    b.push(&[2, 2, 2, 2, 0, 1, 0, 0]);
    for _ in 0..3 {
        b.push(&[1; 30_000]);
        assert!(b.next_telegram().is_none());
        assert!(b.buffered() <= 9 + MAX_TELEGRAM, "{}", b.buffered());
    }
}

/// Pushes `wire` in chunks of the given sizes (the rest in one), draining after each push;
/// the telegrams, checking after every drain that the buffer holds at most one telegram.
fn feed(d: &mut Decoder, wire: &[u8], chunks: &[usize]) -> Result<Vec<Vec<u8>>, TestCaseError> {
    let mut got = Vec::new();
    let mut pushed = 0;
    for now in fuzz::pieces(wire, chunks) {
        d.push(now);
        pushed += now.len();
        while let Some(t) = d.next_telegram() {
            // (CoLa A may frame an empty telegram, STX ETX: not SOPAS, an error later.)
            prop_assert!(t.len() <= MAX_TELEGRAM);
            got.push(t);
        }
        // Never more than arrived, never more than one telegram's worth.
        prop_assert!(
            d.buffered() <= pushed.min(9 + MAX_TELEGRAM),
            "{} held",
            d.buffered()
        );
    }
    Ok(got)
}

/// Every parser on one telegram; a scan that is accepted must be usable, an error must name
/// its field.
fn parse_all(dialect: Dialect, t: &[u8]) -> Result<(), TestCaseError> {
    let _ = Request::decode(dialect, t);
    match Reply::decode(dialect, t) {
        Ok(Reply::Scan { telegram, .. }) => {
            for model in [LaserModel::Lms1xx, LaserModel::Tim5xx] {
                if let Ok(scan) = telegram.to_scan(model, Pose2::default(), None) {
                    check_usable(&scan)?;
                }
            }
        }
        Ok(_) => {}
        Err(e) => check_named(&e)?,
    }
    Ok(())
}

fn check_named(e: &SickError) -> Result<(), TestCaseError> {
    match e {
        SickError::Missing { what }
        | SickError::BadNumber { what, .. }
        | SickError::Range { what, .. }
        | SickError::TooMany { what, .. } => prop_assert!(!what.is_empty()),
        SickError::NotSopas(_) => {}
        other => prop_assert!(false, "decode gave {:?}", other),
    }
    prop_assert!(e.to_string().starts_with("SICK "));
    Ok(())
}

fn check_usable(scan: &crate::types::LaserScan) -> Result<(), TestCaseError> {
    let n = scan.ranges_m.len();
    prop_assert!((2..=super::telegram::MAX_BEAMS).contains(&n));
    // NaN is unknown (a 0, no measurement); every other range is a positive distance.
    prop_assert!(scan.ranges_m.iter().all(|r| r.is_nan() || *r > 0.0));
    prop_assert!(scan.angle_min_rad.is_finite() && scan.angle_increment_rad > 0.0);
    prop_assert!(scan.angle_increment_rad * (n - 1) as f64 <= std::f64::consts::TAU + 1e-9);
    Ok(())
}

/// Telegrams a scanner sends: scans, short replies, errors.
fn arb_payload(dialect: Dialect) -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        arb_telegram().prop_map(move |t| Reply::Scan {
            event: true,
            telegram: Box::new(t)
        }
        .encode(dialect)),
        any::<bool>().prop_map(move |on| Reply::ScanStream { enabled: on }.encode(dialect)),
        any::<u16>().prop_map(move |code| Reply::Error { code }.encode(dialect)),
        any::<bool>().prop_map(move |g| Reply::Login { granted: g }.encode(dialect)),
    ]
    .prop_map(move |wire| {
        // Back to the payload: the framer's job is what is tested.
        let mut d = Decoder::new(dialect);
        d.push(&wire);
        d.next_telegram().unwrap_or_default()
    })
}

/// Stray bytes between telegrams: no STX (0x02), so none can start one. CoLa A junk may
/// hold ETX and text; CoLa B junk anything else.
fn arb_junk() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(
        prop_oneof![Just(ETX), Just(b' '), any::<u8>()].prop_filter("no STX", |&b| b != STX),
        0..12,
    )
}

/// A scan telegram's tokens with some replaced by values that lie (huge counts, NaN and
/// infinite reals, negative and over-wide numbers, junk), removed or repeated.
fn arb_lying_cola_a() -> impl Strategy<Value = Vec<u8>> {
    let token = prop_oneof![
        Just("FFFF"),
        Just("FFFFFFFF"),
        Just("0"),
        Just("1"),
        Just("9"),
        Just("2710"),
        Just("7FC00000"),
        Just("7F800000"),
        Just("FF800000"),
        Just("00000001"),
        Just("+99999999999"),
        Just("-1"),
        Just("-2147483649"),
        Just("zz"),
        Just(""),
        Just("DIST1"),
        Just("RSSI1"),
    ];
    let edit = (any::<usize>(), 0u8..3, token);
    proptest::collection::vec(edit, 1..5).prop_map(|edits| {
        let text = String::from_utf8_lossy(COLA_A_SCAN).into_owned();
        let mut tokens: Vec<String> = text.split(' ').map(str::to_owned).collect();
        for (at, how, t) in edits {
            // Keep `sSN LMDscandata` so the fields are what gets read.
            let i = 2 + at % (tokens.len() - 2);
            match how {
                0 => tokens[i] = t.to_owned(),
                1 => {
                    tokens.remove(i);
                }
                _ => tokens.insert(i, t.to_owned()),
            }
            if tokens.len() < 3 {
                tokens.push("0".into());
            }
        }
        tokens.join(" ").into_bytes()
    })
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_sick_raw_bytes_never_panic_and_stay_bounded(
        bytes in proptest::collection::vec(any::<u8>(), 0..800),
        chunks in proptest::collection::vec(0usize..64, 0..12),
    ) {
        fuzz::within("sick raw bytes", move || -> Result<(), TestCaseError> {
            for dialect in [Dialect::ColaA, Dialect::ColaB] {
                let mut d = Decoder::new(dialect);
                for t in feed(&mut d, &bytes, &chunks)? {
                    parse_all(dialect, &t)?;
                }
                parse_all(dialect, &bytes)?;
                let _ = ScanTelegram::read(&mut AsciiReader::new(&bytes));
                let _ = ScanTelegram::read(&mut BinaryReader::new(&bytes));
            }
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_sick_cola_b_lengths_that_lie(
        len in prop_oneof![Just(0u32), Just(1), Just(65_536), Just(65_537), Just(u32::MAX), any::<u32>(), 0u32..64],
        body in proptest::collection::vec(any::<u8>().prop_filter("no STX", |&b| b != STX), 0..80),
        chunks in proptest::collection::vec(0usize..32, 0..8),
    ) {
        fuzz::within("sick cola b lengths", move || -> Result<(), TestCaseError> {
            let good = frame(Dialect::ColaB, b"sEA LMDscandata \x01");
            let mut wire = [2, 2, 2, 2].to_vec();
            wire.extend_from_slice(&len.to_be_bytes());
            wire.extend_from_slice(&body);
            wire.extend_from_slice(&good);
            let mut d = Decoder::new(Dialect::ColaB);
            let got = feed(&mut d, &wire, &chunks)?;
            for t in &got {
                parse_all(Dialect::ColaB, t)?;
            }
            // A length too long for what follows waits for more (the next telegrams then
            // fail its checksum and resync); one the bytes cover is checked at once.
            // (Only where the length's bytes hold no 0x02 that could start a telegram.)
            if (len == 0 || len as usize > MAX_TELEGRAM) && !len.to_be_bytes().contains(&STX) {
                prop_assert_eq!(got.last(), Some(&b"sEA LMDscandata \x01".to_vec()));
            }
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_sick_cola_a_resyncs_after_junk_and_cut_telegrams(
        parts in proptest::collection::vec((arb_junk(), any::<usize>(), arb_payload(Dialect::ColaA)), 1..5),
        cut_some in proptest::collection::vec(any::<bool>(), 5),
        chunks in proptest::collection::vec(0usize..48, 0..16),
    ) {
        fuzz::within("sick cola a resync", move || -> Result<(), TestCaseError> {
            let mut wire = Vec::new();
            for (k, (junk, cut, payload)) in parts.iter().enumerate() {
                wire.extend_from_slice(junk);
                if cut_some[k] {
                    // A telegram cut short: STX and part of its text, no ETX.
                    wire.push(STX);
                    wire.extend_from_slice(&payload[..cut % payload.len()]);
                }
                wire.extend_from_slice(&frame(Dialect::ColaA, payload));
            }
            let mut d = Decoder::new(Dialect::ColaA);
            let got = feed(&mut d, &wire, &chunks)?;
            let sent: Vec<Vec<u8>> = parts.iter().map(|(_, _, p)| p.clone()).collect();
            prop_assert_eq!(&got, &sent);
            for t in &got {
                parse_all(Dialect::ColaA, t)?;
            }
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_sick_cola_b_resyncs_after_junk(
        parts in proptest::collection::vec((arb_junk(), arb_payload(Dialect::ColaB)), 1..5),
        chunks in proptest::collection::vec(0usize..48, 0..16),
    ) {
        fuzz::within("sick cola b resync", move || -> Result<(), TestCaseError> {
            let mut wire = Vec::new();
            for (junk, payload) in &parts {
                wire.extend_from_slice(junk);
                wire.extend_from_slice(&frame(Dialect::ColaB, payload));
            }
            let mut d = Decoder::new(Dialect::ColaB);
            let got = feed(&mut d, &wire, &chunks)?;
            let sent: Vec<Vec<u8>> = parts.iter().map(|(_, p)| p.clone()).collect();
            prop_assert_eq!(got, sent);
            let junk_runs = parts.iter().filter(|(j, _)| !j.is_empty()).count();
            prop_assert_eq!(d.faults() as usize, junk_runs);
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_sick_scan_fields_that_lie(text in arb_lying_cola_a(), model_b in any::<bool>()) {
        fuzz::within("sick lying scan fields", move || -> Result<(), TestCaseError> {
            parse_all(Dialect::ColaA, &text)?;
            if model_b {
                // The same fields in CoLa B, where they decode.
                if let Ok(Reply::Scan { telegram, .. }) = Reply::decode(Dialect::ColaA, &text) {
                    let wire = Reply::Scan { event: true, telegram }.encode(Dialect::ColaB);
                    let mut d = Decoder::new(Dialect::ColaB);
                    for t in feed(&mut d, &wire, &[])? {
                        parse_all(Dialect::ColaB, &t)?;
                    }
                }
            }
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_sick_damaged_scan_telegrams_never_give_bad_scans(
        edits in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..8),
        cut in any::<usize>(), b in any::<bool>(),
        chunks in proptest::collection::vec(0usize..64, 0..8),
    ) {
        fuzz::within("sick damaged scans", move || -> Result<(), TestCaseError> {
            let (dialect, mut wire) = if b {
                (Dialect::ColaB, frame(Dialect::ColaB, &cola_b_scan()))
            } else {
                (Dialect::ColaA, frame(Dialect::ColaA, COLA_A_SCAN))
            };
            for (at, byte) in edits {
                let i = at % wire.len();
                wire[i] = byte;
            }
            wire.truncate(cut % (wire.len() + 1));
            let mut d = Decoder::new(dialect);
            for t in feed(&mut d, &wire, &chunks)? {
                parse_all(dialect, &t)?;
            }
            Ok(())
        })?;
    }
}
