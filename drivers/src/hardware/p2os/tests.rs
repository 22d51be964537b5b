//! P2OS codec tests: vendor examples byte for byte, resync, wrap-around, property tests.

use proptest::prelude::*;

use super::commands::{Arg, ClientPacket, Command};
use super::models::BaseModel;
use super::odometry::{wrap_delta15, OdometryTracker};
use super::packet::{checksum, frame, Decoder};
use super::sip::{MotorSip, SyncReply};
use super::P2osError;
use crate::test_support::fuzz;

#[test]
fn sync0_and_pulse_are_the_manual_packet() {
    assert_eq!(
        Command::Sync0.encode(),
        [0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00]
    );
    assert_eq!(
        Command::Pulse.encode(),
        [0xFA, 0xFB, 0x03, 0x00, 0x00, 0x00]
    );
    assert_eq!(
        Command::Sync1.encode(),
        [0xFA, 0xFB, 0x03, 0x01, 0x00, 0x01]
    );
    assert_eq!(
        Command::Sync2.encode(),
        [0xFA, 0xFB, 0x03, 0x02, 0x00, 0x02]
    );
    assert_eq!(Command::Open.encode(), [0xFA, 0xFB, 0x03, 0x01, 0x00, 0x01]);
}

#[test]
fn enable_checksum_follows_the_documented_algorithm() {
    // Payload 04 3B 01 00: pairs 0x043B + 0x0100 = 0x053B, sent high byte first. (The brief's
    // "3F 04" is not what the documented sum gives.)
    assert_eq!(
        Command::Enable(true).encode(),
        [0xFA, 0xFB, 0x06, 0x04, 0x3B, 0x01, 0x00, 0x05, 0x3B]
    );
    assert_eq!(checksum(&[0x04, 0x3B, 0x01, 0x00]), 0x053B);
    // Odd length: the trailing byte is XOR-ed into the low byte.
    assert_eq!(checksum(&[0x12, 0x34, 0x0F]), 0x123B);
}

#[test]
fn velocity_arguments_carry_the_sign_in_the_type() {
    // 300 mm/s: 0x3B then 0x012C little-endian; 0x0B3B + 0x2C01 = 0x373C.
    assert_eq!(
        Command::Vel { mm_s: 300 }.encode(),
        [0xFA, 0xFB, 0x06, 0x0B, 0x3B, 0x2C, 0x01, 0x37, 0x3C]
    );
    // -20 deg/s: 0x1B then magnitude 20 little-endian; 0x151B + 0x1400 = 0x291B.
    assert_eq!(
        Command::Rvel { deg_s: -20 }.encode(),
        [0xFA, 0xFB, 0x06, 0x15, 0x1B, 0x14, 0x00, 0x29, 0x1B]
    );
    let back = ClientPacket::decode(&[0x15, 0x1B, 0x14, 0x00]).unwrap();
    assert_eq!(back.arg, Arg::Int(-20));
}

#[test]
fn decoder_reassembles_bytes_fed_one_at_a_time() {
    let wire = [Command::Sync0.encode(), Command::Enable(true).encode()].concat();
    let mut d = Decoder::default();
    let mut got = Vec::new();
    for b in wire {
        d.push(&[b]);
        while let Some(p) = d.next_packet() {
            got.push(p);
        }
    }
    assert_eq!(got, vec![vec![0x00], vec![0x04, 0x3B, 0x01, 0x00]]);
    assert_eq!(d.faults(), 0);
}

#[test]
fn decoder_skips_corrupt_packets_and_garbage_and_counts_them() {
    let mut bad = Command::Enable(true).encode();
    bad[7] ^= 0xFF; // checksum
    let wire = [
        vec![0x13, 0x37, 0xFA],
        bad,
        vec![0xFA, 0xFB, 0xFF],
        Command::Sync1.encode(),
    ]
    .concat();
    let mut d = Decoder::default();
    d.push(&wire);
    assert_eq!(d.next_packet(), Some(vec![0x01]));
    assert_eq!(d.next_packet(), None);
    assert!(d.faults() >= 2, "faults {}", d.faults());
}

