//! The unknown-readings rule: expected values follow from the rule's constants, the inputs
//! are what rosbridge (`null` → NaN) and a SICK scanner (0 → NaN) deliver.

use std::f64::consts::PI;

use super::*;
use crate::types::Pose2;

/// 181 beams over ±90° at 1°, all at 2 m, with `unknown` beams straddling straight ahead
/// NaN.
fn scan(unknown_ahead: usize) -> LaserScan {
    let mut ranges_m = vec![2.0f32; 181];
    let first = 90 - unknown_ahead / 2;
    for r in &mut ranges_m[first..first + unknown_ahead] {
        *r = f32::NAN;
    }
    LaserScan {
        stamp_s: 0.0,
        pose_in_odom: Pose2::default(),
        laser_in_robot: Pose2::default(),
        angle_min_rad: -PI / 2.0,
        angle_increment_rad: 1f64.to_radians(),
        range_min_m: 0.05,
        range_max_m: 10.0,
        ranges_m,
    }
}

fn v(linear_m_s: f64, angular_rad_s: f64) -> VelocityCommand {
    VelocityCommand {
        linear_m_s,
        angular_rad_s,
    }
}

/// rosbridge sent `null` for every beam of an obstacle closer than the scanner's minimum:
/// the robot drove on into it.
#[test]
fn many_unknown_readings_ahead_stop_forward_motion() {
    let mut g = ScanGuard::default();
    // The sector ahead is ±45°: 91 beams; 60 unknown is over half.
    let change = g.observe(&scan(60)).expect("the factor changed");
    assert_eq!((change.beams, change.unknown, change.factor), (91, 60, 0.0));
    assert_eq!(g.limit(v(0.4, 0.3)), v(0.0, 0.3), "turning stays allowed");
    assert_eq!(
        g.limit(v(-0.2, 0.0)),
        v(-0.2, 0.0),
        "backing away stays allowed"
    );
    assert_eq!(g.limit(VelocityCommand::STOP), VelocityCommand::STOP);
    assert!(
        change.describe().contains("60 of 91"),
        "{}",
        change.describe()
    );
}

#[test]
fn some_unknown_readings_ahead_halve_the_speed_and_few_leave_it() {
    let mut g = ScanGuard::default();
    // 30 of 91 (33 %): slowed.
    assert_eq!(g.observe(&scan(30)).map(|a| a.factor), Some(SLOW_FACTOR));
    assert_eq!(g.limit(v(0.4, 0.1)), v(0.2, 0.1));
    // The same again: no change to report.
    assert_eq!(g.observe(&scan(30)), None);
    // 10 of 91 (11 %): full speed, and that is reported.
    assert_eq!(g.observe(&scan(10)).map(|a| a.factor), Some(1.0));
    assert_eq!(g.limit(v(0.4, 0.1)), v(0.4, 0.1));
}

#[test]
fn unknown_readings_beside_or_behind_the_robot_do_not_slow_it() {
    let mut g = ScanGuard::default();
    let mut s = scan(0);
    // Every beam outside ±45° unknown (90 of 181): none ahead.
    for (i, r) in s.ranges_m.iter_mut().enumerate() {
        if !(45..=135).contains(&i) {
            *r = f32::NAN;
        }
    }
    assert_eq!(g.observe(&s), None);
    assert_eq!(g.limit(v(0.4, 0.0)), v(0.4, 0.0));
    // The same scanner mounted looking left: its unknown right-hand beams are now the
    // robot's front (the sector is judged in the robot frame).
    s.laser_in_robot.theta = PI / 2.0;
    assert_eq!(g.observe(&s).map(|a| a.factor), Some(0.0));
}

/// A `+inf` range is a beam that saw nothing up to its maximum (known free space); only NaN
/// is unknown.
#[test]
fn no_echo_as_infinity_is_not_unknown() {
    let mut g = ScanGuard::default();
    let mut s = scan(0);
    s.ranges_m.fill(f32::INFINITY);
    assert_eq!(g.observe(&s), None);
    assert_eq!(g.ahead().unknown, 0);
}

#[test]
fn a_scan_with_no_beam_ahead_or_nan_angles_never_panics_or_stops() {
    let mut g = ScanGuard::default();
    assert_eq!(
        g.observe_beams(f64::NAN, f64::NAN, 0.0, &[f32::NAN; 10]),
        None
    );
    assert_eq!(g.observe_beams(0.0, 0.0, 0.0, &[]), None);
    assert_eq!(g.limit(v(0.3, 0.0)), v(0.3, 0.0));
}
