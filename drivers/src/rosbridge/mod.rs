//! ROS robots through a rosbridge v2 server (rosbridge_suite's WebSocket JSON protocol), as
//! a [`RobotDriver`](crate::RobotDriver): [`RosbridgeRobot`], set up by [`RosbridgeConfig`].
//!
//! - `protocol`: the v2 operations on the wire (subscribe, advertise, publish, status).
//! - `fields`, `messages`: LaserScan, Odometry, TFMessage in and Twist out, as rosbridge JSON.
//! - `client`: the thread that owns the WebSocket (`connection`), decodes what comes in
//!   (`inbound`), reconnects with backoff and runs the `cmd_vel` watchdog (`watchdog`);
//!   `link_report` is what it tells `health()`.
//! - `clock`, `tf_odom`, `laser_mount`: ROS stamps onto the driver clock, odometry from TF,
//!   the scanner's mount from static TF; the pose at a scan's stamp comes from
//!   [`StampedHistory`](crate::stamped_history::StampedHistory).
//! - `peer` (and `peer_server`; tests and feature `test-support`): a simulated rosbridge
//!   server over the built-in simulator.
//!
//! Why our own client rather than roslibrust, and the ROS side's setup: `docs/rosbridge.md`.

mod client;
mod clock;
mod config;
mod connection;
mod fields;
mod fragments;
mod inbound;
mod laser_mount;
mod link_report;
mod messages;
// Only tests use the peer (this crate's, and the server's through `test-support`).
#[cfg(any(test, feature = "test-support"))]
pub mod peer;
#[cfg(any(test, feature = "test-support"))]
mod peer_server;
mod protocol;
mod robot;
mod tf_odom;
mod watchdog;

pub use config::{BackoffConfig, ConfigError, OdomSource, RosbridgeConfig};
pub use fields::DecodeError;
pub use messages::{
    decode_float64, decode_odometry, decode_scan, decode_tf, decode_twist, encode_odometry,
    encode_scan, encode_tf, encode_twist, RosScan, RosTransform,
};
#[cfg(any(test, feature = "test-support"))]
pub use peer::{PeerConfig, PeerLog, SimPeer};
pub use protocol::{parse_incoming, Incoming, Outgoing, ProtocolError};
pub use robot::{RosbridgeError, RosbridgeRobot};
