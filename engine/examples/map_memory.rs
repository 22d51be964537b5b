//! Resident memory of the whole process with the engine holding a 100 m x 100 m map and one
//! decision's layers on it (cell flags, costmap, travel distances, region distances):
//! `cargo run --release -p engine --example map_memory`. Scans from the middle of a square
//! room of that size, whose walls the laser reaches (a range of 80 m here, so that a few
//! scans map the whole room), then a decision; prints VmHWM and VmRSS from /proc/self/status
//! (Linux).

// An example: a failed expectation is a failed run.
#![allow(clippy::expect_used)]

use drivers::{LaserScan, Odometry, Pose2, RobotSpec, SensorFrame};
use engine::{Engine, EngineConfig};

/// The room's side.
const SIDE_M: f64 = 100.0;

fn main() {
    let before = status_kib();
    let mut spec = RobotSpec::default();
    spec.laser.range_max_m = 80.0;
    spec.laser.fov_rad = std::f64::consts::TAU - 1e-3;
    spec.laser.angle_increment_rad = 0.0005;
    let mut config = EngineConfig::default();
    config.occupancy.max_mapping_range_m = 80.0;
    let mut engine = Engine::new(config, spec.clone()).expect("a valid configuration");
    let centre = Pose2::new(SIDE_M / 2.0, SIDE_M / 2.0, 0.0);
    let beams = (spec.laser.fov_rad / spec.laser.angle_increment_rad) as usize;
    let angle_min = -spec.laser.fov_rad / 2.0;
    // Ranges to the square's walls from its centre.
    let ranges_m: Vec<f32> = (0..beams)
        .map(|i| {
            let a = angle_min + i as f64 * spec.laser.angle_increment_rad;
            let half = SIDE_M / 2.0 - 0.01;
            (half / a.cos().abs().max(a.sin().abs())) as f32
        })
        .collect();
    for k in 0..3 {
        let t = f64::from(k) * 0.1;
        engine.handle(&SensorFrame::Odometry(Odometry {
            stamp_s: t,
            pose: centre,
            linear_m_s: 0.0,
            angular_rad_s: 0.0,
        }));
        engine.handle(&SensorFrame::Laser(LaserScan {
            stamp_s: t + 0.05,
            pose_in_odom: centre,
            laser_in_robot: Pose2::default(),
            angle_min_rad: angle_min,
            angle_increment_rad: spec.laser.angle_increment_rad,
            range_min_m: spec.laser.range_min_m,
            range_max_m: spec.laser.range_max_m,
            ranges_m: ranges_m.clone(),
        }));
    }
    let g = *engine.grid().geometry();
    let (free, occupied) = engine.grid().counts();
    let decided = engine.decide_once();
    let after = status_kib();
    println!(
        "grid {} x {} cells ({:.0} x {:.0} m), {free} free, {occupied} occupied; decided: {}",
        g.width,
        g.height,
        g.width as f64 * g.resolution_m,
        g.height as f64 * g.resolution_m,
        decided.is_some()
    );
    println!(
        "resident before: {} MiB; after the decision: VmRSS {} MiB, VmHWM (peak) {} MiB",
        before.1 / 1024,
        after.1 / 1024,
        after.0 / 1024
    );
}

/// (VmHWM, VmRSS) in KiB; zeros where /proc is not there.
fn status_kib() -> (u64, u64) {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let field = |name: &str| {
        status
            .lines()
            .find_map(|l| l.strip_prefix(name))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap_or(0)
    };
    (field("VmHWM:"), field("VmRSS:"))
}
