//! VISCA codec tests: manual examples, replies, units, resync, properties.

use proptest::prelude::*;

use crate::test_support::fuzz;

use super::ip::{self, PayloadType};
use super::models::HeadModel;
use super::packet::{Command, Decoder, Reply, ViscaErrorCode, MAX_MESSAGE, TERMINATOR};

#[test]
fn commands_are_the_manual_bytes() {
    let c = Command::AbsolutePosition {
        address: 1,
        pan_speed: 0x18,
        tilt_speed: 0x14,
        pan: -2267,
        tilt: 1200,
    };
    assert_eq!(
        c.encode(),
        [
            0x81, 0x01, 0x06, 0x02, 0x18, 0x14, 0x0F, 0x07, 0x02, 0x05, 0x00, 0x04, 0x0B, 0x00,
            0xFF
        ]
    );
    assert_eq!(
        Command::PanTiltPosInquiry { address: 1 }.encode(),
        [0x81, 0x09, 0x06, 0x12, 0xFF]
    );
    assert_eq!(Command::decode(&c.encode()), Ok(c));
}

#[test]
fn replies_decode_with_names() {
    assert_eq!(
        Reply::decode(&[0x90, 0x41, 0xFF]),
        Ok(Reply::Ack {
            address: 1,
            socket: 1
        })
    );
    assert_eq!(
        Reply::decode(&[0x90, 0x51, 0xFF]),
        Ok(Reply::Completion {
            address: 1,
            socket: 1
        })
    );
    for (b, name) in [
        (0x02, "syntax error"),
        (0x03, "command buffer full"),
        (0x04, "command cancelled"),
        (0x05, "no socket (to be cancelled)"),
        (0x41, "command not executable"),
    ] {
        let Ok(Reply::Error { code, .. }) = Reply::decode(&[0x90, 0x61, b, 0xFF]) else {
            panic!()
        };
        assert_eq!(code.name(), name);
    }
    let pos = [
        0x90, 0x50, 0x00, 0x08, 0x0D, 0x0B, 0x0F, 0x0E, 0x07, 0x00, 0xFF,
    ];
    assert_eq!(
        Reply::decode(&pos),
        Ok(Reply::PanTiltPosition {
            address: 1,
            pan: 0x08DB,
            tilt: -400
        })
    );
    assert!(Reply::decode(&[0x81, 0x41, 0xFF]).is_err());
}

#[test]
fn units_follow_the_table_and_clamp() {
    let d70 = HeadModel::EviD70.units();
    assert_eq!(d70.pan_to_units((-170f64).to_radians()), 0x08DB);
    assert_eq!(d70.pan_to_units(170f64.to_radians()), 0xF725u16 as i16);
    assert_eq!(
        d70.pan_to_units(4.0),
        0xF725u16 as i16,
        "clamped to the range"
    );
    assert!((d70.pan_from_units(0x08DB) + 170f64.to_radians()).abs() < 1e-9);
    assert_eq!(d70.tilt_to_units(90f64.to_radians()), 0x04B0);
    assert_eq!(d70.tilt_to_units((-30f64).to_radians()), 0xFE70u16 as i16);
    let d30 = HeadModel::EviD30.units();
    assert_eq!(d30.pan_to_units(100f64.to_radians()), 0xFC90u16 as i16);
}

/// The EVI-D100 tilt row had ±240 units for ±25°: a reported tilt 1.5 times too large and a
/// ±25° clamp that allowed only about ±16.7°. Expected values from Fawkes,
/// `src/plugins/pantilt/sony/evid100p.cpp` (fawkesrobotics/fawkes): `MAX_TILT = 360`,
/// `MIN_TILT = -359`, `MAX_TILT_DEG = 25.f`, `MAX_PAN = 1440`, `MAX_PAN_DEG = 100.f`.
#[test]
fn evi_d100_tilt_is_360_units_for_25_degrees() {
    let d100 = HeadModel::EviD100.units();
    // ±25° is 0x0168 / 0xFE98 (±360).
    assert_eq!(d100.tilt_to_units(25f64.to_radians()), 0x0168);
    assert_eq!(d100.tilt_to_units((-25f64).to_radians()), 0xFE98u16 as i16);
    assert_eq!(
        d100.tilt_to_units(1.0),
        0x0168,
        "clamped at +25°, not 16.7°"
    );
    // A reported 360 units is 25°, not 37.5°; Fawkes' 14.4 steps a degree.
    assert!((d100.tilt_from_units(360) - 25f64.to_radians()).abs() < 1e-9);
    assert!((d100.tilt_from_units(144) - 10f64.to_radians()).abs() < 1e-9);
    // Pan: 1440 units for 100° (Sony's positive pan is to the right, ours to the left).
    assert_eq!(d100.pan_to_units((-100f64).to_radians()), 0x05A0);
    assert_eq!(d100.pan_to_units(100f64.to_radians()), 0xFA60u16 as i16);
}

