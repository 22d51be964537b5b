//! Simulated devices for tests and tools: a P2OS robot, a SICK scanner (CoLa A or B) and a
//! VISCA head, each a TCP server on 127.0.0.1 speaking its protocol as the vendor documents
//! it, all backed by ONE [`Simulator`](crate::Simulator) stepped against wall time ([`SimRobot`]), so a
//! [`HardwareRobot`](super::HardwareRobot) sees a robot that moves in real time.
//!
//! Every peer has [`Faults`] hooks: drop the connection, go silent, send garbage, corrupt
//! the next frames, split frames into single bytes.
//!
//! With feature `vision`, [`CameraPeer`] is an IP camera: an HTTP server streaming the
//! simulator's synthetic camera image as MJPEG, which OpenCV reads like a real one.

#[cfg(feature = "vision")]
mod camera;
mod p2os;
mod server;
mod sick;
mod sim_robot;
mod visca;

#[cfg(feature = "vision")]
pub use camera::CameraPeer;
pub use p2os::P2osPeer;
pub use server::{Faults, PeerServer};
pub use sick::SickPeer;
pub use sim_robot::SimRobot;
pub use visca::ViscaPeer;
