//! Coverage against distance travelled, averaged over seeds on a common distance grid.

use super::record::Record;
use crate::runner::SeriesSample;

/// Points of the distance grid a mean curve is sampled on.
pub const GRID_POINTS: usize = 200;

/// Mean coverages of several runs at each distance, up to the longest run's distance.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanCurve {
    pub distance_m: Vec<f64>,
    pub laser: Vec<f64>,
    pub camera: Vec<f64>,
}

/// `coverage` of `series` at `distance_m`: linear between the last sample at or before it and
/// the next, the first sample's before the start and the last one's after the end (a mission
/// that stopped keeps what it had).
pub fn at(series: &[SeriesSample], distance_m: f64, coverage: fn(&SeriesSample) -> f64) -> f64 {
    let i = series.partition_point(|s| s.distance_m <= distance_m);
    match (i.checked_sub(1).and_then(|j| series.get(j)), series.get(i)) {
        (Some(a), Some(b)) if b.distance_m > a.distance_m => {
            let f = (distance_m - a.distance_m) / (b.distance_m - a.distance_m);
            coverage(a) + f * (coverage(b) - coverage(a))
        }
        (Some(a), _) => coverage(a),
        (None, Some(b)) => coverage(b),
        (None, None) => 0.0,
    }
}

/// The mean curve of `runs` on [`GRID_POINTS`] distances from 0 to the longest path.
pub fn mean(runs: &[&Record]) -> MeanCurve {
    let longest_m = runs
        .iter()
        .filter_map(|r| r.series.last().map(|s| s.distance_m))
        .fold(0.0, f64::max);
    let distance_m: Vec<f64> = (0..GRID_POINTS)
        .map(|k| longest_m * k as f64 / (GRID_POINTS - 1) as f64)
        .collect();
    let n = runs.len().max(1) as f64;
    let average = |coverage: fn(&SeriesSample) -> f64| -> Vec<f64> {
        distance_m
            .iter()
            .map(|&d| runs.iter().map(|r| at(&r.series, d, coverage)).sum::<f64>() / n)
            .collect()
    };
    MeanCurve {
        laser: average(|s| s.laser_coverage),
        camera: average(|s| s.camera_coverage),
        distance_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(distance_m: f64, laser: f64) -> SeriesSample {
        SeriesSample {
            t: distance_m,
            distance_m,
            laser_coverage: laser,
            camera_coverage: laser / 2.0,
        }
    }

    #[test]
    fn interpolates_between_samples_and_holds_at_the_ends() {
        // A spin on the spot: two samples at distance 0, the later one counts.
        let series = [s(0.0, 0.1), s(0.0, 0.3), s(2.0, 0.5), s(4.0, 0.9)];
        let laser = |d| at(&series, d, |x| x.laser_coverage);
        assert!((laser(0.0) - 0.3).abs() < 1e-12);
        assert!((laser(1.0) - 0.4).abs() < 1e-12);
        assert!((laser(3.0) - 0.7).abs() < 1e-12);
        assert!((laser(10.0) - 0.9).abs() < 1e-12);
        assert!((laser(-1.0) - 0.1).abs() < 1e-12);
        assert_eq!(at(&[], 1.0, |x| x.laser_coverage), 0.0);
    }
}
