//! The laser model: beams from -fov/2 to +fov/2 ray cast against the scene, Gaussian range
//! noise, no return (infinity) beyond the maximum range.

use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use super::scene::Scene;
use crate::spec::LaserSpec;
use crate::types::{LaserScan, Pose2};

/// Casts one scan from `robot_pose` (true pose; the scan reports `pose_in_odom`).
pub(crate) fn scan(
    scene: &Scene,
    spec: &LaserSpec,
    robot_pose: Pose2,
    pose_in_odom: Pose2,
    stamp_s: f64,
    noise: &Normal<f64>,
    rng: &mut ChaCha8Rng,
) -> LaserScan {
    let laser = robot_pose.compose(&spec.laser_in_robot);
    let origin = [laser.x, laser.y];
    let angle_min_rad = -spec.fov_rad / 2.0;
    // Only discs that can be within range of this scan are tested per beam.
    let near: Vec<usize> = scene
        .discs()
        .iter()
        .enumerate()
        .filter(|(_, d)| {
            let dist = (d.center[0] - origin[0]).hypot(d.center[1] - origin[1]);
            dist - d.radius_m <= spec.range_max_m
        })
        .map(|(i, _)| i)
        .collect();
    // Beam directions by rotating the first one, instead of a sin/cos per beam.
    let first = laser.theta + angle_min_rad;
    let (step_sin, step_cos) = spec.angle_increment_rad.sin_cos();
    let mut dir = [first.cos(), first.sin()];
    let ranges_m = (0..spec.beam_count())
        .map(|_| {
            let d = dir;
            dir = [
                d[0] * step_cos - d[1] * step_sin,
                d[0] * step_sin + d[1] * step_cos,
            ];
            match scene.cast_ray(origin, d, spec.range_max_m, &near) {
                Some(t) => {
                    let noisy = t + noise.sample(rng);
                    noisy.max(spec.range_min_m) as f32
                }
                None => f32::INFINITY,
            }
        })
        .collect();
    LaserScan {
        stamp_s,
        pose_in_odom,
        laser_in_robot: spec.laser_in_robot,
        angle_min_rad,
        angle_increment_rad: spec.angle_increment_rad,
        range_min_m: spec.range_min_m,
        range_max_m: spec.range_max_m,
        ranges_m,
    }
}
