//! The hardware driver against the simulated peers over local TCP: handshake, clamping,
//! watchdog, faults and recovery. Timeouts are generous (CI has two slow cores); nothing
//! depends on speed except that things happen within them.

// Test helpers may unwrap: a panic there is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use drivers::hardware::p2os::commands::{RVEL, VEL};
use drivers::hardware::p2os::BaseModel;
use drivers::hardware::peers::{P2osPeer, SickPeer, SimRobot, ViscaPeer};
use drivers::hardware::sick::{Dialect, LaserModel};
use drivers::hardware::visca::HeadModel;
use drivers::hardware::{
    Backoff, BaseConfig, HardwareConfig, HardwareRobot, HeadConfig, LaserConfig, Limits, LinkConfig,
};
use drivers::{
    ActuatorCommand, LinkState, Pose2, RobotDriver, SensorFrame, SimConfig, Simulator,
    VelocityCommand, World,
};

/// How long a wait may take before it fails: only a hang (or the behaviour broken) runs out,
/// however loaded the machine.
const PATIENCE_S: f64 = 60.0;

struct Rig {
    sim: Arc<SimRobot>,
    base: P2osPeer,
    laser: SickPeer,
    head: ViscaPeer,
}

fn rig(dialect: Dialect) -> Rig {
    rig_in("[]", SimConfig::default(), dialect)
}

/// The peers over a 10 m room with these objects (JSON list), the robot in the middle.
fn rig_in(objects: &str, sim_config: SimConfig, dialect: Dialect) -> Rig {
    let world = World::from_json_str(
        &format!(
            r#"{{"name": "room", "walls": [[[0, 0], [10, 0], [10, 10], [0, 10], [0, 0]]],
                "objects": {objects}, "start": {{"x": 5, "y": 5, "theta": 0}}}}"#
        ),
        Path::new("."),
        "room.json",
        None,
    )
    .unwrap();
    let sim = Arc::new(SimRobot::new(Simulator::new(world, sim_config).unwrap()));
    Rig {
        base: P2osPeer::spawn(sim.clone(), BaseModel::P3dxSh).unwrap(),
        laser: SickPeer::spawn(sim.clone(), dialect).unwrap(),
        head: ViscaPeer::spawn(sim.clone(), HeadModel::EviD70, 1).unwrap(),
        sim,
    }
}

fn config(rig: &Rig, dialect: Dialect) -> HardwareConfig {
    let tcp = |address: String| LinkConfig::Tcp { address };
    HardwareConfig {
        base: BaseConfig {
            link: tcp(rig.base.address()),
            model: BaseModel::P3dxSh,
            silent_timeout_s: 0.5,
            pulse_period_s: 0.2,
            low_battery_v: 11.5,
        },
        laser: LaserConfig {
            link: tcp(rig.laser.address()),
            model: LaserModel::Lms1xx,
            dialect,
            laser_in_robot: Pose2::new(0.1, 0.0, 0.0),
            expected_beams: Some(361),
            silent_timeout_s: 0.5,
        },
        head: Some(HeadConfig {
            link: tcp(rig.head.address()),
            model: HeadModel::EviD70,
            address: 1,
            inquiry_period_s: 0.1,
            silent_timeout_s: 1.0,
        }),
        limits: Limits::default(),
        command_timeout_s: 0.5,
        backoff: Backoff {
            initial_s: 0.05,
            max_s: 0.2,
            handshake_timeout_s: 2.0,
        },
        spec: Default::default(),
    }
}