#[test]
fn decoder_resyncs_and_reassembles() {
    let wire = [
        &[0x00, 0x12, 0x90][..],
        &[0x01; 20],
        &[0x90, 0x41, 0xFF, 0x90, 0x51, 0xFF],
    ]
    .concat();
    let mut d = Decoder::default();
    let mut got = Vec::new();
    for b in wire {
        d.push(&[b]);
        while let Some(m) = d.next_message() {
            got.push(m);
        }
    }
    assert_eq!(got, vec![vec![0x90, 0x41, 0xFF], vec![0x90, 0x51, 0xFF]]);
    assert!(d.faults() >= 1);
}

#[test]
fn visca_over_ip_header() {
    let m = Command::PanTiltPosInquiry { address: 1 }.encode();
    let d = ip::encode(PayloadType::Inquiry, 7, &m).unwrap();
    assert_eq!(&d[..8], &[0x01, 0x10, 0x00, 0x05, 0x00, 0x00, 0x00, 0x07]);
    assert_eq!(ip::decode(&d).unwrap(), (PayloadType::Inquiry, 7, &m[..]));
    assert!(ip::decode(&d[..10]).is_err());
}

fn arb_reply() -> impl Strategy<Value = Reply> {
    let code = prop_oneof![
        Just(0x01u8),
        Just(0x02),
        Just(0x03),
        Just(0x04),
        Just(0x05),
        Just(0x41),
        0x06u8..0x40
    ]
    .prop_map(ViscaErrorCode::from_byte);
    prop_oneof![
        (1u8..8, 0u8..16).prop_map(|(address, socket)| Reply::Ack { address, socket }),
        (1u8..8, 0u8..16).prop_map(|(address, socket)| Reply::Completion { address, socket }),
        (1u8..8, 0u8..16, code).prop_map(|(address, socket, code)| Reply::Error {
            address,
            socket,
            code
        }),
        (1u8..8, any::<i16>(), any::<i16>())
            .prop_map(|(address, pan, tilt)| Reply::PanTiltPosition { address, pan, tilt }),
    ]
}

proptest! {
    #[test]
    fn replies_round_trip(reply in arb_reply()) {
        let mut d = Decoder::default();
        d.push(&reply.encode());
        prop_assert_eq!(Reply::decode(&d.next_message().unwrap()), Ok(reply));
    }

    #[test]
    fn commands_round_trip(address in 0u8..8, vv in 1u8..0x19, ww in 1u8..0x18, pan in any::<i16>(), tilt in any::<i16>()) {
        for c in [Command::AbsolutePosition { address, pan_speed: vv, tilt_speed: ww, pan, tilt },
            Command::PanTiltPosInquiry { address }] {
            prop_assert_eq!(Command::decode(&c.encode()), Ok(c));
        }
    }

    #[test]
    fn ip_datagrams_round_trip(code in any::<u16>(), seq in any::<u32>(), m in proptest::collection::vec(any::<u8>(), 0..16)) {
        let kind = PayloadType::from_code(code);
        let d = ip::encode(kind, seq, &m).unwrap();
        prop_assert_eq!(ip::decode(&d).unwrap(), (kind, seq, &m[..]));
    }

    #[test]
    fn pan_units_round_trip_within_half_a_unit(pan_deg in -170.0f64..170.0) {
        let u = HeadModel::EviD70.units();
        let back = u.pan_from_units(u.pan_to_units(pan_deg.to_radians()));
        prop_assert!((back - pan_deg.to_radians()).abs() <= (0.5 * 170.0 / 2267.0f64).to_radians() + 1e-12);
    }
}

#[test]
fn visca_message_cut_short_no_longer_swallows_the_next() {
    // An ACK cut after its first byte, then a completion: the completion used to be read as
    // the tail of one four-byte message, `90 90 51 FF`, and lost.
    let mut d = Decoder::default();
    d.push(&[0x90, 0x90, 0x51, 0xFF]);
    assert_eq!(d.next_message(), Some(vec![0x90, 0x51, 0xFF]));
    assert_eq!((d.faults(), d.buffered()), (1, 0));
}

