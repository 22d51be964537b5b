//! The driver's side without a server: messages injected as the client thread would send
//! them, to check stamps, scan poses, ordering and the learned laser geometry exactly.

use std::sync::mpsc::{sync_channel, SyncSender};

use super::*;
use crate::types::{Odometry, Pose2};

/// A driver whose client finds nobody (port 1 refuses at once), fed by the returned sender.
fn robot() -> (RosbridgeRobot, SyncSender<Inbound>) {
    let config = RosbridgeConfig {
        url: "ws://127.0.0.1:1".into(),
        ..RosbridgeConfig::default()
    };
    let mut robot = RosbridgeRobot::connect(config).unwrap();
    let (tx, rx) = sync_channel(64);
    robot.inbound = rx;
    (robot, tx)
}

fn odom(ros_stamp_s: f64, x: f64, arrival_s: f64) -> Inbound {
    let odom = Odometry {
        stamp_s: ros_stamp_s,
        pose: Pose2::new(x, 0.0, 0.0),
        linear_m_s: 1.0,
        angular_rad_s: 0.0,
    };
    Inbound::Odom { odom, arrival_s }
}

fn scan(ros_stamp_s: f64, arrival_s: f64) -> Inbound {
    let scan = RosScan {
        stamp_s: ros_stamp_s,
        frame_id: "laser".into(),
        angle_min_rad: -1.0,
        angle_increment_rad: 0.5,
        range_min_m: 0.1,
        range_max_m: 10.0,
        ranges_m: vec![1.0; 5],
    };
    Inbound::Scan {
        scan,
        laser_in_robot: Pose2::default(),
        arrival_s,
    }
}

fn poll(robot: &mut RosbridgeRobot) -> Vec<SensorFrame> {
    let mut frames = Vec::new();
    robot.poll(&mut frames).unwrap();
    frames
}

#[test]
fn scans_get_the_interpolated_pose_at_their_stamp() {
    let (mut robot, tx) = robot();
    // Robot clock = driver clock + 999.95 s; 50 ms latency on the first message.
    tx.send(odom(1000.0, 0.0, 0.05)).unwrap();
    tx.send(scan(1000.1, 0.2)).unwrap();
    tx.send(odom(1000.2, 0.2, 0.26)).unwrap();
    let frames = poll(&mut robot);
    let stamps: Vec<f64> = frames.iter().map(SensorFrame::stamp_s).collect();
    let kinds: Vec<&str> = frames
        .iter()
        .map(|f| match f {
            SensorFrame::Odometry(_) => "odom",
            SensorFrame::Camera(_) => "camera",
            SensorFrame::Laser(_) => "laser",
            SensorFrame::Detections(_) => "detections",
        })
        .collect();
    assert_eq!(kinds, ["odom", "camera", "laser", "odom", "camera"]);
    for (got, want) in stamps.iter().zip([0.05, 0.05, 0.15, 0.25, 0.25]) {
        assert!((got - want).abs() < 1e-9, "{stamps:?}");
    }
    let SensorFrame::Laser(l) = &frames[2] else {
        panic!("not a scan");
    };
    assert!(
        (l.pose_in_odom.x - 0.1).abs() < 1e-9,
        "{:?}",
        l.pose_in_odom
    );
    assert_eq!(l.laser_in_robot, Pose2::default());
    // The geometry is learned from that first scan.
    let laser = &robot.spec().laser;
    assert_eq!((laser.beam_count(), laser.fov_rad), (5, 2.0));
    assert_eq!((laser.range_min_m, laser.range_max_m), (0.1, 10.0));
}

#[test]
fn a_scan_waits_for_odometry_after_its_stamp() {
    let (mut robot, tx) = robot();
    // Robot clock = driver clock + 1000 - a; the scan "arrives" 5 s ahead of the driver
    // clock, so its hold cannot run out during the test.
    let a = robot.now_s();
    tx.send(odom(1004.8, 0.0, a + 4.8)).unwrap();
    tx.send(scan(1005.0, a + 5.0)).unwrap();
    assert!(!poll(&mut robot)
        .iter()
        .any(|f| matches!(f, SensorFrame::Laser(_))));
    assert_eq!(robot.pending.len(), 1);
    tx.send(odom(1005.2, 1.0, a + 5.2)).unwrap();
    let frames = poll(&mut robot);
    let SensorFrame::Laser(l) = &frames[0] else {
        panic!("no scan after the odometry: {frames:?}");
    };
    assert!((l.stamp_s - (a + 5.0)).abs() < 1e-9);
    assert!((l.pose_in_odom.x - 0.5).abs() < 1e-9);
}