/// Polls every 10 ms until `done` says so; false after `PATIENCE_S`.
fn wait_for(
    robot: &mut HardwareRobot,
    frames: &mut Vec<SensorFrame>,
    mut each: impl FnMut(&mut HardwareRobot),
    mut done: impl FnMut(&HardwareRobot, &[SensorFrame]) -> bool,
) -> bool {
    let start = Instant::now();
    while start.elapsed().as_secs_f64() < PATIENCE_S {
        each(robot);
        let before = frames.len();
        robot.poll(frames).unwrap();
        assert!(
            frames[before..]
                .windows(2)
                .all(|w| w[0].stamp_s() <= w[1].stamp_s()),
            "poll out of order"
        );
        if done(robot, frames) {
            return true;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    false
}

fn state(robot: &HardwareRobot, device: &str) -> LinkState {
    robot
        .health()
        .devices
        .iter()
        .find(|d| d.device == device)
        .unwrap()
        .state
}

fn count(frames: &[SensorFrame], f: impl Fn(&SensorFrame) -> bool) -> usize {
    frames.iter().filter(|x| f(x)).count()
}

fn is_scan(f: &SensorFrame) -> bool {
    matches!(f, SensorFrame::Laser(_))
}

fn up_and_flowing(robot: &mut HardwareRobot, frames: &mut Vec<SensorFrame>) {
    let ok = wait_for(
        robot,
        frames,
        |_| {},
        |r, f| {
            r.health().is_ok()
                && count(f, is_scan) >= 3
                && count(f, |x| matches!(x, SensorFrame::Camera(_))) >= 3
        },
    );
    assert!(ok, "not up: {:?}", robot.health());
}

fn drive(v: f64, w: f64) -> impl FnMut(&mut HardwareRobot) {
    move |r| {
        let c = ActuatorCommand::Velocity(VelocityCommand {
            linear_m_s: v,
            angular_rad_s: w,
        });
        r.send(&c).unwrap();
    }
}

fn last_vel(peer: &P2osPeer) -> Option<i32> {
    peer.velocity_commands()
        .into_iter()
        .rev()
        .find(|(c, _)| *c == VEL)
        .map(|(_, v)| v)
}

#[test]
fn handshake_completes_and_valid_frames_flow_in_both_dialects() {
    for dialect in [Dialect::ColaA, Dialect::ColaB] {
        let rig = rig(dialect);
        let mut robot = HardwareRobot::new(config(&rig, dialect)).unwrap();
        let mut frames = Vec::new();
        up_and_flowing(&mut robot, &mut frames);
        let now = robot.now_s();
        for f in &frames {
            assert!(f.stamp_s() <= now + 1e-9);
            match f {
                SensorFrame::Laser(s) => {
                    assert_eq!(s.ranges_m.len(), 361);
                    assert_eq!(s.laser_in_robot, Pose2::new(0.1, 0.0, 0.0));
                    assert!((s.angle_min_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-9);
                    assert!(s.pose_in_odom.is_finite() && s.pose_in_odom.x.abs() < 1e-3);
                    // Walls 5 m away: straight ahead hits the wall at x = 10.
                    assert!((s.ranges_m[180] - 5.0).abs() < 0.1, "{}", s.ranges_m[180]);
                }
                SensorFrame::Camera(c) => assert!(c.pan_rad.abs() < 1e-3),
                SensorFrame::Odometry(o) => assert!(o.pose.is_finite()),
                SensorFrame::Detections(_) => panic!("hardware sends no detections"),
            }
        }
        assert_eq!(
            robot.health().devices.iter().map(|d| d.faults).sum::<u64>(),
            0,
            "{:?}",
            robot.health()
        );
        // The SIP's battery byte (the peer sends 125: 12.5 V) in the base's health.
        let power = robot.health().devices[0].power.clone().unwrap();
        assert_eq!((power.battery_v, power.low_battery), (12.5, false));
        let wire = rig.base.received();
        assert!(
            wire.iter()
                .any(|p| p.code == 4 && p.arg == drivers::hardware::p2os::Arg::Int(1)),
            "ENABLE 1"
        );
        // Dropping the driver stops the threads and leaves the robot stopped, motors off.
        drop(robot);
        let start = Instant::now();
        while rig.base.received().last().map(|p| p.code) != Some(2)
            && start.elapsed().as_secs_f64() < PATIENCE_S
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        assert_eq!(
            rig.base.received().last().map(|p| p.code),
            Some(2),
            "CLOSE last"
        );
        assert_eq!(last_vel(&rig.base), Some(0));
    }
}

#[test]
fn velocity_is_clamped_on_the_wire_and_the_watchdog_stops_the_base() {
    let rig = rig(Dialect::ColaA);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    let mut sent = drive(5.0, -9.0);
    assert!(wait_for(
        &mut robot,
        &mut frames,
        &mut sent,
        |_, _| last_vel(&rig.base) == Some(400)
    ));
    let wire = rig.base.velocity_commands();
    assert!(
        wire.iter().all(|&(c, v)| if c == VEL {
            (0..=400).contains(&v)
        } else {
            (-57..=0).contains(&v)
        }),
        "{wire:?}"
    );
    assert!(wire.contains(&(RVEL, -57)));
    // Moving: odometry shows it.
    assert!(wait_for(&mut robot, &mut frames, &mut sent, |_, f| f
        .iter()
        .any(
            |x| matches!(x, SensorFrame::Odometry(o) if o.linear_m_s > 0.1)
        )));
    // Commands stop: within the timeout (0.5 s) and a command period, zero goes out.
    let stopped_at = Instant::now();
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |_, _| last_vel(&rig.base) == Some(0)
    ));
    assert!(
        stopped_at.elapsed() > Duration::from_millis(300),
        "stopped before the timeout"
    );
    assert!(rig.sim.with(|s| s.true_pose().x) > 5.0);
}

/// A scanner that measures nothing ahead sends 0 for every beam (no echo, or closer than its
/// minimum: sick_scan_xd publishes 0 m for it, below range_min). Those were +inf, free space,
/// and the base drove on. Now they are unknown and the shared guard stops forward motion;
/// turning still goes out, and the laser says why.
#[test]
fn zero_ranges_ahead_from_the_scanner_stop_forward_motion() {
    let mut sim_config = SimConfig::default();
    // In the middle of a 10 m room a 2 m scanner sees nothing: every beam is 0 on the wire.
    sim_config.robot.laser.range_max_m = 2.0;
    let rig = rig_in("[]", sim_config, Dialect::ColaB);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaB)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    assert!(frames
        .iter()
        .any(|f| matches!(f, SensorFrame::Laser(s) if s.ranges_m.iter().all(|r| r.is_nan()))));
    let mut sent = drive(0.3, 0.2);
    assert!(wait_for(&mut robot, &mut frames, &mut sent, |_, _| {
        rig.base.velocity_commands().contains(&(RVEL, 11))
    }));
    let vel: Vec<i32> = rig
        .base
        .velocity_commands()
        .into_iter()
        .filter(|(c, _)| *c == VEL)
        .map(|(_, v)| v)
        .collect();
    assert!(
        vel.iter().all(|&v| v == 0),
        "forward speed went out: {vel:?}"
    );
    let laser = robot.health().devices[1]
        .last_error
        .clone()
        .unwrap_or_default();
    assert!(laser.contains("readings ahead unknown"), "{laser}");
    assert!(laser.contains("forward motion stopped"), "{laser}");
}

