//! When a mission reached a coverage level: the first sample of its `series` at or above it.

use super::record::Record;
use crate::runner::SeriesSample;

/// The camera level of the paper's stopping rule, and the laser level counted as a full map.
pub const CAMERA_LEVEL: f64 = 0.95;
pub const LASER_LEVEL: f64 = 0.99;

/// Simulated time and distance travelled when a level was first reached.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Milestone {
    pub time_s: f64,
    pub distance_m: f64,
}

/// The two levels of a mission; `None` where it never reached one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Milestones {
    pub camera: Option<Milestone>,
    pub laser: Option<Milestone>,
}

impl Milestones {
    pub fn of(result: &Record) -> Self {
        Self {
            camera: first_at_or_above(&result.series, CAMERA_LEVEL, |s| s.camera_coverage),
            laser: first_at_or_above(&result.series, LASER_LEVEL, |s| s.laser_coverage),
        }
    }
}

/// The first sample whose `coverage` is at least `level`.
pub fn first_at_or_above(
    series: &[SeriesSample],
    level: f64,
    coverage: impl Fn(&SeriesSample) -> f64,
) -> Option<Milestone> {
    series
        .iter()
        .find(|s| coverage(s) >= level)
        .map(|s| Milestone {
            time_s: s.t,
            distance_m: s.distance_m,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: f64, distance_m: f64, laser: f64, camera: f64) -> SeriesSample {
        SeriesSample {
            t,
            distance_m,
            laser_coverage: laser,
            camera_coverage: camera,
        }
    }

    #[test]
    fn the_first_sample_at_or_above_the_level_counts() {
        let series = [
            sample(0.0, 0.0, 0.2, 0.1),
            sample(10.0, 2.0, 0.98, 0.94),
            sample(20.0, 5.0, 0.99, 0.95),
            sample(30.0, 9.0, 1.0, 0.97),
        ];
        let at = |level, f: fn(&SeriesSample) -> f64| first_at_or_above(&series, level, f);
        let camera = at(CAMERA_LEVEL, |s| s.camera_coverage);
        assert_eq!(
            camera,
            Some(Milestone {
                time_s: 20.0,
                distance_m: 5.0
            })
        );
        // Exactly at the level counts; a level already met at the start is met at 0.
        assert_eq!(at(0.99, |s| s.laser_coverage).map(|m| m.time_s), Some(20.0));
        assert_eq!(at(0.1, |s| s.camera_coverage).map(|m| m.time_s), Some(0.0));
    }

    #[test]
    fn a_level_never_reached_has_no_milestone() {
        let series = [sample(0.0, 0.0, 0.5, 0.5), sample(10.0, 3.0, 0.989, 0.949)];
        assert_eq!(
            first_at_or_above(&series, LASER_LEVEL, |s| s.laser_coverage),
            None
        );
        assert_eq!(
            first_at_or_above(&series, CAMERA_LEVEL, |s| s.camera_coverage),
            None
        );
        assert_eq!(first_at_or_above(&[], 0.0, |s| s.laser_coverage), None);
    }
}
