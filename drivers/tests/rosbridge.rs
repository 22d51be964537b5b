//! `RosbridgeRobot` against the simulated rosbridge peer over a real WebSocket on loopback.
//! Timeouts are generous (CI is two slow cores); nothing asserts on wall-clock speed.

// A panic in a helper is a failed test too.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::{Duration, Instant};

use drivers::rosbridge::{BackoffConfig, OdomSource, PeerConfig, SimPeer};
use drivers::{
    ActuatorCommand, LinkState, Pose2, RobotDriver, RosbridgeConfig, RosbridgeRobot, SensorFrame,
    SimConfig, Simulator, VelocityCommand, World,
};

/// How long a wait may take before it fails: only a hang (or the behaviour broken) runs out,
/// however loaded the machine.
const TIMEOUT_S: f64 = 60.0;

fn peer(config: PeerConfig) -> SimPeer {
    peer_with(config, SimConfig::default(), 3.0)
}

/// In a 6 m x 6 m room, at (3, `start_y`) facing +x.
fn peer_with(config: PeerConfig, sim_config: SimConfig, start_y: f64) -> SimPeer {
    let text = r#"{"name": "room", "walls": [[[0, 0], [6, 0], [6, 6], [0, 6], [0, 0]]],
        "objects": [], "start": {"x": 3, "y": 3, "theta": 0}}"#;
    let start = Pose2::new(3.0, start_y, 0.0);
    let world = World::from_json_str(text, Path::new("."), "room.json", Some(start)).unwrap();
    let sim = Simulator::new(world, sim_config).unwrap();
    SimPeer::start(sim, config).unwrap()
}

fn config(url: String) -> RosbridgeConfig {
    RosbridgeConfig {
        url,
        laser_in_robot: Pose2::new(0.1, 0.0, 0.0),
        command_timeout_s: 0.3,
        silence_timeout_s: 1.0,
        backoff: BackoffConfig {
            initial_s: 0.05,
            max_s: 0.2,
            factor: 2.0,
        },
        ..RosbridgeConfig::default()
    }
}