#[test]
fn pan_is_clamped_to_the_head_range_and_reported_with_the_pose() {
    let rig = rig(Dialect::ColaB);
    let mut cfg = config(&rig, Dialect::ColaB);
    // The head 0.2 m ahead of the centre: camera frames carry the head's pose.
    cfg.spec.camera.head_in_robot = Pose2::new(0.2, 0.0, 0.0);
    let mut robot = HardwareRobot::new(cfg).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    robot.send(&ActuatorCommand::Pan { pan_rad: 3.0 }).unwrap();
    let half_pi = std::f64::consts::FRAC_PI_2;
    let ok = wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |_, f| {
            f.iter().any(|x| matches!(x, SensorFrame::Camera(c) if (c.pan_rad - half_pi).abs() < 0.01 && c.pose_in_odom.is_finite()))
        },
    );
    assert!(ok, "head never reached the clamped pan");
    // The base stands still: the head's pose is the odometry pose moved 0.2 m forward.
    let odom = frames
        .iter()
        .rev()
        .find_map(|f| match f {
            SensorFrame::Odometry(o) => Some(o.pose),
            _ => None,
        })
        .unwrap();
    let head = frames
        .iter()
        .rev()
        .find_map(|f| match f {
            SensorFrame::Camera(c) => Some(c.pose_in_odom),
            _ => None,
        })
        .unwrap();
    let expected = odom.compose(&Pose2::new(0.2, 0.0, 0.0));
    assert!(
        head.distance_to(&expected) < 0.01,
        "{head:?} vs {expected:?}"
    );
    assert!((rig.sim.with(|s| s.pan_rad()) - half_pi).abs() < 0.01);
    assert!(robot
        .send(&ActuatorCommand::Pan { pan_rad: f64::NAN })
        .is_err());
}

