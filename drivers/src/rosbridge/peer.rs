//! A simulated rosbridge v2 server for tests: a WebSocket server on `127.0.0.1:0` backed by
//! a [`Simulator`] stepped against wall time. It publishes `/scan` (`sensor_msgs/LaserScan`),
//! `/odom` (`nav_msgs/Odometry`), `/tf` (`tf2_msgs/TFMessage`, `odom → base_link`) and the
//! head's pan angle on `/head/pan` (`std_msgs/Float64`) to subscribers, answers a
//! subscription to `/tf_static` with `base_link → laser` (latched, as in ROS), applies
//! `geometry_msgs/Twist` published on `/cmd_vel` and pan targets on `/head/pan_cmd`, and answers bad
//! operations with `status` errors, as rosbridge does. Fault hooks: drop every connection,
//! freeze them (a half-open link: open, but nothing read, sent or answered), refuse new ones,
//! silence a topic, send raw text.

use std::collections::HashSet;
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Instant;

use serde_json::Value;

use super::client::lock;
use super::peer_server::Server;
use crate::sim::Simulator;
use crate::types::{Pose2, VelocityCommand};

/// How the peer looks to a client.
#[derive(Debug, Clone, PartialEq)]
pub struct PeerConfig {
    /// `sec`/`nanosec` stamps (ROS 2) instead of `secs`/`nsecs` (ROS 1).
    pub ros2_stamps: bool,
    /// The robot's clock at simulator time 0 (its stamps are this plus simulator time).
    pub stamp_epoch_s: f64,
    /// The scanner is mounted upside down: scans go out mirrored, and `/tf_static` says so.
    pub laser_upside_down: bool,
}

impl Default for PeerConfig {
    fn default() -> Self {
        Self {
            ros2_stamps: false,
            stamp_epoch_s: 1_700_000_000.0,
            laser_upside_down: false,
        }
    }
}

/// What the peer saw.
#[derive(Debug, Clone, Default)]
pub struct PeerLog {
    /// Every operation received, as JSON, oldest first.
    pub ops: Vec<Value>,
    /// Every Twist on `/cmd_vel`, with the wall time since the peer started.
    pub twists: Vec<(f64, VelocityCommand)>,
    /// Every pan target on `/head/pan_cmd`, in radians.
    pub pan_targets_rad: Vec<f64>,
    /// Connections accepted (refused ones not counted).
    pub connections: u64,
    /// The simulated robot's true pose.
    pub true_pose: Pose2,
}

/// What the test asks of the server thread, and what it saw.
#[derive(Debug, Default)]
pub(super) struct Control {
    pub log: PeerLog,
    pub silent: HashSet<String>,
    pub raw: Vec<String>,
    /// Binary frames to send (a server in BSON or CBOR mode).
    pub raw_binary: Vec<Vec<u8>>,
    pub drop_all: bool,
    pub freeze_all: bool,
    pub refuse: bool,
}

/// The running peer; dropping it ends its thread.
#[derive(Debug)]
pub struct SimPeer {
    addr: SocketAddr,
    sim: Arc<Mutex<Simulator>>,
    control: Arc<Mutex<Control>>,
    stop: Arc<AtomicBool>,
    handle: Option<JoinHandle<()>>,
}

impl SimPeer {
    pub fn start(sim: Simulator, config: PeerConfig) -> std::io::Result<Self> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        listener.set_nonblocking(true)?;
        let addr = listener.local_addr()?;
        let control = Arc::new(Mutex::new(Control::default()));
        let stop = Arc::new(AtomicBool::new(false));
        let sim = Arc::new(Mutex::new(sim));
        let server = Server {
            listener,
            sim: sim.clone(),
            config,
            control: control.clone(),
            stop: stop.clone(),
            conns: Vec::new(),
            start: Instant::now(),
        };
        let handle = std::thread::Builder::new()
            .name("rosbridge-peer".into())
            .spawn(move || server.run())?;
        Ok(Self {
            addr,
            sim,
            control,
            stop,
            handle: Some(handle),
        })
    }

    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Runs `f` on the peer's simulator (its lock held; the peer waits meanwhile): for a
    /// camera peer rendering its image, or a test reading the true state.
    pub fn with_sim<R>(&self, f: impl FnOnce(&mut Simulator) -> R) -> R {
        f(&mut lock(&self.sim))
    }

    pub fn log(&self) -> PeerLog {
        lock(&self.control).log.clone()
    }

    /// Closes every connection now (the TCP link drops without a WebSocket close).
    pub fn drop_connections(&self) {
        lock(&self.control).drop_all = true;
    }

    /// Stops serving every open connection, without closing it: no reads (so no pongs), no
    /// messages, as when a Wi-Fi link dies. New connections are served as usual.
    pub fn freeze_connections(&self) {
        lock(&self.control).freeze_all = true;
    }

    /// While set, new connections are closed as soon as accepted.
    pub fn set_refusing(&self, refuse: bool) {
        lock(&self.control).refuse = refuse;
    }

    /// While set, nothing is published on `topic`.
    pub fn set_silent(&self, topic: &str, silent: bool) {
        let mut c = lock(&self.control);
        if silent {
            c.silent.insert(topic.into());
        } else {
            c.silent.remove(topic);
        }
    }

    /// Sends `text` as one text frame to every connection (malformed JSON, for instance).
    pub fn send_raw(&self, text: &str) {
        lock(&self.control).raw.push(text.into());
    }

    /// Sends `bytes` as one binary frame to every connection, as a server in BSON mode
    /// (`bson_only_mode`) would.
    pub fn send_binary(&self, bytes: &[u8]) {
        lock(&self.control).raw_binary.push(bytes.to_vec());
    }
}

impl Drop for SimPeer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}
