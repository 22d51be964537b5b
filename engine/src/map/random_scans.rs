//! Random scan integrations for the tests that compare incremental layers against a full
//! rebuild: deterministic (seeded), with hits and misses disagreeing so that walls appear and
//! vanish, footprints cleared and trodden, and now and then a growth of the grid.

use drivers::{LaserScan, Pose2};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::map::grid::OccupancyGrid;

/// Changes `grid` in `steps` batches, calling `after(grid, step, rng)` after each.
pub fn integrate_random_scans(
    grid: &mut OccupancyGrid,
    seed: u64,
    steps: usize,
    mut after: impl FnMut(&OccupancyGrid, usize, &mut ChaCha8Rng),
) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let covered = |grid: &mut OccupancyGrid, side_m: f64| {
        grid.ensure_covers(
            nalgebra::Point2::new(-side_m, -side_m),
            nalgebra::Point2::new(side_m, side_m),
        )
        .expect("a small grid");
    };
    covered(grid, 4.0);
    for step in 0..steps {
        if step == steps / 2 {
            // The grid grows: the derived layers must rebuild.
            covered(grid, 5.0);
        }
        let pose = Pose2::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.2..3.2),
        );
        if rng.random_bool(0.2) {
            grid.clear_footprint(pose.position(), 0.25)
                .expect("inside the grid");
        }
        let beams = rng.random_range(5..40);
        let ranges_m = (0..beams)
            .map(|_| {
                if rng.random_bool(0.2) {
                    f32::INFINITY
                } else {
                    rng.random_range(0.2..1.5)
                }
            })
            .collect();
        let scan = LaserScan {
            stamp_s: step as f64,
            pose_in_odom: pose,
            laser_in_robot: Pose2::default(),
            angle_min_rad: -1.0,
            angle_increment_rad: 2.0 / beams as f64,
            range_min_m: 0.05,
            range_max_m: 1.5,
            ranges_m,
        };
        // The scans are short: they stay inside the grid, changing a window of it.
        grid.integrate_scan(&scan, &pose).expect("inside the grid");
        // The robot went there (a jump when far from the last pose, a stretch when near).
        grid.tread(pose.position());
        after(grid, step, &mut rng);
    }
}