#[test]
fn a_laser_drop_stops_the_base_then_everything_recovers() {
    let rig = rig(Dialect::ColaA);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    let mut sent = drive(0.2, 0.0);
    assert!(wait_for(
        &mut robot,
        &mut frames,
        &mut sent,
        |_, _| last_vel(&rig.base) == Some(200)
    ));
    rig.laser.faults().set_refuse(true);
    rig.laser.faults().drop_connection();
    let ok = wait_for(&mut robot, &mut frames, &mut sent, |r, _| {
        state(r, "laser") == LinkState::Connecting && last_vel(&rig.base) == Some(0)
    });
    assert!(ok, "{:?}", robot.health());
    let laser = robot.health().devices[1].clone();
    assert!(
        laser
            .last_error
            .as_deref()
            .unwrap_or("")
            .contains(&rig.laser.address()),
        "{laser:?}"
    );
    assert!(laser.faults >= 1);
    // Still commanded to drive, the base is held stopped while the laser is down.
    for _ in 0..20 {
        sent(&mut robot);
        std::thread::sleep(Duration::from_millis(10));
    }
    assert_eq!(last_vel(&rig.base), Some(0));
    rig.laser.faults().set_refuse(false);
    frames.clear();
    let ok = wait_for(&mut robot, &mut frames, &mut sent, |r, f| {
        r.health().is_ok() && count(f, is_scan) >= 2 && last_vel(&rig.base) == Some(200)
    });
    assert!(ok, "{:?}", robot.health());
    assert_eq!(robot.health().devices[1].reconnect_attempts, 0);
}

#[test]
fn a_base_drop_reports_connecting_and_odometry_continues_after_reconnect() {
    let rig = rig(Dialect::ColaA);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    let last_pose = |f: &[SensorFrame]| {
        f.iter().rev().find_map(|x| match x {
            SensorFrame::Odometry(o) => Some(o.pose),
            _ => None,
        })
    };
    let before = last_pose(&frames).unwrap();
    rig.base.faults().set_refuse(true);
    rig.base.faults().drop_connection();
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, _| state(r, "base") == LinkState::Connecting
    ));
    // The base thread is busy reconnecting: commands beyond its queue are not errors, and a
    // stop after them still counts.
    for _ in 0..100 {
        drive(0.3, 0.0)(&mut robot);
    }
    robot.send(&ActuatorCommand::Stop).unwrap();
    let said = wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, _| {
            r.health().devices[0]
                .last_error
                .as_deref()
                .is_some_and(|e| e.contains("stop not sent"))
        },
    );
    assert!(said, "{:?}", robot.health());
    rig.base.faults().set_refuse(false);
    frames.clear();
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, f| r.health().is_ok() && last_pose(f).is_some()
    ));
    let after = last_pose(&frames).unwrap();
    assert!(before.distance_to(&after) < 0.05, "{before:?} -> {after:?}");
    assert!(rig.base.faults().connections() >= 2);
}

#[test]
fn garbage_corrupt_and_split_packets_are_counted_and_never_delivered() {
    let rig = rig(Dialect::ColaB);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaB)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    for f in [rig.base.faults(), rig.laser.faults(), rig.head.faults()] {
        f.set_split(true);
        f.send_garbage(&[0xFA, 0xFB, 0x09, 0x02, 0x02, 0x02, 0x02, 0x90, 0x13]);
        f.corrupt_next(3);
    }
    frames.clear();
    let ok = wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, f| {
            r.health().devices.iter().all(|d| d.faults >= 1)
                && count(f, is_scan) >= 5
                && r.health().is_ok()
        },
    );
    assert!(ok, "{:?}", robot.health());
    for f in &frames {
        if let SensorFrame::Laser(s) = f {
            assert_eq!(s.ranges_m.len(), 361);
            assert!(s.ranges_m.iter().all(|r| !r.is_nan()) && s.pose_in_odom.is_finite());
        }
    }
}

