//! The replay with loop closure: every scan through `engine::slam::Slam`, then every scan's
//! final pose from the optimised graph, and the map built again at those poses.

use std::time::Instant;

use drivers::Pose2;
use engine::localization::LocalizationMode;
use engine::map::grid::{OccupancyGrid, OccupancyParams};
use engine::slam::{Slam, SlamParams, SlamStats};

use super::carmen::LogScan;

/// What the SLAM replay gives.
#[derive(Debug, Clone)]
pub struct SlamReplayed {
    /// Each scan's pose in the map after the last optimisation.
    pub final_poses: Vec<Pose2>,
    /// Each scan's pose as the SLAM gave it online (before later closures).
    pub online_poses: Vec<Pose2>,
    pub grid: OccupancyGrid,
    pub stats: SlamStats,
    pub rejected_scans: u64,
    /// Mean wall-clock time of one scan through the SLAM, loop search and optimisation
    /// included, milliseconds.
    pub scan_ms_mean: f64,
    /// The longest one scan took, milliseconds.
    pub scan_ms_max: f64,
    /// Matched metres per odometry metre, as local SLAM calibrated it by the end.
    pub odometry_scale: f64,
}

pub fn replay_slam(scans: &[LogScan], odometry: &[Pose2], params: SlamParams) -> SlamReplayed {
    let mut slam = Slam::new(
        params,
        super::replay_params(LocalizationMode::ScanMatching),
        OccupancyParams::default(),
    );
    let mut steps = Vec::with_capacity(scans.len());
    let mut laser = Vec::with_capacity(scans.len());
    let (mut total_s, mut max_s) = (0.0_f64, 0.0_f64);
    for (log, odom) in scans.iter().zip(odometry) {
        let scan = super::laser_scan(log, *odom);
        let t0 = Instant::now();
        let step = slam.add_scan(&scan);
        let dt = t0.elapsed().as_secs_f64();
        total_s += dt;
        max_s = max_s.max(dt);
        steps.push(step);
        laser.push(scan);
    }
    slam.flush();
    let final_poses: Vec<Pose2> = steps.iter().map(|s| slam.pose_in_map(s)).collect();
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    let mut rejected_scans = 0;
    for (scan, pose) in laser.iter().zip(&final_poses) {
        if grid.integrate_scan(scan, pose).is_err() {
            rejected_scans += 1;
        }
    }
    SlamReplayed {
        online_poses: steps.iter().map(|s| s.pose_in_map).collect(),
        final_poses,
        grid,
        stats: slam.stats(),
        rejected_scans,
        scan_ms_mean: 1e3 * total_s / scans.len().max(1) as f64,
        scan_ms_max: 1e3 * max_s,
        odometry_scale: slam.localizer().odometry_scale(),
    }
}