#[test]
fn motor_sip_round_trips_and_sync_reply_names_the_robot() {
    let sip = MotorSip {
        moving: true,
        x_raw: 0x7FF0,
        y_raw: 12,
        theta_raw: -1024,
        left_vel_raw: 200,
        right_vel_raw: 250,
        battery_dv: 125,
        stall_bumpers: 0x0100,
        control_raw: 5,
        flags: 1,
        compass: 0,
        sonar: vec![(0, 500), (7, 1200)],
        extras: Default::default(),
    };
    let back = MotorSip::parse(&sip.payload().unwrap()).unwrap().unwrap();
    assert_eq!(back, sip);
    assert!(back.stalled() && back.motors_enabled());
    let reply = SyncReply::parse(b"\x02Pioneer\0Pioneer\0p3dx-sh\0").unwrap();
    assert_eq!(reply.subtype, "p3dx-sh");
    assert_eq!(
        BaseModel::from_subtype(&reply.subtype),
        Some(BaseModel::P3dxSh)
    );
    assert!(MotorSip::parse(&[0x32, 1, 2]).is_err());
    assert_eq!(MotorSip::parse(&[0x20, 1, 2]), Ok(None));
}

#[test]
fn model_table_rows_are_in_variant_order() {
    for m in BaseModel::all() {
        assert_eq!(BaseModel::from_subtype(m.subtype()), Some(m));
        assert!((m.factors().angle_rad_per_unit - std::f64::consts::TAU / 4096.0).abs() < 1e-6);
    }
}

#[test]
fn odometry_unwraps_the_15_bit_counters() {
    assert_eq!(wrap_delta15(2, 0x7FFE), 4);
    assert_eq!(wrap_delta15(0x7FFE, 2), -4);
    let mut t = OdometryTracker::new(BaseModel::P3dxSh.factors());
    let mut sip = MotorSip {
        x_raw: 0x7F00,
        ..MotorSip::default()
    };
    // 0x7F00 is -256 mm around the origin.
    assert!((t.update(&sip, 0.0).pose.x + 0.256).abs() < 1e-9);
    for step in 1..=10u16 {
        sip.x_raw = (0x7F00u16 + step * 100) & 0x7FFF;
        t.update(&sip, f64::from(step));
    }
    let odom = t.update(&sip, 11.0);
    assert!((odom.pose.x - 0.744).abs() < 1e-9, "{odom:?}");
    // A reconnect whose counters restart at 0 continues from the last pose.
    t.reconnect();
    let again = t.update(&MotorSip::default(), 12.0);
    assert!((again.pose.x - 0.744).abs() < 1e-9, "{again:?}");
}

#[test]
fn odometry_velocities_use_the_model_factors() {
    let mut t = OdometryTracker::new(BaseModel::P3dxSh.factors());
    let sip = MotorSip {
        left_vel_raw: 100,
        right_vel_raw: 300,
        ..MotorSip::default()
    };
    let o = t.update(&sip, 0.0);
    assert!((o.linear_m_s - 0.2).abs() < 1e-12);
    assert!((o.angular_rad_s - 100.0 * 0.0056).abs() < 1e-12);
}

fn arb_arg() -> impl Strategy<Value = Arg> {
    prop_oneof![
        Just(Arg::None),
        (-65535i32..=65535).prop_map(Arg::Int),
        proptest::collection::vec(any::<u8>(), 0..200).prop_map(Arg::Str),
    ]
}

proptest! {
    #[test]
    fn client_packets_round_trip(code in any::<u8>(), arg in arb_arg()) {
        let packet = ClientPacket { code, arg };
        let wire = packet.encode().unwrap();
        let mut d = Decoder::default();
        d.push(&wire);
        let payload = d.next_packet().unwrap();
        prop_assert_eq!(ClientPacket::decode(&payload).unwrap(), packet);
    }

    #[test]
    fn motor_sips_round_trip(
        x in 0u16..0x8000, y in 0u16..0x8000, th in any::<i16>(), l in any::<i16>(),
        r in any::<i16>(), flags in any::<u16>(), sonar in proptest::collection::vec(any::<(u8, u16)>(), 0..20),
    ) {
        let sip = MotorSip { moving: l != 0, x_raw: x, y_raw: y, theta_raw: th, left_vel_raw: l,
            right_vel_raw: r, flags, sonar, ..MotorSip::default() };
        let mut d = Decoder::default();
        d.push(&frame(&sip.payload().unwrap()).unwrap());
        prop_assert_eq!(MotorSip::parse(&d.next_packet().unwrap()).unwrap(), Some(sip));
    }

    #[test]
    fn sync_replies_round_trip(name in "[a-zA-Z0-9-]{0,20}", sub in "[a-z0-9-]{0,20}") {
        let reply = SyncReply { name: name.clone(), kind: "Pioneer".into(), subtype: sub };
        prop_assert_eq!(SyncReply::parse(&reply.payload()), Some(reply));
    }
}

