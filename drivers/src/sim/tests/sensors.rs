//! Laser, camera and odometry frames.

use super::{drain, drive, room, run_for, scans, sim};
use crate::{ActuatorCommand, Pose2, RobotDriver, SensorFrame, SimConfig, Simulator, World};

/// Index of the beam pointing along the robot's heading, with the default 361 beams.
const FORWARD: usize = 180;

#[test]
fn beams_hit_known_walls() {
    let mut s = sim(room(10.0, 4.0, "", Pose2::new(5.0, 2.0, 0.0)));
    let frames = drain(&mut s);
    let scan = scans(&frames)[0];
    assert_eq!(scan.ranges_m.len(), 361);
    assert_eq!(scan.stamp_s, 0.0);
    assert!((scan.angle_min_rad + std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    let near = |i: usize, want: f64| {
        let r = f64::from(scan.ranges_m[i]);
        assert!((r - want).abs() < 0.05, "beam {i}: {r} vs {want}");
    };
    // The walls are 0.1 m thick (the default), centred on the room's outline: the beams end
    // on their near faces, 0.05 m short of it.
    near(FORWARD, 4.95);
    near(0, 1.95);
    near(360, 1.95);
    // 45 degrees left: the top wall's face 1.95 m up, 1.95 * sqrt(2) m away.
    near(270, 1.95 * std::f64::consts::SQRT_2);
}

#[test]
fn an_object_blocks_the_beam() {
    let obj = r#"{"label": "box", "x": 7.0, "y": 2.0, "radius": 0.3}"#;
    let mut s = sim(room(10.0, 4.0, obj, Pose2::new(5.0, 2.0, 0.0)));
    let frames = drain(&mut s);
    let r = f64::from(scans(&frames)[0].ranges_m[FORWARD]);
    assert!((r - 1.7).abs() < 0.05, "{r}");
}

#[test]
fn no_return_beyond_max_range() {
    let mut s = sim(room(20.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0)));
    let frames = drain(&mut s);
    let scan = scans(&frames)[0];
    assert_eq!(scan.ranges_m[FORWARD], f32::INFINITY);
    assert!(scan.ranges_m[0].is_finite());
}

#[test]
fn noise_has_the_configured_spread() {
    let mut s = sim(room(10.0, 4.0, "", Pose2::new(5.0, 2.0, 0.0)));
    run_for(&mut s, 50.0);
    let frames = drain(&mut s);
    let errors: Vec<f64> = scans(&frames)
        .iter()
        .map(|l| f64::from(l.ranges_m[FORWARD]) - 4.95)
        .collect();
    let n = errors.len() as f64;
    let mean = errors.iter().sum::<f64>() / n;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(mean.abs() < 0.003, "mean {mean}");
    assert!((std - 0.01).abs() < 0.002, "std {std}");
}

#[test]
fn frame_schedule() {
    let mut s = sim(room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0)));
    run_for(&mut s, 1.0);
    let frames = drain(&mut s);
    let count = |f: fn(&SensorFrame) -> bool| frames.iter().filter(|x| f(x)).count();
    // t = 0 plus 20 steps: 21 odometry and camera frames, a scan every 0.1 s.
    assert_eq!(count(|f| matches!(f, SensorFrame::Odometry(_))), 21);
    assert_eq!(count(|f| matches!(f, SensorFrame::Camera(_))), 21);
    let stamps: Vec<f64> = scans(&frames).iter().map(|l| l.stamp_s).collect();
    assert_eq!(stamps.len(), 11);
    for (i, t) in stamps.iter().enumerate() {
        assert!((t - 0.1 * i as f64).abs() < 1e-9);
    }
    assert!(frames.windows(2).all(|w| w[0].stamp_s() <= w[1].stamp_s()));
    assert!(drain(&mut s).is_empty());
    assert!((s.now_s() - 1.0).abs() < 1e-12);
}

#[test]
fn exact_odometry_is_the_true_pose() {
    let config = SimConfig {
        odometry: crate::OdometryNoise::EXACT,
        ..SimConfig::default()
    };
    let mut s = Simulator::new(room(6.0, 6.0, "", Pose2::new(2.0, 2.0, 0.0)), config).unwrap();
    drive(&mut s, 0.3, 0.4);
    run_for(&mut s, 3.0);
    let frames = drain(&mut s);
    let Some(SensorFrame::Camera(c)) = frames
        .iter()
        .rev()
        .find(|f| matches!(f, SensorFrame::Camera(_)))
    else {
        panic!("no camera frame");
    };
    assert_eq!(c.pose_in_odom, s.true_pose());
    let odo = frames.iter().rev().find_map(|f| match f {
        SensorFrame::Odometry(o) => Some(*o),
        _ => None,
    });
    assert_eq!(odo.map(|o| o.pose), Some(s.true_pose()));
    assert!(s.distance_travelled_m() > 0.5);
}

