//! A range the driver could not measure reaches the engine as NaN (rosbridge's `null`, a SICK
//! 0, a value below the scanner's minimum; see drivers/src/scan_guard.rs): it must never
//! clear cells, where a no-return (+inf) beam clears up to the range maximum. Issue 20: an
//! obstacle too close to measure came as `null`, was read as +inf and became free space.

// Test helpers may unwrap: a panic there is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use drivers::{LaserScan, Pose2};
use engine::map::grid::{OccupancyGrid, OccupancyParams};

fn scan(range_m: f32) -> LaserScan {
    LaserScan {
        stamp_s: 0.0,
        pose_in_odom: Pose2::default(),
        laser_in_robot: Pose2::default(),
        angle_min_rad: -1.0,
        angle_increment_rad: 0.01,
        range_min_m: 0.05,
        range_max_m: 5.0,
        ranges_m: vec![range_m; 201],
    }
}

fn free_cells(range_m: f32) -> usize {
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    grid.integrate_scan(&scan(range_m), &Pose2::default())
        .unwrap();
    grid.counts().0
}

#[test]
fn null_range_from_rosbridge_never_clears_free_space() {
    // The contrast that makes the test mean something: +inf does clear.
    assert!(free_cells(f32::INFINITY) > 100);
    assert_eq!(free_cells(f32::NAN), 0, "an unknown range cleared cells");
    // Below range_min (too close to measure) is no information either.
    assert_eq!(free_cells(0.01), 0);
}
