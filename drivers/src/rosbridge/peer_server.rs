//! The simulated rosbridge peer's server thread (see [`super::peer`]): accepts, reads
//! operations, steps the simulator to wall time and publishes its frames.

use std::collections::HashSet;
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_json::{json, Value};
use tungstenite::{Message, WebSocket};

use super::client::lock;
use super::connection::is_timeout;
use super::messages::{self, RosScan, RosTransform};
use super::peer::{Control, PeerConfig};
use crate::driver::RobotDriver;
use crate::sim::Simulator;
use crate::types::{ActuatorCommand, SensorFrame};

/// Operations and Twists kept in the log at most (a test reads only the recent ones).
const LOG_CAPACITY: usize = 10_000;
/// Simulator steps per loop at most, so a stalled loop does not spiral.
const MAX_STEPS_PER_LOOP: usize = 20;

fn push_bounded<T>(list: &mut Vec<T>, item: T) {
    if list.len() == LOG_CAPACITY {
        list.remove(0);
    }
    list.push(item);
}

pub(super) struct Conn {
    ws: WebSocket<TcpStream>,
    subscribed: HashSet<String>,
    /// Kept open but never served again.
    frozen: bool,
}

pub(super) struct Server {
    pub listener: TcpListener,
    /// Shared with [`SimPeer::with_sim`](super::SimPeer::with_sim) (a camera peer renders from it).
    pub sim: Arc<Mutex<Simulator>>,
    pub config: PeerConfig,
    pub control: Arc<Mutex<Control>>,
    pub stop: Arc<AtomicBool>,
    pub conns: Vec<Conn>,
    pub start: Instant,
}

const TOPICS: [(&str, &str); 5] = [
    ("/scan", messages::LASER_SCAN),
    ("/odom", messages::ODOMETRY),
    ("/tf", messages::TF_MESSAGE),
    ("/head/pan", messages::FLOAT64),
    ("/tf_static", messages::TF_MESSAGE),
];