#[test]
fn a_silent_laser_goes_silent_then_up_when_it_resumes() {
    let rig = rig(Dialect::ColaA);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    rig.laser.faults().set_silent(true);
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, _| state(r, "laser") == LinkState::Silent
    ));
    let err = robot.health().devices[1].last_error.clone().unwrap();
    assert!(err.contains("no valid scan"), "{err}");
    rig.laser.faults().set_silent(false);
    frames.clear();
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, f| state(r, "laser") == LinkState::Up && count(f, is_scan) >= 1
    ));
}

#[test]
fn config_is_strict_and_names_bad_fields() {
    let text = r#"{"base": {"link": {"type": "serial", "path": "/dev/ttyUSB0", "baud": 9600}, "model": "p3dx-sh"},
        "laser": {"link": {"type": "tcp", "address": "192.168.0.1:2111"}, "model": "lms1xx", "dialect": "cola_a",
                  "laser_in_robot": {"x": 0.1, "y": 0.0, "theta": 0.0}},
        "head": {"link": {"type": "serial", "path": "/dev/ttyUSB1", "baud": 9600}, "model": "evi_d70"}}"#;
    let config: HardwareConfig = serde_json::from_str(text).unwrap();
    config.validate().unwrap();
    assert_eq!(config.command_timeout_s, 0.5);
    assert_eq!(config.backoff.max_s, 5.0);
    let unknown = text.replacen(
        "\"model\": \"p3dx-sh\"",
        "\"model\": \"p3dx-sh\", \"speed\": 1",
        1,
    );
    assert!(serde_json::from_str::<HardwareConfig>(&unknown)
        .unwrap_err()
        .to_string()
        .contains("speed"));
    let mut bad = config.clone();
    bad.command_timeout_s = -1.0;
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("command_timeout_s") && e.contains("-1"), "{e}");
    let mut bad = config.clone();
    bad.laser.link = LinkConfig::Tcp {
        address: "scanner".into(),
    };
    assert!(bad
        .validate()
        .unwrap_err()
        .to_string()
        .contains("laser.link"));
    let mut bad = config;
    bad.base.link = LinkConfig::Udp {
        address: "10.0.0.2:8101".into(),
    };
    let e = bad.validate().unwrap_err().to_string();
    assert!(
        e.contains("base.link") && e.contains("udp://10.0.0.2:8101"),
        "{e}"
    );
}

#[test]
fn the_base_works_over_a_serial_port() {
    let rig = rig(Dialect::ColaA);
    let (serial_base, path) = P2osPeer::spawn_serial(rig.sim.clone(), BaseModel::P3dxSh).unwrap();
    let mut config = config(&rig, Dialect::ColaA);
    config.base.link = LinkConfig::Serial { path, baud: 9600 };
    let mut robot = HardwareRobot::new(config).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    assert!(wait_for(
        &mut robot,
        &mut frames,
        drive(0.1, 0.0),
        |_, _| last_vel(&serial_base) == Some(100)
    ));
    assert!(rig.base.received().is_empty(), "the TCP base was not used");
}

#[test]
fn the_head_works_over_visca_over_ip() {
    let rig = rig(Dialect::ColaA);
    let ip_head = ViscaPeer::spawn_ip(rig.sim.clone(), HeadModel::EviD70, 1).unwrap();
    let mut config = config(&rig, Dialect::ColaA);
    config.head.as_mut().unwrap().link = LinkConfig::Udp {
        address: ip_head.address(),
    };
    let mut robot = HardwareRobot::new(config).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    robot.send(&ActuatorCommand::Pan { pan_rad: -0.5 }).unwrap();
    let ok = wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |_, f| {
            f.iter()
                .any(|x| matches!(x, SensorFrame::Camera(c) if (c.pan_rad + 0.5).abs() < 0.01))
        },
    );
    assert!(ok, "{:?}", robot.health());
    ip_head.faults().send_garbage(b"not a VISCA datagram");
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, _| r.health().devices[2].faults >= 1
    ));
    assert!(robot.health().is_ok(), "{:?}", robot.health());
}

