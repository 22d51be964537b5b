//! The matcher on hand-made rooms: scans ray-cast against wall segments, a map built from
//! scans at known poses, then scans from elsewhere matched from a wrong prior.

use drivers::{LaserScan, Pose2};

use super::*;
use crate::map::grid::{Occupancy, OccupancyParams};

/// A prior that says little (the tests place it off on purpose): 0.2 m and 0.1 rad.
const LOOSE_PRIOR: [f64; 2] = [0.2, 0.1];

type Segment = [[f64; 2]; 2];

/// Distance from `origin` along `angle` to the nearest segment, if within `max_m`.
fn cast(segments: &[Segment], origin: [f64; 2], angle: f64, max_m: f64) -> Option<f64> {
    let (dx, dy) = (angle.cos(), angle.sin());
    let mut best: Option<f64> = None;
    for [a, b] in segments {
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let denom = dx * ey - dy * ex;
        if denom.abs() < 1e-12 {
            continue;
        }
        let (ax, ay) = (a[0] - origin[0], a[1] - origin[1]);
        let t = (ax * ey - ay * ex) / denom;
        let u = (ax * dy - ay * dx) / denom;
        if t > 0.0 && (0.0..=1.0).contains(&u) && t < max_m && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

/// A 360-beam, 270-degree scan from `pose`, exact ranges.
fn scan_at(segments: &[Segment], pose: &Pose2) -> LaserScan {
    let (fov, beams) = (270f64.to_radians(), 361);
    let increment = fov / (beams - 1) as f64;
    let angle_min = -fov / 2.0;
    let ranges = (0..beams)
        .map(|i| {
            let a = pose.theta + angle_min + increment * i as f64;
            cast(segments, [pose.x, pose.y], a, 8.0).map_or(f32::INFINITY, |r| r as f32)
        })
        .collect();
    LaserScan {
        stamp_s: 0.0,
        pose_in_odom: *pose,
        laser_in_robot: Pose2::default(),
        angle_min_rad: angle_min,
        angle_increment_rad: increment,
        range_min_m: 0.05,
        range_max_m: 8.0,
        ranges_m: ranges,
    }
}

fn polyline(points: &[[f64; 2]]) -> Vec<Segment> {
    points.windows(2).map(|w| [w[0], w[1]]).collect()
}

/// A 6 x 4 m room with a 1 x 0.6 m cabinet and an alcove: corners in every direction.
fn room() -> Vec<Segment> {
    let mut s = polyline(&[
        [0.0, 0.0],
        [6.0, 0.0],
        [6.0, 2.5],
        [6.8, 2.5],
        [6.8, 4.0],
        [0.0, 4.0],
        [0.0, 0.0],
    ]);
    s.extend(polyline(&[
        [1.0, 2.8],
        [2.0, 2.8],
        [2.0, 3.4],
        [1.0, 3.4],
        [1.0, 2.8],
    ]));
    s
}

fn map_of(segments: &[Segment], poses: &[Pose2]) -> OccupancyGrid {
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    for pose in poses {
        for _ in 0..3 {
            grid.integrate_scan(&scan_at(segments, pose), pose).unwrap();
        }
    }
    grid
}

#[test]
fn a_known_offset_between_two_scans_of_a_room_is_recovered() {
    let segments = room();
    let grid = map_of(&segments, &[Pose2::new(3.0, 1.5, 0.3)]);
    let params = LocalizationParams::default();
    let mut matcher = ScanMatcher::default();
    let truth = Pose2::new(3.4, 1.8, 0.45);
    let scan = scan_at(&segments, &truth);
    // Odometry is off by 0.12 m, -0.09 m and 0.08 rad.
    let prior = Pose2::new(truth.x + 0.12, truth.y - 0.09, truth.theta + 0.08);
    let m = matcher
        .match_scan(&params, &grid, &scan, &prior, LOOSE_PRIOR)
        .expect("the room constrains every direction");
    let error_m = m.pose.distance_to(&truth);
    let error_rad = drivers::wrap_angle(m.pose.theta - truth.theta).abs();
    // Within about half a cell and a degree: the map's walls are quantised to its 0.05 m
    // cells, and the refinement's pull toward odometry (weak, but this prior is far off)
    // keeps a little of the prior's error.
    assert!(error_m < 0.03, "position error {error_m} m ({:?})", m.pose);
    assert!(error_rad < 0.02, "heading error {error_rad} rad");
    assert!(m.hit_fraction > 0.9, "{}", m.hit_fraction);
    // The covariance is small, and consistent with the error at about 3 sigma.
    let sxy = m.covariance[(0, 0)].max(m.covariance[(1, 1)]).sqrt();
    assert!(sxy < 0.05, "sigma {sxy}");
    assert!(error_m < 3.0 * sxy * std::f64::consts::SQRT_2 + 0.01);
}

/// A hand-drawn map: occupied cell rows `rows.start` and `rows.end` from x cell -400 to 400,
/// free between them, closed at x cell `end_x` if given.
fn drawn_corridor(rows: std::ops::Range<i64>, end_x: Option<i64>) -> OccupancyGrid {
    let geometry = crate::map::geometry::GridGeometry {
        resolution_m: 0.05,
        origin: [-400, -2],
        width: 801,
        height: 46,
    };
    let states = (0..geometry.len())
        .map(|i| {
            let [x, y] = geometry.cell_at(i);
            if y == rows.start || y == rows.end || end_x == Some(x) {
                Occupancy::Occupied
            } else if y > rows.start && y < rows.end && end_x.is_none_or(|e| x < e) {
                Occupancy::Free
            } else {
                Occupancy::Unknown
            }
        })
        .collect::<Vec<_>>();
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    grid.set_from_states(&geometry, &states);
    grid
}

#[test]
fn a_featureless_corridor_is_ambiguous_along_its_axis() {
    // Walls at y = 0.012 and 2.012 (cell rows 0 and 40), 40 m long: the scan (8 m range)
    // never sees an end.
    let segments = vec![
        [[-20.0, 0.012], [20.0, 0.012]],
        [[-20.0, 2.012], [20.0, 2.012]],
    ];
    let grid = drawn_corridor(0..40, None);
    let params = LocalizationParams::default();
    let mut matcher = ScanMatcher::default();
    let truth = Pose2::new(0.5, 1.0, 0.0);
    let scan = scan_at(&segments, &truth);
    let prior = Pose2::new(0.6, 1.05, 0.02);
    match matcher.match_scan(&params, &grid, &scan, &prior, LOOSE_PRIOR) {
        Err(MatchFailure::Ambiguous { axis, ratio }) => {
            assert!(axis[0].abs() > 0.95, "axis {axis:?}");
            assert!(ratio > params.max_anisotropy);
        }
        other => panic!("expected ambiguous along x, got {other:?}"),
    }
    // Across the corridor and in heading the optimiser still found the truth.
    let refined = matcher.last_refined().expect("refined");
    assert!((refined.y - truth.y).abs() < 0.03, "{refined:?}");
    assert!(refined.theta.abs() < 0.01, "{refined:?}");
}

#[test]
fn a_scan_of_somewhere_else_is_a_failed_match() {
    let segments = room();
    let grid = map_of(&segments, &[Pose2::new(3.0, 1.5, 0.3)]);
    let params = LocalizationParams::default();
    let mut matcher = ScanMatcher::default();
    // A scan of somewhere else (a corridor) placed in the room.
    let elsewhere = vec![[[-50.0, 3.0], [50.0, 3.0]], [[-50.0, -3.0], [50.0, -3.0]]];
    let mut scan = scan_at(&elsewhere, &Pose2::new(0.0, 0.0, 0.7));
    scan.pose_in_odom = Pose2::new(3.0, 1.5, 0.3);
    let result = matcher.match_scan(&params, &grid, &scan, &scan.pose_in_odom, LOOSE_PRIOR);
    assert!(result.is_err(), "{result:?}");
    // Too few beams with a return.
    let mut empty = scan_at(&segments, &Pose2::new(3.0, 1.5, 0.3));
    empty
        .ranges_m
        .iter_mut()
        .skip(10)
        .for_each(|r| *r = f32::INFINITY);
    assert!(matches!(
        matcher.match_scan(
            &params,
            &grid,
            &empty,
            &Pose2::new(3.0, 1.5, 0.3),
            LOOSE_PRIOR
        ),
        Err(MatchFailure::TooFewPoints { .. })
    ));
}

#[test]
fn the_localizer_corrects_drift_and_records_failures_once_per_run() {
    let segments = room();
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    // The robot drives along x; odometry overestimates distance by 5 % and turns 0.01 rad
    // per step too many: far worse odometry than the default model, so the localiser is told
    // (its prior would otherwise hold the heading near odometry's).
    let mut localizer = Localizer::new(LocalizationParams {
        odometry_translation_sigma_per_sqrt_m: 0.02,
        odometry_rotation_sigma_per_sqrt_rad: 0.07,
        ..LocalizationParams::default()
    });
    let mut odom = Pose2::new(2.0, 1.5, 0.0);
    let mut truth = odom;
    for k in 0..30 {
        let true_step = Pose2::new(0.05, 0.0, 0.01);
        let odom_step = Pose2::new(0.0525, 0.0, 0.02);
        if k > 0 {
            truth = truth.compose(&true_step);
            odom = odom.compose(&odom_step);
        }
        let mut scan = scan_at(&segments, &truth);
        scan.pose_in_odom = odom;
        scan.stamp_s = k as f64 * 0.1;
        let pose = localizer.localize(&scan, &grid);
        grid.integrate_scan(&scan, &pose).unwrap();
    }
    let estimate = localizer.pose_in_map(&odom);
    assert!(
        estimate.distance_to(&truth) < 0.05,
        "{estimate:?} vs {truth:?}"
    );
    let heading_error = drivers::wrap_angle(estimate.theta - truth.theta).abs();
    assert!(heading_error < 0.01, "heading error {heading_error}");
    assert!(odom.distance_to(&truth) > 0.2, "the test should drift");
    assert!(drivers::wrap_angle(odom.theta - truth.theta).abs() > 0.25);
    let stats = localizer.stats();
    assert_eq!(stats.scans, 30);
    assert_eq!(stats.matched, 29);
    // Three scans with no returns: one failed run, one event, the correction kept.
    let before = localizer.map_from_odom();
    for k in 0..3 {
        let mut scan = scan_at(&segments, &truth);
        scan.ranges_m.iter_mut().for_each(|r| *r = f32::INFINITY);
        scan.pose_in_odom = odom;
        scan.stamp_s = 3.0 + k as f64 * 0.1;
        localizer.localize(&scan, &grid);
    }
    assert_eq!(localizer.map_from_odom(), before);
    assert_eq!(localizer.stats().failed, 3);
    assert_eq!(localizer.events().len(), 1);
    assert_eq!(localizer.events()[0].scans, 3);
    assert!((localizer.events()[0].t_s - 3.0).abs() < 1e-9);
}

#[test]
fn the_localizer_learns_a_long_odometry_in_a_room_and_not_with_the_calibration_off() {
    let segments = room();
    let run = |prior_sigma: f64| {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let mut localizer = Localizer::new(LocalizationParams {
            odometry_scale_prior_sigma: prior_sigma,
            ..LocalizationParams::default()
        });
        // Back and forth along the room's length, a match every 0.3 m (the engine's motion
        // filter); odometry says 1.02 m per metre.
        let (mut truth, mut odom) = (Pose2::new(1.0, 1.5, 0.0), Pose2::new(1.0, 1.5, 0.0));
        for k in 0..200 {
            let forward = (k / 12) % 2 == 0;
            let true_step = Pose2::new(if forward { 0.3 } else { -0.3 }, 0.0, 0.0);
            if k > 0 {
                truth = truth.compose(&true_step);
                odom = odom.compose(&Pose2::new(true_step.x * 1.02, 0.0, 0.0));
            }
            let mut scan = scan_at(&segments, &truth);
            scan.pose_in_odom = odom;
            scan.stamp_s = k as f64 * 0.1;
            let pose = localizer.localize(&scan, &grid);
            if k < 3 {
                grid.integrate_scan(&scan, &pose).unwrap();
            }
        }
        localizer.odometry_scale()
    };
    let learned = run(0.01);
    assert!((learned - 1.0 / 1.02).abs() < 0.004, "{learned}");
    assert_eq!(run(0.0), 1.0);
}

#[test]
fn odometry_mode_never_corrects_and_the_covariance_grows() {
    let segments = room();
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    let params = LocalizationParams {
        mode: LocalizationMode::Odometry,
        ..LocalizationParams::default()
    };
    let mut localizer = Localizer::new(params);
    let mut odom = Pose2::new(2.0, 1.5, 0.0);
    let mut last_trace = 0.0;
    for k in 0..10 {
        if k > 0 {
            odom = odom.compose(&Pose2::new(0.1, 0.0, 0.05));
        }
        let mut scan = scan_at(&segments, &odom);
        scan.pose_in_odom = Pose2::new(odom.x + 0.1, odom.y, odom.theta);
        let pose = localizer.localize(&scan, &grid);
        assert_eq!(pose, localizer.pose_in_map(&scan.pose_in_odom));
        grid.integrate_scan(&scan, &pose).unwrap();
        let trace = localizer.covariance().trace();
        assert!(trace >= last_trace);
        last_trace = trace;
    }
    assert_eq!(localizer.map_from_odom(), Pose2::default());
    assert!(last_trace > 0.0);
    assert_eq!(localizer.stats().matched, 0);
}

#[test]
fn params_are_checked() {
    assert!(LocalizationParams::default().validate().is_ok());
    let bad = LocalizationParams {
        search_xy_m: f64::NAN,
        ..LocalizationParams::default()
    };
    assert!(bad.validate().unwrap_err().contains("search_xy_m"));
    let bad = LocalizationParams {
        min_hit_fraction: 1.5,
        ..LocalizationParams::default()
    };
    assert!(bad.validate().unwrap_err().contains("min_hit_fraction"));
    let bad = LocalizationParams {
        match_turn_rad: -0.1,
        ..LocalizationParams::default()
    };
    assert!(bad.validate().unwrap_err().contains("match_turn_rad"));
    assert_eq!(
        LocalizationMode::parse("odometry"),
        Some(LocalizationMode::Odometry)
    );
    assert_eq!(
        LocalizationMode::parse("slam"),
        Some(LocalizationMode::Slam)
    );
    assert_eq!(LocalizationMode::parse("gmapping"), None);
}