#[test]
fn pan_sweep_takes_pi_over_rate() {
    let mut s = sim(room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0)));
    let half_pi = std::f64::consts::FRAC_PI_2;
    s.send(&ActuatorCommand::Pan { pan_rad: -half_pi }).unwrap();
    run_for(&mut s, 2.0);
    assert_eq!(s.pan_rad(), -half_pi);
    // Beyond the head's range: clamped to +90 degrees.
    s.send(&ActuatorCommand::Pan { pan_rad: 5.0 }).unwrap();
    let t0 = s.time_s();
    while s.pan_rad() < half_pi && s.time_s() < t0 + 10.0 {
        s.step();
    }
    let took = s.time_s() - t0;
    let expect = std::f64::consts::PI / s.spec().camera.pan_rate_rad_s;
    assert!(
        (took - expect).abs() <= s.config().dt_s + 1e-9,
        "{took} vs {expect}"
    );
    assert_eq!(s.pan_rad(), half_pi);
    s.send(&ActuatorCommand::Pan { pan_rad: f64::NAN }).unwrap();
    assert_eq!(s.rejected_commands(), 1);
    s.step();
    assert_eq!(s.pan_rad(), half_pi);
}

fn laser_ranges(seed: u64, odometry: crate::OdometryNoise) -> Vec<crate::SensorFrame> {
    let world = World::builtin("pacom").unwrap().unwrap();
    let config = SimConfig {
        seed,
        odometry,
        ..SimConfig::default()
    };
    let mut s = Simulator::new(world, config).unwrap();
    let mut frames = Vec::new();
    for i in 0..200 {
        drive(&mut s, 0.3, if i % 40 < 20 { 0.5 } else { -0.3 });
        if i % 50 == 0 {
            s.send(&ActuatorCommand::Pan { pan_rad: 1.0 }).unwrap();
        }
        s.step();
        s.poll(&mut frames).unwrap();
    }
    frames
}

#[test]
fn same_seed_same_frames_other_seed_other_ranges() {
    let drift = crate::OdometryNoise::default();
    let a = laser_ranges(7, drift);
    let b = laser_ranges(7, drift);
    assert_eq!(a, b);
    let c = laser_ranges(8, drift);
    assert_eq!(a.len(), c.len());
    let (sa, sc) = (scans(&a), scans(&c));
    assert!(sa.iter().zip(&sc).any(|(x, y)| x.ranges_m != y.ranges_m));
    // The drift is seeded too: odometry differs between seeds.
    assert!(sa
        .iter()
        .zip(&sc)
        .any(|(x, y)| x.pose_in_odom != y.pose_in_odom));
    // Without drift only the range noise differs, and the drift has its own stream: turning
    // it off leaves the laser noise as it was.
    let exact = laser_ranges(7, crate::OdometryNoise::EXACT);
    let exact_other = laser_ranges(8, crate::OdometryNoise::EXACT);
    let (se, so) = (scans(&exact), scans(&exact_other));
    assert!(se
        .iter()
        .zip(&so)
        .all(|(x, y)| x.pose_in_odom == y.pose_in_odom));
    assert!(se.iter().zip(&sa).all(|(x, y)| x.ranges_m == y.ranges_m));
}

#[test]
fn default_odometry_drifts_from_the_true_pose_by_a_plausible_amount() {
    let mut s = sim(room(10.0, 10.0, "", Pose2::new(5.0, 5.0, 0.0)));
    // Circles of radius 1 m for 60 s: about 18 m driven.
    drive(&mut s, 0.3, 0.3);
    run_for(&mut s, 60.0);
    let (odom, truth) = (s.pose_in_odom(), s.true_pose());
    let error_m = odom.distance_to(&truth);
    assert!(error_m > 0.005, "odometry should drift, error {error_m}");
    assert!(
        error_m < 2.0,
        "drift of {error_m} m after 18 m is not plausible"
    );
    let frames = drain(&mut s);
    let odo = frames.iter().rev().find_map(|f| match f {
        SensorFrame::Odometry(o) => Some(o.pose),
        _ => None,
    });
    assert_eq!(odo, Some(odom));
}