/// Most a drained decoder holds: one header, count byte and the longest count's bytes
/// (a packet still arriving). Anything longer is junk and is skipped.
const MAX_BUFFERED: usize = 3 + super::packet::MAX_COUNT;

/// Pushes `wire` in chunks of the given sizes (the rest in one), draining after each push;
/// the payloads, checking the buffer bound after every drain.
fn feed(d: &mut Decoder, wire: &[u8], chunks: &[usize]) -> Result<Vec<Vec<u8>>, TestCaseError> {
    let mut got = Vec::new();
    for now in fuzz::pieces(wire, chunks) {
        d.push(now);
        while let Some(p) = d.next_packet() {
            got.push(p);
        }
        prop_assert!(d.buffered() <= MAX_BUFFERED, "{} bytes held", d.buffered());
    }
    Ok(got)
}

/// Every payload parser on one payload; errors must name what was wrong.
fn parse_all(p: &[u8]) -> Result<(), TestCaseError> {
    for e in [MotorSip::parse(p).err(), ClientPacket::decode(p).err()]
        .into_iter()
        .flatten()
    {
        let text = e.to_string();
        prop_assert!(
            text.starts_with("P2OS packet: ") && text.len() > 13,
            "{}",
            text
        );
        if let P2osError::Truncated { len, .. } = e {
            prop_assert_eq!(len, p.len());
        }
    }
    let _ = SyncReply::parse(p);
    Ok(())
}

/// Payloads a robot or client really sends: motor SIPs, commands, SYNC2 replies, any bytes.
fn arb_payload() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        (
            any::<(u16, u16, i16)>(),
            proptest::collection::vec(any::<(u8, u16)>(), 0..6)
        )
            .prop_map(|((x, y, th), sonar)| MotorSip {
                x_raw: x & 0x7FFF,
                y_raw: y & 0x7FFF,
                theta_raw: th,
                sonar,
                ..MotorSip::default()
            }
            .payload()
            .unwrap_or_default()),
        (any::<u8>(), arb_arg()).prop_filter_map("fits", |(code, arg)| ClientPacket { code, arg }
            .payload()
            .ok()),
        "[a-z]{0,8}".prop_map(|n| SyncReply {
            name: n.clone(),
            kind: "Pioneer".into(),
            subtype: n
        }
        .payload()),
        proptest::collection::vec(any::<u8>(), 1..40),
    ]
    .prop_filter("framable", |p| {
        !p.is_empty() && p.len() <= super::packet::MAX_PAYLOAD
    })
}

/// Stray bytes without a header byte (0xFA), so they can never start a packet.
fn arb_junk() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(any::<u8>().prop_filter("no 0xFA", |&b| b != 0xFA), 0..12)
}

/// How a packet on the wire is damaged.
#[derive(Debug, Clone)]
enum Damage {
    Checksum(u16),
    /// The count byte replaced (a length that lies).
    Count(u8),
    Truncate(usize),
    Byte(usize, u8),
}

fn arb_damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (1u16..).prop_map(Damage::Checksum),
        any::<u8>().prop_map(Damage::Count),
        any::<usize>().prop_map(Damage::Truncate),
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Damage::Byte(i, b)),
    ]
}

