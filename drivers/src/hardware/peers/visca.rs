//! A simulated VISCA head: Pan-tiltDrive AbsolutePosition (ACK, then completion when the
//! head gets there) and Pan-tiltPosInq, on the simulator's pan axis.

use std::sync::Arc;

use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};

use super::server::{Faults, PeerServer, Session, POLL};
use super::sim_robot::SimRobot;
use crate::driver::RobotDriver;
use crate::hardware::visca::interface::{InterfaceCommand, InterfaceReply};
use crate::hardware::visca::{ip, Command, Decoder, HeadModel, Reply, ViscaErrorCode};
use crate::types::ActuatorCommand;

/// Socket the peer uses for every command (a real head has two).
const SOCKET: u8 = 1;
/// Close enough to the target to report completion.
const ARRIVED_RAD: f64 = 0.005;

#[derive(Debug)]
pub struct ViscaPeer {
    server: PeerServer,
}

impl ViscaPeer {
    pub fn spawn(robot: Arc<SimRobot>, model: HeadModel, address: u8) -> std::io::Result<Self> {
        let server = PeerServer::spawn("visca", move || ViscaSession {
            robot: robot.clone(),
            model,
            address,
            decoder: Decoder::default(),
            moving_to: None,
        })?;
        Ok(Self { server })
    }

    /// The same head over VISCA over IP: UDP on 127.0.0.1, each message in a datagram
    /// with the 8-byte header; replies carry the sequence number of the request.
    pub fn spawn_ip(robot: Arc<SimRobot>, model: HeadModel, address: u8) -> std::io::Result<Self> {
        let socket = UdpSocket::bind("127.0.0.1:0")?;
        socket.set_read_timeout(Some(POLL))?;
        let local = socket.local_addr()?;
        let make = move || ViscaSession {
            robot: robot.clone(),
            model,
            address,
            decoder: Decoder::default(),
            moving_to: None,
        };
        let server = PeerServer::spawn_with("visca-ip", local, move |faults, stop| {
            serve_udp(&socket, make, faults, stop)
        })?;
        Ok(Self { server })
    }

    pub fn address(&self) -> String {
        self.server.address()
    }

    pub fn faults(&self) -> &Faults {
        self.server.faults()
    }
}

fn serve_udp(
    socket: &UdpSocket,
    make: impl Fn() -> ViscaSession,
    faults: &Faults,
    stop: &AtomicBool,
) {
    let mut session = make();
    let mut client: Option<(SocketAddr, u32)> = None;
    let mut buf = [0u8; 1024];
    let mut out = Vec::new();
    while !stop.load(Ordering::Relaxed) {
        if faults.take_drop() {
            session = make();
        }
        if let Ok((n, from)) = socket.recv_from(&mut buf) {
            match ip::decode(&buf[..n]) {
                // RESET: acknowledged with a control reply.
                Ok((ip::PayloadType::ControlCommand, sequence, message)) => {
                    if ip::Control::decode(message) == ip::Control::Reset {
                        if let Ok(d) =
                            ip::encode(ip::PayloadType::ControlReply, sequence, &ip::RESET)
                        {
                            let _ = socket.send_to(&d, from);
                        }
                    }
                    client = Some((from, sequence));
                }
                Ok((_, sequence, message)) => {
                    client = Some((from, sequence));
                    session.on_bytes(message, &mut out);
                }
                Err(_) => {}
            }
        }
        session.tick(&mut out);
        let Some((to, sequence)) = client else {
            out.clear();
            continue;
        };
        if faults.is_silent() {
            out.clear();
            continue;
        }
        let garbage = faults.take_garbage();
        if !garbage.is_empty() {
            let _ = socket.send_to(&garbage, to);
        }
        for mut m in out.drain(..) {
            if faults.take_corrupt() {
                if let Some(last) = m.last_mut() {
                    *last ^= 0x5A;
                }
            }
            if let Ok(d) = ip::encode(ip::PayloadType::Reply, sequence, &m) {
                let _ = socket.send_to(&d, to);
            }
        }
    }
}

struct ViscaSession {
    robot: Arc<SimRobot>,
    model: HeadModel,
    address: u8,
    decoder: Decoder,
    moving_to: Option<f64>,
}

impl Session for ViscaSession {
    fn on_bytes(&mut self, bytes: &[u8], out: &mut Vec<Vec<u8>>) {
        let units = self.model.units();
        let address = self.address;
        self.decoder.push(bytes);
        while let Some(m) = self.decoder.next_message() {
            match InterfaceCommand::decode(&m) {
                // One camera on the chain: it takes the first address, and the reply names the
                // next.
                Some(InterfaceCommand::AddressSet { first }) => {
                    let next_address = first.saturating_add(1);
                    out.push(InterfaceReply::AddressSet { next_address }.encode());
                    continue;
                }
                Some(InterfaceCommand::IfClear { .. }) => {
                    out.push(Reply::Completion { address, socket: 0 }.encode());
                    continue;
                }
                None => {}
            }
            match Command::decode(&m) {
                Ok(Command::AbsolutePosition { pan, .. }) => {
                    let target = units.pan_from_units(pan);
                    // The simulated head may have a narrower range than the model.
                    let reached = self.robot.with(|s| {
                        let cam = &s.config().robot.camera;
                        let t = target.clamp(cam.pan_min_rad, cam.pan_max_rad);
                        let _ = s.send(&ActuatorCommand::Pan { pan_rad: t });
                        t
                    });
                    self.moving_to = Some(reached);
                    out.push(
                        Reply::Ack {
                            address,
                            socket: SOCKET,
                        }
                        .encode(),
                    );
                }
                Ok(Command::PanTiltPosInquiry { .. }) => {
                    let pan_rad = self.robot.with(|s| s.pan_rad());
                    out.push(
                        Reply::PanTiltPosition {
                            address,
                            pan: units.pan_to_units(pan_rad),
                            tilt: 0,
                        }
                        .encode(),
                    );
                }
                Err(_) => out.push(
                    Reply::Error {
                        address,
                        socket: 0,
                        code: ViscaErrorCode::Syntax,
                    }
                    .encode(),
                ),
            }
        }
    }

    fn tick(&mut self, out: &mut Vec<Vec<u8>>) {
        if let Some(t) = self.moving_to {
            if (self.robot.with(|s| s.pan_rad()) - t).abs() < ARRIVED_RAD {
                self.moving_to = None;
                out.push(
                    Reply::Completion {
                        address: self.address,
                        socket: SOCKET,
                    }
                    .encode(),
                );
            }
        }
    }
}
