//! Which scans the engine matches against the map: a scan is matched only when the robot
//! has driven `match_travel_m` or turned `match_turn_rad` by odometry since the last matched
//! scan, or `match_interval_s` has passed (Cartographer's and slam_toolbox's motion filter).
//! Between them odometry drifts by millimetres and milliradians (docs/engine.md), well inside
//! what the next match corrects, while matching is most of a mission's time. The others are
//! placed at odometry composed with the current `map_from_odom`; the caller still integrates
//! them and reads them for safety.
//!
//! The filter only decides; [`Localizer::localize`](super::Localizer::localize) matches every
//! scan it is given, so that callers that want every scan matched (the SLAM, the log replay)
//! are not affected.

use drivers::{relative_pose, Pose2};
use serde::Serialize;

use super::LocalizationParams;

/// Counts over a mission: scans let through to the matcher and scans placed by odometry.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct MotionFilterStats {
    pub matched: u64,
    pub skipped: u64,
}

/// The last scan let through, and the counts.
#[derive(Debug, Clone, Default)]
pub struct MotionFilter {
    /// Stamp and odometry pose of the last scan let through.
    last: Option<(f64, Pose2)>,
    stats: MotionFilterStats,
}

impl MotionFilter {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn stats(&self) -> MotionFilterStats {
        self.stats
    }

    /// Whether the scan stamped `stamp_s` at `pose_in_odom` is to be matched; a scan let
    /// through becomes the reference for the next. The first scan always passes, and so does
    /// one stamped before the reference (a clock that jumped back: better one match too many
    /// than none for as long as the clock takes to catch up).
    pub fn admit(
        &mut self,
        params: &LocalizationParams,
        stamp_s: f64,
        pose_in_odom: &Pose2,
    ) -> bool {
        let due = match &self.last {
            None => true,
            Some((last_s, last_pose)) => {
                let delta = relative_pose(last_pose, pose_in_odom);
                let elapsed_s = stamp_s - last_s;
                delta.x.hypot(delta.y) >= params.match_travel_m
                    || drivers::wrap_angle(delta.theta).abs() >= params.match_turn_rad
                    || elapsed_s >= params.match_interval_s
                    || elapsed_s < 0.0
            }
        };
        if due {
            self.last = Some((stamp_s, *pose_in_odom));
            self.stats.matched += 1;
        } else {
            self.stats.skipped += 1;
        }
        due
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> LocalizationParams {
        LocalizationParams {
            match_travel_m: 0.2,
            match_turn_rad: 0.1,
            match_interval_s: 2.0,
            ..LocalizationParams::default()
        }
    }

    #[test]
    fn the_first_scan_passes_then_motion_or_time_lets_the_next_through() {
        let p = params();
        let mut filter = MotionFilter::new();
        assert!(filter.admit(&p, 0.0, &Pose2::new(1.0, 2.0, 0.5)));
        // Standing still: skipped until the time bound.
        assert!(!filter.admit(&p, 0.1, &Pose2::new(1.0, 2.0, 0.5)));
        assert!(!filter.admit(&p, 1.9, &Pose2::new(1.0, 2.0, 0.5)));
        assert!(filter.admit(&p, 2.0, &Pose2::new(1.0, 2.0, 0.5)));
        // Driving along the heading, 0.15 m then 0.21 m from the reference.
        let (c, s) = (0.5f64.cos(), 0.5f64.sin());
        assert!(!filter.admit(&p, 2.1, &Pose2::new(1.0 + 0.15 * c, 2.0 + 0.15 * s, 0.5)));
        assert!(filter.admit(&p, 2.2, &Pose2::new(1.0 + 0.21 * c, 2.0 + 0.21 * s, 0.5)));
        // Turning on the spot, either way, across ±π.
        let mut filter = MotionFilter::new();
        assert!(filter.admit(&p, 0.0, &Pose2::new(0.0, 0.0, 3.1)));
        assert!(!filter.admit(&p, 0.1, &Pose2::new(0.0, 0.0, -3.13)));
        assert!(filter.admit(&p, 0.2, &Pose2::new(0.0, 0.0, -3.08)));
        assert!(filter.admit(&p, 0.3, &Pose2::new(0.0, 0.0, -3.2)));
        assert_eq!(
            filter.stats(),
            MotionFilterStats {
                matched: 3,
                skipped: 1
            }
        );
    }

    #[test]
    fn a_clock_that_jumps_back_lets_the_scan_through() {
        let p = params();
        let mut filter = MotionFilter::new();
        assert!(filter.admit(&p, 10.0, &Pose2::default()));
        assert!(filter.admit(&p, 5.0, &Pose2::default()));
        assert!(!filter.admit(&p, 5.1, &Pose2::default()));
    }

    #[test]
    fn zero_thresholds_match_every_scan() {
        let p = LocalizationParams {
            match_travel_m: 0.0,
            match_turn_rad: 0.0,
            match_interval_s: 0.0,
            ..LocalizationParams::default()
        };
        let mut filter = MotionFilter::new();
        assert!((0..5).all(|k| filter.admit(&p, k as f64 * 0.1, &Pose2::default())));
    }
}