fn wait_until(what: &str, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(
            start.elapsed().as_secs_f64() < TIMEOUT_S,
            "timed out waiting for {what}"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Polls until a laser and an odometry frame came; returns everything polled.
fn frames_arrive(robot: &mut RosbridgeRobot) -> Vec<SensorFrame> {
    let mut all = Vec::new();
    wait_until("a scan and odometry", || {
        robot.poll(&mut all).unwrap();
        let scan = all.iter().any(|f| matches!(f, SensorFrame::Laser(_)));
        let odom = all.iter().any(|f| matches!(f, SensorFrame::Odometry(_)));
        scan && odom
    });
    all
}

fn ops_count(peer: &SimPeer, op: &str, topic: &str) -> usize {
    let log = peer.log();
    log.ops
        .iter()
        .filter(|o| o["op"] == op && o["topic"] == topic)
        .count()
}

fn check_frames(frames: &[SensorFrame]) {
    for f in frames {
        assert!(f.stamp_s().is_finite() && f.stamp_s() >= 0.0, "{f:?}");
        if let SensorFrame::Laser(scan) = f {
            assert_eq!(scan.ranges_m.len(), 361);
            assert!(scan.pose_in_odom.is_finite());
            assert!(scan.angle_increment_rad > 0.0);
        }
    }
}

#[test]
fn subscribes_and_frames_arrive() {
    let peer = peer(PeerConfig::default());
    let mut robot = RosbridgeRobot::connect(config(peer.url())).unwrap();
    assert!(robot.wait_for_laser(TIMEOUT_S));
    let frames = frames_arrive(&mut robot);
    check_frames(&frames);
    let log = peer.log();
    let sub = log
        .ops
        .iter()
        .find(|o| o["op"] == "subscribe" && o["topic"] == "/scan")
        .unwrap();
    assert_eq!(sub["type"], "sensor_msgs/LaserScan");
    assert_eq!(sub["queue_length"], 1);
    assert_eq!(ops_count(&peer, "subscribe", "/odom"), 1);
    assert_eq!(ops_count(&peer, "advertise", "/cmd_vel"), 1);
    let scan = frames
        .iter()
        .find_map(|f| match f {
            SensorFrame::Laser(s) => Some(s),
            _ => None,
        })
        .unwrap();
    assert!(scan.pose_in_odom.distance_to(&Pose2::new(3.0, 3.0, 0.0)) < 0.01);
    assert_eq!(scan.laser_in_robot, Pose2::new(0.1, 0.0, 0.0));
    // Stamps are on the driver clock: not after now.
    assert!(frames.iter().all(|f| f.stamp_s() <= robot.now_s()));
    assert!(frames
        .iter()
        .any(|f| matches!(f, SensorFrame::Camera(c) if c.pan_rad == 0.0)));
    // No head topics: a fixed camera, no pan range, Pan ignored.
    assert_eq!(robot.spec().camera.pan_max_rad, 0.0);
    robot.send(&ActuatorCommand::Pan { pan_rad: 1.0 }).unwrap();
    assert_eq!(robot.health().devices.len(), 3);
    let laser = &robot.spec().laser;
    assert_eq!((laser.range_max_m, laser.beam_count()), (8.0, 361));
    assert!(robot.health().is_ok(), "{:?}", robot.health());

    drop(robot);
    // A clean end: the base told to stop, then unsubscribed (in that order on one link).
    wait_until("unsubscribe", || {
        ops_count(&peer, "unsubscribe", "/odom") == 1
    });
    assert_eq!(ops_count(&peer, "unsubscribe", "/scan"), 1);
    let log = peer.log();
    assert_eq!(log.twists.last().map(|t| t.1), Some(VelocityCommand::STOP));
}

#[test]
fn commands_are_clamped_repeated_and_stopped_by_the_watchdog() {
    let peer = peer(PeerConfig::default());
    let mut robot = RosbridgeRobot::connect(config(peer.url())).unwrap();
    frames_arrive(&mut robot);
    let fast = VelocityCommand {
        linear_m_s: 5.0,
        angular_rad_s: -9.0,
    };
    let clamped = VelocityCommand {
        linear_m_s: 0.4,
        angular_rad_s: -1.0,
    };
    // The same command again and again goes out at the watchdog's steady rate...
    wait_until("repeated Twists", || {
        robot.send(&ActuatorCommand::Velocity(fast)).unwrap();
        peer.log().twists.iter().filter(|t| t.1 == clamped).count() >= 3
    });
    // ... and once commands stop, one zero Twist follows (after 0.3 s).
    wait_until("the watchdog's zero Twist", || {
        let twists = peer.log().twists;
        let first = twists.iter().position(|t| t.1 == clamped);
        first.is_some_and(|i| twists[i..].iter().any(|t| t.1 == VelocityCommand::STOP))
    });
    let twists = peer.log().twists;
    assert!(twists
        .iter()
        .all(|t| t.1 == clamped || t.1 == VelocityCommand::STOP));
    let moved = peer.log().true_pose;
    assert!(moved.distance_to(&Pose2::new(3.0, 3.0, 0.0)) > 0.0);

    // Stop goes out at once (not after the watchdog's timeout) and ends the repeats.
    let slow = VelocityCommand {
        linear_m_s: 0.1,
        angular_rad_s: 0.0,
    };
    robot.send(&ActuatorCommand::Velocity(slow)).unwrap();
    wait_until("the slow command", || {
        peer.log().twists.last().map(|t| t.1) == Some(slow)
    });
    robot.send(&ActuatorCommand::Stop).unwrap();
    wait_until("the stop", || {
        peer.log().twists.last().map(|t| t.1) == Some(VelocityCommand::STOP)
    });
    // NaN is refused as a stop.
    let nan = VelocityCommand {
        linear_m_s: f64::NAN,
        angular_rad_s: 0.0,
    };
    robot.send(&ActuatorCommand::Velocity(nan)).unwrap();
    assert_eq!(robot.rejected_commands(), 1);
}

#[test]
fn reconnects_after_a_drop_and_subscribes_again() {
    let peer = peer(PeerConfig::default());
    let mut robot = RosbridgeRobot::connect(config(peer.url())).unwrap();
    frames_arrive(&mut robot);
    peer.set_refusing(true);
    peer.drop_connections();
    wait_until("Connecting after retries", || {
        let h = robot.health();
        h.devices[0].state == LinkState::Connecting && h.devices[0].reconnect_attempts >= 2
    });
    let h = robot.health();
    assert!(!h.is_ok());
    let error = h.devices[0].last_error.clone().unwrap();
    assert!(error.contains(&peer.url()), "{error}");
    peer.set_refusing(false);
    wait_until("Up again", || robot.health().is_ok());
    let mut stale = Vec::new();
    robot.poll(&mut stale).unwrap();
    let frames = frames_arrive(&mut robot);
    check_frames(&frames);
    assert_eq!(peer.log().connections, 2);
    assert_eq!(ops_count(&peer, "subscribe", "/scan"), 2);
    assert_eq!(ops_count(&peer, "subscribe", "/odom"), 2);
    assert_eq!(ops_count(&peer, "advertise", "/cmd_vel"), 2);
}

#[test]
fn half_open_link_is_detected_by_ping_and_reconnected() {
    let peer = peer(PeerConfig::default());
    let mut c = config(peer.url());
    c.link_timeout_s = 1.0;
    let mut robot = RosbridgeRobot::connect(c).unwrap();
    frames_arrive(&mut robot);
    peer.freeze_connections();
    wait_until("a second connection", || peer.log().connections == 2);
    wait_until("Up again", || robot.health().is_ok());
    let error = robot.health().devices[0].last_error.clone().unwrap();
    assert!(error.contains("not even a pong"), "{error}");
    let mut stale = Vec::new();
    robot.poll(&mut stale).unwrap();
    check_frames(&frames_arrive(&mut robot));
}

#[test]
fn refused_connection_reports_connecting_with_the_url() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let url = format!("ws://127.0.0.1:{port}");
    let robot = RosbridgeRobot::connect(config(url.clone())).unwrap();
    wait_until("several attempts", || {
        robot.health().devices[0].reconnect_attempts >= 3
    });
    let h = robot.health();
    assert!(h.devices.iter().all(|d| d.state == LinkState::Connecting));
    assert!(h.devices[0].last_error.as_deref().unwrap().contains(&url));
}

#[test]
fn malformed_messages_are_counted_never_framed() {
    let peer = peer(PeerConfig::default());
    let mut robot = RosbridgeRobot::connect(config(peer.url())).unwrap();
    let mut frames = frames_arrive(&mut robot);
    peer.send_raw("{\"op\": \"publish\", \"topic\": \"/scan\", \"msg\": {not json");
    peer.send_raw(r#"{"op": "publish", "topic": "/scan", "msg": {"ranges": [1.0]}}"#);
    peer.send_raw(r#"{"op": "publish", "topic": "/odom", "msg": {"header": 7}}"#);
    wait_until("both errors reported", || {
        let h = robot.health();
        let bridge = h.devices[0].last_error.clone().unwrap_or_default();
        let laser = h.devices[1].last_error.clone().unwrap_or_default();
        let base = h.devices[2].last_error.clone().unwrap_or_default();
        bridge.contains("bad frame")
            && laser.contains("/scan: sensor_msgs/LaserScan: field")
            && base.contains("/odom: nav_msgs/Odometry: field")
    });
    robot.poll(&mut frames).unwrap();
    check_frames(&frames);
    let h = robot.health();
    assert!(
        h.is_ok(),
        "bad messages are faults, not a broken link: {h:?}"
    );
    assert!(h.devices[1].faults >= 1 && h.devices[0].faults >= 1);
    assert_eq!(robot.malformed_messages(), 3);
    assert_eq!(robot.dropped_frames(), 0);
}

#[test]
fn silent_scan_topic_is_reported_then_recovers() {
    let peer = peer(PeerConfig::default());
    let mut robot = RosbridgeRobot::connect(config(peer.url())).unwrap();
    frames_arrive(&mut robot);
    peer.set_silent("/scan", true);
    wait_until("laser Silent", || {
        robot.health().devices[1].state == LinkState::Silent
    });
    let h = robot.health();
    assert_eq!(h.devices[2].state, LinkState::Up);
    assert!(h.devices[1]
        .last_error
        .as_deref()
        .unwrap()
        .contains("/scan: silent"));
    peer.set_silent("/scan", false);
    wait_until("laser Up", || robot.health().is_ok());
}

#[test]
fn odometry_from_tf_with_ros2_stamps() {
    let peer = peer(PeerConfig {
        ros2_stamps: true,
        ..PeerConfig::default()
    });
    let mut c = config(peer.url());
    c.odom_source = OdomSource::Tf;
    let mut robot = RosbridgeRobot::connect(c).unwrap();
    let frames = frames_arrive(&mut robot);
    check_frames(&frames);
    assert_eq!(ops_count(&peer, "subscribe", "/tf"), 1);
    assert_eq!(ops_count(&peer, "subscribe", "/odom"), 0);
    let odom = frames
        .iter()
        .find_map(|f| match f {
            SensorFrame::Odometry(o) => Some(o),
            _ => None,
        })
        .unwrap();
    assert!(odom.pose.distance_to(&Pose2::new(3.0, 3.0, 0.0)) < 0.01);
    assert!(robot.health().is_ok());
}

#[test]
fn server_status_errors_are_reported() {
    let peer = peer(PeerConfig::default());
    let mut c = config(peer.url());
    c.scan_topic = "/no_such_scan".into();
    let robot = RosbridgeRobot::connect(c).unwrap();
    wait_until("the status error and a silent laser", || {
        let h = robot.health();
        let error = h.devices[0].last_error.clone().unwrap_or_default();
        error.contains("error: Cannot subscribe to /no_such_scan")
            && h.devices[1].state == LinkState::Silent
    });
}

#[test]
fn pan_head_through_float64_topics() {
    use std::f64::consts::FRAC_PI_2;
    let peer = peer(PeerConfig::default());
    let mut c = config(peer.url());
    c.pan_topic = Some("/head/pan".into());
    c.pan_command_topic = Some("/head/pan_cmd".into());
    let mut robot = RosbridgeRobot::connect(c).unwrap();
    frames_arrive(&mut robot);
    assert_eq!(robot.spec().camera.pan_max_rad, FRAC_PI_2);
    assert_eq!(ops_count(&peer, "advertise", "/head/pan_cmd"), 1);
    // Beyond the head's range: clamped to it.
    robot.send(&ActuatorCommand::Pan { pan_rad: 5.0 }).unwrap();
    let mut frames = Vec::new();
    wait_until("the head at its limit", || {
        robot.poll(&mut frames).unwrap();
        frames
            .iter()
            .any(|f| matches!(f, SensorFrame::Camera(c) if (c.pan_rad - FRAC_PI_2).abs() < 1e-6))
    });
    check_frames(&frames);
    assert_eq!(peer.log().pan_targets_rad, vec![FRAC_PI_2]);
    let h = robot.health();
    assert_eq!(h.devices[3].device, "head");
    assert!(h.is_ok(), "{h:?}");
}

#[test]
fn upside_down_laser_mount_from_static_tf() {
    let mut sim_config = SimConfig::default();
    sim_config.robot.laser.laser_in_robot = Pose2::new(0.2, 0.0, 0.0);
    let upside_down = PeerConfig {
        laser_upside_down: true,
        ..PeerConfig::default()
    };
    // 2 m from the wall on the right, 4 m from the one on the left.
    let peer = peer_with(upside_down, sim_config, 2.0);
    let mut c = config(peer.url());
    c.laser_from_tf = true;
    let mut robot = RosbridgeRobot::connect(c).unwrap();
    assert!(robot.wait_for_laser(TIMEOUT_S));
    assert_eq!(ops_count(&peer, "subscribe", "/tf_static"), 1);
    assert_eq!(robot.spec().laser.laser_in_robot, Pose2::new(0.2, 0.0, 0.0));
    let frames = frames_arrive(&mut robot);
    check_frames(&frames);
    let scan = frames
        .iter()
        .find_map(|f| match f {
            SensorFrame::Laser(s) => Some(s),
            _ => None,
        })
        .unwrap();
    assert_eq!(scan.laser_in_robot, Pose2::new(0.2, 0.0, 0.0));
    // Turned upright again: the first beam (right, -pi/2) sees the near wall.
    assert!((scan.angle_min_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    let (first, last) = (scan.ranges_m[0], scan.ranges_m[360]);
    assert!(
        (first - 2.0).abs() < 0.1 && (last - 4.0).abs() < 0.1,
        "{first} {last}"
    );
    assert!(robot.health().is_ok(), "{:?}", robot.health());
}

/// The pieces rosbridge_suite sends for `text` at `size` bytes a piece
/// (`rosbridge_library/capabilities/fragmentation.py`, `_fragment_generator` and
/// `_create_fragment`: an integer `id`, `num` from 0, `total = ((len - 1) / size) + 1`).
fn fragments(text: &str, size: usize, mid: u64) -> Vec<String> {
    let total = (text.len() - 1) / size + 1;
    text.as_bytes()
        .chunks(size)
        .enumerate()
        .map(|(num, piece)| {
            let data = std::str::from_utf8(piece).unwrap();
            serde_json::json!({"op": "fragment", "id": mid, "data": data, "num": num, "total": total})
                .to_string()
        })
        .collect()
}

/// A server with `max_message_size` cut a 1,081-beam scan into fragments: they were dropped
/// unseen. Now it is reassembled and arrives as a scan; a message that lost a piece is
/// dropped after the timeout, counted and named; a binary frame (BSON mode) is refused
/// with a message saying so.
#[test]
fn fragmented_scans_are_reassembled_and_binary_frames_refused() {
    let peer = peer(PeerConfig::default());
    let mut robot = RosbridgeRobot::connect(config(peer.url())).unwrap();
    frames_arrive(&mut robot);
    let stamp_s = peer.with_sim(|s| s.time_s());
    let ranges: Vec<f64> = vec![2.5; 1081];
    let scan = serde_json::json!({
        "op": "publish", "topic": "/scan",
        "msg": {
            "header": {"seq": 1, "stamp": {"secs": stamp_s.floor(), "nsecs": (stamp_s.fract() * 1e9).floor()}, "frame_id": "laser"},
            "angle_min": -2.356, "angle_max": 2.356, "angle_increment": 0.004363323,
            "time_increment": 0.0, "scan_time": 0.0, "range_min": 0.05, "range_max": 20.0,
            "ranges": ranges, "intensities": []
        }
    })
    .to_string();
    let mut pieces = fragments(&scan, 500, 41);
    assert!(pieces.len() > 5);
    pieces.swap(0, 3);
    for p in &pieces {
        peer.send_raw(p);
    }
    let mut frames = Vec::new();
    wait_until("the reassembled 1,081-beam scan", || {
        robot.poll(&mut frames).unwrap();
        frames
            .iter()
            .any(|f| matches!(f, SensorFrame::Laser(s) if s.ranges_m.len() == 1081))
    });
    // One piece lost: nothing comes of the rest, and after the timeout it is named.
    let lost = fragments(&scan, 500, 42);
    for p in &lost[1..] {
        peer.send_raw(p);
    }
    wait_until("the incomplete message reported", || {
        let bridge = robot.health().devices[0]
            .last_error
            .clone()
            .unwrap_or_default();
        bridge.contains("fragmented message dropped") && bridge.contains("still missing")
    });
    peer.send_binary(&[0x16, 0, 0, 0, 0x02, b'o', b'p', 0]);
    wait_until("the binary frame reported", || {
        let bridge = robot.health().devices[0]
            .last_error
            .clone()
            .unwrap_or_default();
        bridge.contains("binary frame of 8 bytes refused") && bridge.contains("BSON")
    });
    assert!(
        robot.health().is_ok(),
        "refused frames are faults, not a broken link"
    );
}