/// Pushes `wire` in chunks of the given sizes (the rest in one), draining after each push;
/// the messages, checking after every drain that the buffer holds less than one message.
fn feed(d: &mut Decoder, wire: &[u8], chunks: &[usize]) -> Result<Vec<Vec<u8>>, TestCaseError> {
    let mut got = Vec::new();
    for now in fuzz::pieces(wire, chunks) {
        d.push(now);
        while let Some(m) = d.next_message() {
            prop_assert!(m.len() >= 2 && m.len() <= MAX_MESSAGE, "{:02X?}", m);
            prop_assert!(m[0] & 0x80 != 0 && m.last() == Some(&TERMINATOR));
            got.push(m);
        }
        prop_assert!(d.buffered() < MAX_MESSAGE, "{} bytes held", d.buffered());
    }
    Ok(got)
}

fn parse_all(m: &[u8]) {
    let _ = Reply::decode(m);
    let _ = Command::decode(m);
}

/// Messages a head or a client sends.
fn arb_message() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        arb_reply().prop_map(Reply::encode),
        (0u8..8, 1u8..0x19, 1u8..0x18, any::<i16>(), any::<i16>()).prop_map(
            |(address, pan_speed, tilt_speed, pan, tilt)| Command::AbsolutePosition {
                address,
                pan_speed,
                tilt_speed,
                pan,
                tilt
            }
            .encode()
        ),
        (0u8..8).prop_map(|address| Command::PanTiltPosInquiry { address }.encode()),
    ]
}

/// Stray bytes: data bytes (below 0x80) and lone terminators, none a message start.
fn arb_junk() -> impl Strategy<Value = Vec<u8>> {
    proptest::collection::vec(prop_oneof![0u8..0x80, Just(TERMINATOR)], 0..10)
}

proptest! {
    #![proptest_config(fuzz::config())]

    #[test]
    fn fuzz_visca_raw_bytes_never_panic_and_stay_bounded(
        bytes in proptest::collection::vec(any::<u8>(), 0..300),
        chunks in proptest::collection::vec(0usize..32, 0..12),
    ) {
        fuzz::within("visca raw bytes", move || -> Result<(), TestCaseError> {
            let mut d = Decoder::default();
            for m in feed(&mut d, &bytes, &chunks)? {
                parse_all(&m);
            }
            parse_all(&bytes);
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_visca_resyncs_after_junk_and_cut_messages(
        parts in proptest::collection::vec((arb_junk(), proptest::option::of(any::<usize>()), arb_message()), 1..8),
        chunks in proptest::collection::vec(0usize..12, 0..24),
    ) {
        fuzz::within("visca resync", move || -> Result<(), TestCaseError> {
            let mut wire = Vec::new();
            for (junk, cut, m) in &parts {
                wire.extend_from_slice(junk);
                if let Some(cut) = cut {
                    // A message cut short: its start, not its terminator.
                    wire.extend_from_slice(&m[..1 + cut % (m.len() - 1)]);
                }
                wire.extend_from_slice(m);
            }
            let mut d = Decoder::default();
            let got = feed(&mut d, &wire, &chunks)?;
            let sent: Vec<Vec<u8>> = parts.iter().map(|(_, _, m)| m.clone()).collect();
            prop_assert_eq!(&got, &sent);
            for m in &got {
                parse_all(m);
            }
            // Junk and a cut message before the same message are one run, one fault.
            let runs = parts.iter().filter(|(j, c, _)| !j.is_empty() || c.is_some()).count();
            prop_assert_eq!(d.faults() as usize, runs);
            Ok(())
        })?;
    }

    #[test]
    fn fuzz_visca_ip_headers_that_lie(
        code in any::<u16>(), seq in any::<u32>(), m in arb_message(),
        len in prop_oneof![Just(None), any::<u16>().prop_map(Some)],
        cut in any::<usize>(),
    ) {
        fuzz::within("visca ip headers", move || -> Result<(), TestCaseError> {
            let mut datagram = ip::encode(PayloadType::from_code(code), seq, &m).unwrap();
            if let Some(len) = len {
                datagram[2..4].copy_from_slice(&len.to_be_bytes());
            }
            datagram.truncate(cut % (datagram.len() + 1));
            match ip::decode(&datagram) {
                Ok((_, s, body)) => {
                    prop_assert_eq!(s, seq);
                    prop_assert_eq!(body.len(), usize::from(u16::from_be_bytes([datagram[2], datagram[3]])));
                    parse_all(body);
                }
                Err(e) => {
                    let text = e.to_string();
                    prop_assert!(text.contains("length field") || text.contains("shorter than the header"), "{}", text);
                }
            }
            Ok(())
        })?;
    }
}