/// VISCA "Network Change" (`z0 38 FF`: a device joined or left the daisy chain) is answered
/// by setting the addresses again (libvisca `VISCA_set_address`, `88 30 01 FF`), and the
/// camera's VISCA-over-IP "sequence number" error (`0F 01` in a control command, libvisca-ip
/// `visca/libvisca_udp.c`) by a RESET; both are noted, neither breaks the link.
#[test]
fn the_head_readdresses_on_a_network_change_and_resets_on_a_sequence_error() {
    let rig = rig(Dialect::ColaA);
    let mut robot = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
    let mut frames = Vec::new();
    up_and_flowing(&mut robot, &mut frames);
    rig.head.faults().send_garbage(&[0x90, 0x38, 0xFF]);
    let noted = |r: &HardwareRobot, what: &str| {
        r.health().devices[2]
            .last_error
            .as_deref()
            .is_some_and(|e| e.contains(what))
    };
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, _| noted(r, "network change, addresses set again")
    ));
    assert!(robot.health().is_ok(), "{:?}", robot.health());

    let ip_head = ViscaPeer::spawn_ip(rig.sim.clone(), HeadModel::EviD70, 1).unwrap();
    let mut config = config(&rig, Dialect::ColaA);
    config.head.as_mut().unwrap().link = LinkConfig::Udp {
        address: ip_head.address(),
    };
    drop(robot);
    let mut robot = HardwareRobot::new(config).unwrap();
    up_and_flowing(&mut robot, &mut frames);
    ip_head
        .faults()
        .send_garbage(&[0x02, 0x00, 0x00, 0x02, 0, 0, 0, 5, 0x0F, 0x01]);
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |r, _| noted(r, "sequence number error, RESET sent")
    ));
    // Positions keep coming after the RESET.
    let before = count(&frames, |f| matches!(f, SensorFrame::Camera(_)));
    assert!(wait_for(
        &mut robot,
        &mut frames,
        |_| {},
        |_, f| count(f, |x| matches!(x, SensorFrame::Camera(_))) > before + 5
    ));
}

/// The camera wrapper over the same peers and a simulated IP camera (feature `vision`).
#[cfg(feature = "vision")]
mod camera {
    use super::*;
    use drivers::camera::{CameraConfig, WithCamera};
    use drivers::hardware::peers::CameraPeer;
    use drivers::{Detections, DetectorModel};

    /// A chair 2 m away at 45 degrees left, the simulator's synthetic camera streamed as MJPEG
    /// over HTTP, and the robot with that camera attached. The simulator's own detector is off:
    /// only the camera wrapper recognises.
    fn camera_rig() -> (Rig, CameraPeer, CameraConfig) {
        let sim_config = SimConfig {
            camera: Some(Default::default()),
            detector: DetectorModel {
                enabled: false,
                ..Default::default()
            },
            ..SimConfig::default()
        };
        let d = 2.0 / std::f64::consts::SQRT_2;
        let chair = format!(
            r#"[{{"label": "chair", "x": {}, "y": {}, "radius": 0.2}}]"#,
            5.0 + d,
            5.0 + d
        );
        let rig = rig_in(&chair, sim_config, Dialect::ColaA);
        let peer = CameraPeer::spawn(rig.sim.clone(), 10.0).unwrap();
        let mut camera = CameraConfig::new(peer.url(), 640, 480);
        camera.recognise_period_s = 0.3;
        camera.silent_timeout_s = 0.5;
        (rig, peer, camera)
    }