impl Server {
    pub fn run(mut self) {
        while !self.stop.load(Ordering::Relaxed) {
            self.accept();
            self.apply_faults();
            let mut i = 0;
            while i < self.conns.len() {
                if self.conns[i].frozen || self.read(i) {
                    i += 1;
                } else {
                    self.conns.swap_remove(i);
                }
            }
            self.step();
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn accept(&mut self) {
        while let Ok((stream, _)) = self.listener.accept() {
            if lock(&self.control).refuse {
                continue; // dropped: closed at once
            }
            let setup = |s: &TcpStream| -> std::io::Result<()> {
                s.set_nonblocking(false)?;
                s.set_read_timeout(Some(Duration::from_secs(2)))?;
                s.set_write_timeout(Some(Duration::from_secs(2)))
            };
            if setup(&stream).is_err() {
                continue;
            }
            let Ok(ws) = tungstenite::accept(stream) else {
                continue;
            };
            if ws
                .get_ref()
                .set_read_timeout(Some(Duration::from_millis(1)))
                .is_err()
            {
                continue;
            }
            lock(&self.control).log.connections += 1;
            self.conns.push(Conn {
                ws,
                subscribed: HashSet::new(),
                frozen: false,
            });
        }
    }

    fn apply_faults(&mut self) {
        let (drop_all, freeze_all, raw, binary) = {
            let mut c = lock(&self.control);
            let take = std::mem::take::<bool>;
            (
                take(&mut c.drop_all),
                take(&mut c.freeze_all),
                std::mem::take(&mut c.raw),
                std::mem::take(&mut c.raw_binary),
            )
        };
        if drop_all {
            self.conns.clear();
        }
        if freeze_all {
            self.conns.iter_mut().for_each(|c| c.frozen = true);
        }
        for text in raw {
            self.conns
                .retain_mut(|c| c.frozen || c.ws.send(Message::text(text.clone())).is_ok());
        }
        for bytes in binary {
            self.conns
                .retain_mut(|c| c.frozen || c.ws.send(Message::binary(bytes.clone())).is_ok());
        }
    }

    /// Reads what connection `i` sent; `false` when it is gone.
    fn read(&mut self, i: usize) -> bool {
        loop {
            let Some(conn) = self.conns.get_mut(i) else {
                return false;
            };
            match conn.ws.read() {
                Ok(Message::Text(text)) => {
                    let reply = self.handle(i, text.as_str());
                    let Some(conn) = self.conns.get_mut(i) else {
                        return false;
                    };
                    if let Some(reply) = reply {
                        if conn.ws.send(Message::text(reply.to_string())).is_err() {
                            return false;
                        }
                    }
                }
                Ok(Message::Close(_)) => return false,
                Ok(_) => {}
                Err(e) if is_timeout(&e) => return true,
                Err(_) => return false,
            }
        }
    }

    /// One operation from connection `i`; returns a `status` reply for a bad one.
    fn handle(&mut self, i: usize, text: &str) -> Option<Value> {
        let status = |msg: String, id: Option<&Value>| {
            Some(json!({"op": "status", "level": "error", "msg": msg, "id": id}))
        };
        let Ok(op) = serde_json::from_str::<Value>(text) else {
            return status(format!("Unable to load JSON: {text:.40}"), None);
        };
        {
            let mut c = lock(&self.control);
            push_bounded(&mut c.log.ops, op.clone());
        }
        let id = op.get("id");
        let topic = op.get("topic").and_then(Value::as_str).unwrap_or("");
        match op.get("op").and_then(Value::as_str) {
            Some("subscribe") => {
                let wanted = op.get("type").and_then(Value::as_str);
                match TOPICS.iter().find(|(t, _)| *t == topic) {
                    Some((_, msg_type)) if wanted.is_none_or(|w| w == *msg_type) => {
                        self.conns.get_mut(i)?.subscribed.insert(topic.into());
                        // Latched: a new subscriber gets the message at once.
                        (topic == "/tf_static").then(|| self.tf_static())
                    }
                    _ => status(format!("Cannot subscribe to {topic} ({wanted:?})"), id),
                }
            }
            Some("unsubscribe") => {
                self.conns.get_mut(i)?.subscribed.remove(topic);
                None
            }
            Some("advertise") | Some("unadvertise") => None,
            Some("publish") if topic == "/cmd_vel" => {
                match messages::decode_twist(op.get("msg").unwrap_or(&Value::Null)) {
                    Ok(v) => {
                        let _ = lock(&self.sim).send(&ActuatorCommand::Velocity(v));
                        let at_s = self.start.elapsed().as_secs_f64();
                        push_bounded(&mut lock(&self.control).log.twists, (at_s, v));
                        None
                    }
                    Err(e) => status(e.to_string(), id),
                }
            }
            Some("publish") if topic == "/head/pan_cmd" => {
                match messages::decode_float64(op.get("msg").unwrap_or(&Value::Null)) {
                    Ok(pan_rad) => {
                        let _ = lock(&self.sim).send(&ActuatorCommand::Pan { pan_rad });
                        push_bounded(&mut lock(&self.control).log.pan_targets_rad, pan_rad);
                        None
                    }
                    Err(e) => status(e.to_string(), id),
                }
            }
            Some("publish") => None,
            Some(other) => status(format!("Unknown operation {other}"), id),
            None => status("No op given".into(), id),
        }
    }

    /// Steps the simulator up to wall time and publishes its frames.
    fn step(&mut self) {
        let elapsed_s = self.start.elapsed().as_secs_f64();
        let mut frames = Vec::new();
        let true_pose = {
            let mut sim = lock(&self.sim);
            let dt_s = sim.config().dt_s;
            for _ in 0..MAX_STEPS_PER_LOOP {
                if sim.time_s() + dt_s > elapsed_s {
                    break;
                }
                sim.step();
            }
            let _ = sim.poll(&mut frames);
            sim.true_pose()
        };
        lock(&self.control).log.true_pose = true_pose;
        let ros2 = self.config.ros2_stamps;
        let epoch_s = self.config.stamp_epoch_s;
        for frame in frames {
            match frame {
                SensorFrame::Odometry(mut odom) => {
                    odom.stamp_s += epoch_s;
                    let msg = messages::encode_odometry(&odom, ("odom", "base_link"), ros2);
                    self.publish("/odom", &msg);
                    let tf = RosTransform {
                        stamp_s: odom.stamp_s,
                        parent_frame: "odom".into(),
                        child_frame: "base_link".into(),
                        pose: odom.pose,
                        upside_down: false,
                    };
                    self.publish("/tf", &messages::encode_tf(&[tf], ros2));
                }
                SensorFrame::Laser(scan) => {
                    let mut ros = RosScan {
                        stamp_s: scan.stamp_s + epoch_s,
                        frame_id: "laser".into(),
                        angle_min_rad: scan.angle_min_rad,
                        angle_increment_rad: scan.angle_increment_rad,
                        range_min_m: scan.range_min_m,
                        range_max_m: scan.range_max_m,
                        ranges_m: scan.ranges_m,
                    };
                    if self.config.laser_upside_down {
                        // Seen from the scanner's own frame, the beams run the other way.
                        let n = ros.ranges_m.len().saturating_sub(1) as f64;
                        ros.angle_min_rad = -(ros.angle_min_rad + ros.angle_increment_rad * n);
                        ros.ranges_m.reverse();
                    }
                    self.publish("/scan", &messages::encode_scan(&ros, ros2));
                }
                SensorFrame::Camera(camera) => {
                    self.publish("/head/pan", &messages::encode_float64(camera.pan_rad));
                }
                _ => {}
            }
        }
    }

    /// The `/tf_static` message: `base_link → laser` from the simulator's mount.
    fn tf_static(&self) -> Value {
        let mount = RosTransform {
            stamp_s: self.config.stamp_epoch_s,
            parent_frame: "base_link".into(),
            child_frame: "laser".into(),
            pose: lock(&self.sim).config().robot.laser.laser_in_robot,
            upside_down: self.config.laser_upside_down,
        };
        let msg = messages::encode_tf(&[mount], self.config.ros2_stamps);
        json!({"op": "publish", "topic": "/tf_static", "msg": msg})
    }

    fn publish(&mut self, topic: &str, msg: &Value) {
        if lock(&self.control).silent.contains(topic) {
            return;
        }
        let text = json!({"op": "publish", "topic": topic, "msg": msg}).to_string();
        self.conns.retain_mut(|c| {
            c.frozen
                || !c.subscribed.contains(topic)
                || c.ws.send(Message::text(text.clone())).is_ok()
        });
    }
}