fn damage(mut wire: Vec<u8>, d: &Damage) -> Vec<u8> {
    let n = wire.len();
    match *d {
        Damage::Checksum(x) => {
            let sum = u16::from_be_bytes([wire[n - 2], wire[n - 1]]) ^ x;
            wire[n - 2..].copy_from_slice(&sum.to_be_bytes());
        }
        Damage::Count(c) => wire[2] = c,
        Damage::Truncate(k) => wire.truncate(k % n),
        Damage::Byte(i, b) => wire[i % n] = b,
    }
    wire
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_p2os_raw_bytes_never_panic_and_stay_bounded(
        bytes in proptest::collection::vec(any::<u8>(), 0..600),
        chunks in proptest::collection::vec(0usize..64, 0..12),
    ) {
        fuzz::within("p2os raw bytes", move || -> Result<(), TestCaseError> {
            let mut d = Decoder::default();
            for p in feed(&mut d, &bytes, &chunks)? {
                prop_assert!(!p.is_empty() && p.len() <= super::packet::MAX_PAYLOAD);
                parse_all(&p)?;
            }
            parse_all(&bytes)
        })?;
    }

    #[test]
    fn fuzz_p2os_frames_resync_after_junk(
        packets in proptest::collection::vec((arb_junk(), arb_payload()), 1..8),
        tail in arb_junk(),
        chunks in proptest::collection::vec(0usize..40, 0..16),
    ) {
        fuzz::within("p2os resync", move || -> Result<(), TestCaseError> {
            let mut wire = Vec::new();
            for (junk, payload) in &packets {
                wire.extend_from_slice(junk);
                wire.extend_from_slice(&frame(payload).unwrap());
            }
            wire.extend_from_slice(&tail);
            let mut d = Decoder::default();
            let got = feed(&mut d, &wire, &chunks)?;
            let sent: Vec<Vec<u8>> = packets.iter().map(|(_, p)| p.clone()).collect();
            prop_assert_eq!(got, sent);
            let junk_runs = packets.iter().filter(|(j, _)| !j.is_empty()).count()
                + usize::from(!tail.is_empty());
            // Each run of junk is one fault, however it was split.
            prop_assert_eq!(d.faults() as usize, junk_runs);
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_p2os_damaged_packets_are_dropped_and_the_rest_decoded(
        packets in proptest::collection::vec((arb_payload(), proptest::option::of(arb_damage())), 1..6),
        chunks in proptest::collection::vec(0usize..40, 0..16),
    ) {
        fuzz::within("p2os damaged packets", move || -> Result<(), TestCaseError> {
            let mut wire = Vec::new();
            for (payload, dmg) in &packets {
                let framed = frame(payload).unwrap();
                wire.extend(match dmg {
                    Some(d) => damage(framed, d),
                    None => framed,
                });
            }
            let mut d = Decoder::default();
            let got = feed(&mut d, &wire, &chunks)?;
            // Whatever comes out passed the count and checksum checks, and parses or fails
            // with a named error.
            for p in &got {
                parse_all(p)?;
            }
            // A wrong checksum drops that packet alone. (A count that lies or a cut packet
            // may, by chance, frame bytes whose sum matches: zeros sum to zero. Those are
            // only held to the bounds above.)
            if packets.iter().all(|(_, d)| matches!(d, None | Some(Damage::Checksum(_)))) {
                let intact: Vec<Vec<u8>> =
                    packets.iter().filter(|(_, d)| d.is_none()).map(|(p, _)| p.clone()).collect();
                prop_assert_eq!(got, intact);
            }
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_p2os_motor_sip_lying_sonar_count(
        sonar in proptest::collection::vec(any::<(u8, u16)>(), 0..8),
        count in any::<u8>(),
        cut in any::<usize>(),
    ) {
        fuzz::within("p2os motor SIP sonar count", move || -> Result<(), TestCaseError> {
            let mut p = MotorSip { sonar: sonar.clone(), ..MotorSip::default() }.payload().unwrap();
            p[19] = count;
            p.truncate(1 + cut % p.len());
            match MotorSip::parse(&p) {
                Ok(Some(sip)) => {
                    // Never more readings than the bytes hold.
                    prop_assert_eq!(sip.sonar.len(), usize::from(count));
                    prop_assert!(20 + 3 * sip.sonar.len() <= p.len());
                }
                Ok(None) => prop_assert!(false, "a motor SIP read as another type"),
                Err(e) => prop_assert_eq!(e, P2osError::Truncated { what: "motor SIP", len: p.len() }),
            }
            Ok(())
        })?;
    }
}
