//! The head thread: VISCA position inquiries (each answer is one camera frame) and absolute
//! pan commands.

use std::sync::mpsc::Receiver;

use super::config::HeadConfig;
use super::device::{run_device, DeviceContext, End, Event, Retry, Silence};
use super::link::Link;
use super::visca::interface::{self, InterfaceReply};
use super::visca::{ip, Command, Decoder, Reply, ViscaErrorCode};
use crate::health::LinkState;

pub fn run(ctx: DeviceContext, config: HeadConfig, targets: Receiver<f64>) {
    let mut target_rad: Option<f64> = None;
    let mut head = |link: &mut Link, retry: &mut Retry| {
        // After a reconnect the head is wherever it was: send the target again.
        session(&ctx, &config, &targets, &mut target_rad, link, retry)
    };
    run_device(&ctx, &config.link, &mut head, || {});
}

fn session(
    ctx: &DeviceContext,
    config: &HeadConfig,
    targets: &Receiver<f64>,
    target_rad: &mut Option<f64>,
    link: &mut Link,
    retry: &mut Retry,
) -> End {
    let units = config.model.units();
    let clock = ctx.clock;
    let address = config.address;
    let sequence = std::cell::Cell::new(0u32);
    // One message out; over IP in a datagram with its header and the next sequence number.
    let send = |link: &mut Link, kind: ip::PayloadType, message: &[u8]| {
        let bytes = if link.is_datagram() {
            sequence.set(sequence.get().wrapping_add(1));
            ip::encode(kind, sequence.get(), message).map_err(|e| End::Fault(e.to_string()))?
        } else {
            message.to_vec()
        };
        link.write_all(&bytes)
            .map_err(|e| End::Fault(e.to_string()))
    };
    let write = |link: &mut Link, c: Command| {
        let kind = match c {
            Command::PanTiltPosInquiry { .. } => ip::PayloadType::Inquiry,
            Command::AbsolutePosition { .. } => ip::PayloadType::Command,
        };
        send(link, kind, &c.encode())
    };
    // VISCA over IP: RESET (sequence numbers from 0 again), as libvisca-ip does on open.
    let reset = |link: &mut Link| {
        sequence.set(0);
        let d = ip::encode(ip::PayloadType::ControlCommand, 0, &ip::RESET)
            .map_err(|e| End::Fault(e.to_string()))?;
        link.write_all(&d).map_err(|e| End::Fault(e.to_string()))
    };
    // Start as libvisca does: AddressSet (on a serial chain), then IF_Clear; their replies
    // are taken below for what they are and never mistaken for the position's.
    let start = (|| -> Result<(), End> {
        if link.is_datagram() {
            reset(link)?;
            send(
                link,
                ip::PayloadType::DeviceSetting,
                &interface::if_clear(address),
            )
        } else {
            send(link, ip::PayloadType::Command, &interface::address_set())?;
            send(
                link,
                ip::PayloadType::Command,
                &interface::if_clear(address),
            )
        }
    })();
    if let Err(end) = start {
        return end;
    }
    let mut decoder = Decoder::default();
    let mut pending_target = target_rad.is_some();
    let mut inquiry_sent_s: Option<f64> = None;
    let mut next_inquiry_s = 0.0;
    let started_s = clock.now_s();
    let mut answered = false;
    let mut silence = Silence {
        last_data_s: started_s,
        timeout_s: config.silent_timeout_s,
    };
    let mut faults_seen = 0;
    let mut buf = [0u8; 256];
    let result = (|| -> Result<(), End> {
        while !ctx.stopping() {
            while let Ok(t) = targets.try_recv() {
                *target_rad = Some(t);
                pending_target = true;
            }
            let now_s = clock.now_s();
            if let (true, true, Some(t)) = (answered, pending_target, *target_rad) {
                write(
                    link,
                    Command::AbsolutePosition {
                        address,
                        pan_speed: units.max_pan_speed,
                        tilt_speed: units.max_tilt_speed,
                        pan: units.pan_to_units(t),
                        tilt: 0,
                    },
                )?;
                pending_target = false;
            }
            // One inquiry at a time; an unanswered one is given up after the silence timeout.
            let outstanding = inquiry_sent_s.is_some_and(|s| now_s - s < config.silent_timeout_s);
            if !outstanding && now_s >= next_inquiry_s {
                write(link, Command::PanTiltPosInquiry { address })?;
                inquiry_sent_s = Some(now_s);
                next_inquiry_s = now_s + config.inquiry_period_s;
            }
            let n = link.read(&mut buf).map_err(|e| End::Fault(e.to_string()))?;
            if !link.is_datagram() {
                decoder.push(&buf[..n]);
            } else if n > 0 {
                match ip::decode(&buf[..n]) {
                    Ok((ip::PayloadType::ControlCommand | ip::PayloadType::ControlReply, _, m)) => {
                        match ip::Control::decode(m) {
                            ip::Control::Reset => {}
                            // The camera lost count: start the numbering again.
                            ip::Control::SequenceError => {
                                ctx.health.note(format!(
                                    "head {}: VISCA over IP: sequence number error, RESET sent",
                                    config.link
                                ));
                                reset(link)?;
                            }
                            c => ctx.health.note(format!(
                                "head {}: VISCA over IP: {} {m:02X?}",
                                config.link,
                                c.name()
                            )),
                        }
                    }
                    Ok((_, _, message)) => decoder.push(message),
                    Err(e) => ctx.health.note(format!("head {}: {e}", config.link)),
                }
            }
            while let Some(m) = decoder.next_message() {
                if let Some(r) = InterfaceReply::decode(&m) {
                    match r {
                        InterfaceReply::AddressSet { next_address } if address >= next_address => {
                            ctx.health.note(format!(
                                "head {}: AddressSet found {} camera(s); address {address} is not on the chain",
                                config.link,
                                next_address.saturating_sub(1)
                            ));
                        }
                        // A device joined or left the chain: number the cameras again.
                        InterfaceReply::NetworkChange { .. } if !link.is_datagram() => {
                            ctx.health.note(format!(
                                "head {}: VISCA network change, addresses set again",
                                config.link
                            ));
                            send(link, ip::PayloadType::Command, &interface::address_set())?;
                        }
                        _ => {}
                    }
                    continue;
                }
                match Reply::decode(&m) {
                    Ok(Reply::PanTiltPosition { pan, tilt, .. }) => {
                        let now_s = clock.now_s();
                        // The head was at this angle about halfway between asking and answer.
                        let stamp_s = inquiry_sent_s.map_or(now_s, |s| (s + now_s) / 2.0);
                        inquiry_sent_s = None;
                        silence.last_data_s = now_s;
                        if !answered {
                            answered = true;
                            retry.reset();
                        }
                        if ctx.health.state() != LinkState::Up {
                            ctx.health.set_up();
                        }
                        ctx.emit(Event::Head {
                            stamp_s,
                            pan_rad: units.pan_from_units(pan),
                            tilt_rad: units.tilt_from_units(tilt),
                        });
                    }
                    Ok(Reply::Error { code, .. }) => {
                        if code == ViscaErrorCode::CommandBufferFull {
                            pending_target = target_rad.is_some();
                        }
                        ctx.health.note(format!(
                            "head {}: VISCA error: {}",
                            config.link,
                            code.name()
                        ));
                    }
                    Ok(_) => {}
                    Err(e) => ctx.health.note(format!("head {}: {e}", config.link)),
                }
            }
            if decoder.faults() > faults_seen {
                faults_seen = decoder.faults();
                ctx.health.note(format!(
                    "head {}: stray bytes skipped ({faults_seen} so far)",
                    config.link
                ));
            }
            let now_s = clock.now_s();
            let quiet_s = silence.silent_for_s(now_s);
            if !answered && now_s - started_s > ctx.backoff.handshake_timeout_s {
                return Err(End::Fault("no answer to Pan-tiltPosInq (handshake)".into()));
            }
            if quiet_s > silence.timeout_s * Silence::RECONNECT_FACTOR {
                return Err(End::Fault(format!(
                    "no position reply for {quiet_s:.1} s, reconnecting"
                )));
            }
            if quiet_s > silence.timeout_s && ctx.health.state() == LinkState::Up {
                ctx.health.fault(
                    LinkState::Silent,
                    format!("head {}: no position reply for {quiet_s:.1} s", config.link),
                );
            }
        }
        Ok(())
    })();
    match result {
        Ok(()) => End::Stopped,
        Err(end) => end,
    }
}
