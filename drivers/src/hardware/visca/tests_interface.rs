//! Interface messages and VISCA over IP control, against libvisca and libvisca-ip:
//! libvisca `visca/libvisca.c` (`VISCA_set_address`: broadcast header 0x88, bytes 30 01; the
//! reply "88 30 0x FF, x being the camera id+1"; `VISCA_clear`: 01 00 01 to the camera),
//! norihiro/libvisca-ip `visca/libvisca_udp.c` (`visca_udp_control_reset`: type 0x0200,
//! payload 01, sequence 0; control command errors `0F 01` "sequence number" and `0F 02`
//! "message type"; IF_Clear sent as a device setting, type 0x0120). The byte strings are
//! written out from those sources, not made by our encoder.

use super::interface::{address_set, if_clear, InterfaceCommand, InterfaceReply};
use super::ip::{self, Control, PayloadType};
use super::packet::Decoder;

#[test]
fn address_set_and_if_clear_are_libviscas_bytes() {
    assert_eq!(address_set(), [0x88, 0x30, 0x01, 0xFF]);
    assert_eq!(if_clear(1), [0x81, 0x01, 0x00, 0x01, 0xFF]);
    assert_eq!(
        InterfaceCommand::decode(&[0x88, 0x30, 0x01, 0xFF]),
        Some(InterfaceCommand::AddressSet { first: 1 })
    );
}

#[test]
fn address_network_change_and_clear_replies_are_read_not_taken_for_errors() {
    // One camera on the chain: "88 30 02 FF" (its id 1, plus one).
    assert_eq!(
        InterfaceReply::decode(&[0x88, 0x30, 0x02, 0xFF]),
        Some(InterfaceReply::AddressSet { next_address: 2 })
    );
    assert_eq!(
        InterfaceReply::decode(&[0x88, 0x01, 0x00, 0x01, 0xFF]),
        Some(InterfaceReply::IfClearBroadcast)
    );
    // Network Change from camera 1: "90 38 FF" (message type 0x38: Jesse Burt's Parallax Spin
    // driver protocol.camera.visca.spin, `NET_CHANGE = $38`; docs/hardware.md, "Unconfirmed").
    assert_eq!(
        InterfaceReply::decode(&[0x90, 0x38, 0xFF]),
        Some(InterfaceReply::NetworkChange { address: 1 })
    );
    // A position reply or an ACK is not an interface message.
    assert_eq!(InterfaceReply::decode(&[0x90, 0x41, 0xFF]), None);
    // The framer passes the broadcast header through to them.
    let mut d = Decoder::default();
    d.push(&[0x88, 0x30, 0x02, 0xFF, 0x90, 0x38, 0xFF]);
    assert_eq!(d.next_message().unwrap(), [0x88, 0x30, 0x02, 0xFF]);
    assert_eq!(d.next_message().unwrap(), [0x90, 0x38, 0xFF]);
}

#[test]
fn visca_over_ip_reset_and_its_two_error_messages() {
    // RESET as libvisca-ip sends it: 02 00 | 00 01 | 00 00 00 00 | 01.
    let reset = ip::encode(PayloadType::ControlCommand, 0, &ip::RESET).unwrap();
    assert_eq!(reset, [0x02, 0x00, 0x00, 0x01, 0, 0, 0, 0, 0x01]);
    // Its acknowledgement, a control reply (0x0201).
    let ack = [0x02, 0x01, 0x00, 0x01, 0, 0, 0, 0, 0x01];
    let (kind, _, payload) = ip::decode(&ack).unwrap();
    assert_eq!(
        (kind, Control::decode(payload)),
        (PayloadType::ControlReply, Control::Reset)
    );
    // The camera's two error messages.
    let seq = [0x02, 0x00, 0x00, 0x02, 0, 0, 0, 9, 0x0F, 0x01];
    let (kind, _, payload) = ip::decode(&seq).unwrap();
    assert_eq!(kind, PayloadType::ControlCommand);
    assert_eq!(Control::decode(payload), Control::SequenceError);
    assert_eq!(Control::decode(&[0x0F, 0x02]), Control::MessageError);
    assert_eq!(Control::MessageError.name(), "message type error");
    // IF_Clear over IP is a device setting.
    assert_eq!(PayloadType::from_code(0x0120), PayloadType::DeviceSetting);
    assert_eq!(PayloadType::DeviceSetting.code(), 0x0120);
}