    /// Polls every 10 ms until `done`; false after `PATIENCE_S`.
    fn poll_until<R: RobotDriver>(
        robot: &mut R,
        frames: &mut Vec<SensorFrame>,
        mut done: impl FnMut(&R, &[SensorFrame]) -> bool,
    ) -> bool {
        let start = Instant::now();
        while start.elapsed().as_secs_f64() < PATIENCE_S {
            robot.poll(frames).unwrap();
            if done(robot, frames) {
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        false
    }

    fn detections(frames: &[SensorFrame]) -> impl Iterator<Item = &Detections> {
        frames.iter().filter_map(|f| match f {
            SensorFrame::Detections(d) => Some(d),
            _ => None,
        })
    }

    fn camera_state<R: RobotDriver>(robot: &R) -> LinkState {
        let health = robot.health();
        health
            .devices
            .iter()
            .find(|d| d.device == "camera")
            .unwrap()
            .state
    }

    #[test]
    fn camera_detections_follow_the_head_and_see_the_object_at_its_bearing() {
        let (rig, _peer, camera) = camera_rig();
        let hardware = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
        let mut robot = drivers::camera::attach(Box::new(hardware), &camera).unwrap();
        let mut frames = Vec::new();
        // Head at 0: the chair (45 degrees left) is outside the 50 degree field of view.
        assert!(
            poll_until(&mut robot, &mut frames, |r, f| {
                r.health().is_ok() && detections(f).count() >= 2
            }),
            "{:?}",
            robot.health()
        );
        for d in detections(&frames) {
            assert!(d.pan_rad.abs() < 0.01, "{}", d.pan_rad);
            assert!(d.detections.is_empty(), "{:?}", d.detections);
            assert!(d.pose_in_odom.is_finite() && d.stamp_s <= robot.now_s());
        }
        robot.send(&ActuatorCommand::Pan { pan_rad: 0.6 }).unwrap();
        frames.clear();
        let seen = |f: &[SensorFrame]| {
            detections(f)
                .filter(|d| (d.pan_rad - 0.6).abs() < 0.01)
                .filter(|d| d.detections.iter().any(|x| x.label == "chair"))
                .count()
        };
        assert!(
            poll_until(&mut robot, &mut frames, |_, f| seen(f) >= 2),
            "{frames:?}"
        );
        for d in detections(&frames) {
            // While the head turned, each frame has the angle at its stamp: between the two.
            assert!((-0.01..=0.61).contains(&d.pan_rad), "{}", d.pan_rad);
            if (d.pan_rad - 0.6).abs() >= 0.01 {
                continue;
            }
            for x in &d.detections {
                assert_eq!(x.label, "chair");
                let bearing = d.pose_in_odom.theta + d.pan_rad + x.bearing_rad;
                assert!(
                    (bearing - std::f64::consts::FRAC_PI_4).abs() < 0.05,
                    "{bearing}"
                );
                assert!((x.range_m - 2.0).abs() < 0.3, "{}", x.range_m);
            }
        }
    }

    #[test]
    fn a_silent_camera_is_silent_in_health_then_up_again() {
        let (rig, peer, camera) = camera_rig();
        let hardware = HardwareRobot::new(config(&rig, Dialect::ColaA)).unwrap();
        let recogniser = drivers::camera::recogniser(&camera, &hardware.spec().camera).unwrap();
        let open = drivers::camera::open_source(&camera);
        let mut robot = WithCamera::new(hardware, &camera, recogniser, open).unwrap();
        let mut frames = Vec::new();
        assert!(poll_until(&mut robot, &mut frames, |r, _| r
            .health()
            .is_ok()
            && r.stats().grabbed >= 3));
        peer.set_silent(true);
        assert!(poll_until(&mut robot, &mut frames, |r, _| camera_state(r)
            == LinkState::Silent));
        let health = robot.health();
        let cam = health
            .devices
            .iter()
            .find(|d| d.device == "camera")
            .unwrap();
        let e = cam.last_error.as_deref().unwrap();
        assert!(e.contains("no frame") && e.contains(&peer.url()), "{e}");
        assert_eq!(cam.faults, 1);
        // The other devices are unaffected.
        assert!(health
            .devices
            .iter()
            .filter(|d| d.device != "camera")
            .all(|d| d.state == LinkState::Up));
        peer.set_silent(false);
        let grabbed = robot.stats().grabbed;
        assert!(poll_until(&mut robot, &mut frames, |r, _| camera_state(r)
            == LinkState::Up
            && r.stats().grabbed > grabbed + 2));
        assert_eq!(
            robot.stats().reopened,
            0,
            "the stream resumed on the same connection"
        );
    }
}
