//! A scan's hits as points in the robot frame: what the matcher places on the map.

use drivers::LaserScan;

/// The end points of the beams that hit something (finite, within the sensor's range and
/// `max_range_m`), in the robot frame, thinned evenly to at most `max_points`.
pub fn scan_points(scan: &LaserScan, max_range_m: f64, max_points: usize) -> Vec<[f64; 2]> {
    let laser = scan.laser_in_robot;
    let (s, c) = laser.theta.sin_cos();
    let hits: Vec<(usize, f64)> = scan
        .ranges_m
        .iter()
        .enumerate()
        .filter_map(|(i, &r)| {
            let r = r as f64;
            (r.is_finite() && r >= scan.range_min_m && r < scan.range_max_m && r <= max_range_m)
                .then_some((i, r))
        })
        .collect();
    let stride = hits.len().div_ceil(max_points.max(1)).max(1);
    hits.iter()
        .step_by(stride)
        .map(|&(i, r)| {
            let a = scan.beam_angle_rad(i);
            let (lx, ly) = (r * a.cos(), r * a.sin());
            [laser.x + c * lx - s * ly, laser.y + s * lx + c * ly]
        })
        .filter(|p| p[0].is_finite() && p[1].is_finite())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::grid::tests::scan_from;

    #[test]
    fn only_hits_are_kept_and_thinned() {
        let mut ranges = vec![1.0f32; 100];
        ranges[3] = f32::INFINITY;
        ranges[4] = f32::NAN;
        ranges[5] = 0.01;
        ranges[6] = 9.0;
        let scan = scan_from(0.0, 0.01, ranges);
        assert_eq!(scan_points(&scan, 20.0, 1000).len(), 96);
        let thin = scan_points(&scan, 20.0, 48);
        assert_eq!(thin.len(), 48);
        assert!((thin[0][0] - 1.0).abs() < 1e-9 && thin[0][1].abs() < 1e-9);
        assert!(scan_points(&scan, 0.5, 1000).is_empty());
    }
}