#[test]
fn a_scan_past_its_hold_takes_the_newest_pose_and_without_odometry_is_dropped() {
    let (mut robot, tx) = robot();
    // Arrived long ago (negative driver time): held out at once.
    tx.send(scan(1000.0, -10.0)).unwrap();
    assert!(poll(&mut robot).is_empty());
    assert!(robot.pending.is_empty());
    tx.send(odom(2000.0, 3.0, -9.0)).unwrap();
    tx.send(scan(2000.5, -8.0)).unwrap();
    let frames = poll(&mut robot);
    let SensorFrame::Laser(l) = frames.last().unwrap() else {
        panic!("no scan: {frames:?}");
    };
    assert_eq!(l.pose_in_odom.x, 3.0);
}

#[test]
fn commands_are_clamped_into_the_mailbox() {
    let (mut robot, _tx) = robot();
    let fast = crate::types::VelocityCommand {
        linear_m_s: -3.0,
        angular_rad_s: 0.2,
    };
    robot.send(&ActuatorCommand::Velocity(fast)).unwrap();
    let (base, _) = lock(&robot.mailbox).base.take().unwrap();
    let clamped = crate::types::VelocityCommand {
        linear_m_s: -0.4,
        angular_rad_s: 0.2,
    };
    assert_eq!(base, BaseCommand::Velocity(clamped));
    // No head: a pan is ignored, and the spec has no pan range.
    robot.send(&ActuatorCommand::Pan { pan_rad: 1.0 }).unwrap();
    assert_eq!(lock(&robot.mailbox).pan_rad, None);
    assert_eq!(
        robot.spec().camera.pan_min_rad,
        robot.spec().camera.pan_max_rad
    );
    assert!(!robot.health().is_ok());
}

#[test]
fn rosbridge_scan_after_an_odometry_dropout_is_not_placed_at_a_stale_pose() {
    let (mut robot, tx) = robot();
    // Arrivals long ago (negative driver time), so every scan's hold has run out.
    tx.send(odom(2000.0, 3.0, -20.0)).unwrap();
    // Odometry silent for 2 s: the newest pose is far older than the scan.
    tx.send(scan(2002.0, -18.0)).unwrap();
    let frames = poll(&mut robot);
    assert!(
        !frames.iter().any(|f| matches!(f, SensorFrame::Laser(_))),
        "a scan placed at a pose 2 s old: {frames:?}"
    );
    assert!(robot.pending.is_empty(), "dropped, not kept waiting");
    // Odometry back: the next scan is placed again.
    tx.send(odom(2003.0, 5.0, -17.0)).unwrap();
    tx.send(scan(2003.1, -16.9)).unwrap();
    let frames = poll(&mut robot);
    let Some(SensorFrame::Laser(l)) = frames.last() else {
        panic!("no scan once odometry is back: {frames:?}");
    };
    assert_eq!(l.pose_in_odom.x, 5.0);
}

/// A scan whose beams ahead came as `null` (rosbridge's NaN, +Inf and -Inf alike, see
/// `messages_tests::null_range_from_rosbridge_never_clears_free_space`): the command being
/// repeated loses its forward speed at once, and the scan topic says why.
#[test]
fn null_ranges_ahead_stop_the_forward_command_already_sent() {
    let (mut robot, tx) = robot();
    let v = VelocityCommand {
        linear_m_s: 0.3,
        angular_rad_s: 0.2,
    };
    robot.send(&ActuatorCommand::Velocity(v)).unwrap();
    let mail = |robot: &RosbridgeRobot| lock(&robot.mailbox).base.map(|(b, _)| b);
    assert_eq!(mail(&robot), Some(BaseCommand::Velocity(v)));
    let Inbound::Scan {
        mut scan,
        laser_in_robot,
        arrival_s,
    } = scan(10.0, 0.1)
    else {
        unreachable!()
    };
    // Beams at -1, -0.5, 0, 0.5, 1 rad: the three within ±45° unknown.
    scan.ranges_m = vec![1.0, f32::NAN, f32::NAN, f32::NAN, 1.0];
    tx.send(Inbound::Scan {
        scan,
        laser_in_robot,
        arrival_s,
    })
    .unwrap();
    poll(&mut robot);
    let stopped = VelocityCommand {
        linear_m_s: 0.0,
        ..v
    };
    assert_eq!(mail(&robot), Some(BaseCommand::Velocity(stopped)));
    // A new command is limited the same way until a clear scan comes.
    robot.send(&ActuatorCommand::Velocity(v)).unwrap();
    assert_eq!(mail(&robot), Some(BaseCommand::Velocity(stopped)));
    let health = robot.health();
    let scan_topic = health.devices.iter().find(|d| d.device == "laser").unwrap();
    let note = scan_topic.last_error.as_deref().unwrap_or_default();
    assert!(note.contains("3 of 3 readings ahead unknown"), "{note}");
}
