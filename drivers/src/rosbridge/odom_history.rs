//! Recent odometry, to give each laser scan the robot's pose at the scan's stamp.

use std::collections::VecDeque;

use crate::types::{Odometry, Pose2};

/// Poses kept; at 50 Hz odometry, 4 s of history, more than any scan waits.
const CAPACITY: usize = 200;

#[derive(Debug, Clone, Default)]
pub struct OdomHistory {
    /// Oldest first, stamps non-decreasing (driver clock).
    samples: VecDeque<Odometry>,
}

impl OdomHistory {
    /// Adds a sample; one older than the newest is dropped (returns `false`), as
    /// interpolation needs ordered stamps and a late sample adds nothing.
    pub fn push(&mut self, odom: Odometry) -> bool {
        if self
            .samples
            .back()
            .is_some_and(|last| odom.stamp_s < last.stamp_s)
        {
            return false;
        }
        if self.samples.len() == CAPACITY {
            self.samples.pop_front();
        }
        self.samples.push_back(odom);
        true
    }

    pub fn latest_stamp_s(&self) -> Option<f64> {
        self.samples.back().map(|o| o.stamp_s)
    }

    /// The pose at `stamp_s`: interpolated between the samples around it, else the nearest
    /// sample (no extrapolation: a guess beyond the data is worse than a slightly old pose).
    pub fn pose_at(&self, stamp_s: f64) -> Option<Pose2> {
        let after = self.samples.partition_point(|o| o.stamp_s < stamp_s);
        let newer = self.samples.get(after);
        let older = after.checked_sub(1).and_then(|i| self.samples.get(i));
        match (older, newer) {
            (Some(a), Some(b)) => {
                let span_s = b.stamp_s - a.stamp_s;
                let f = if span_s > 0.0 {
                    ((stamp_s - a.stamp_s) / span_s).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                Some(a.pose.lerp(&b.pose, f))
            }
            (Some(only), None) | (None, Some(only)) => Some(only.pose),
            (None, None) => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn odom(stamp_s: f64, x: f64, theta: f64) -> Odometry {
        Odometry {
            stamp_s,
            pose: Pose2::new(x, 0.0, theta),
            linear_m_s: 0.0,
            angular_rad_s: 0.0,
        }
    }

    #[test]
    fn interpolates_between_and_clamps_outside() {
        let mut h = OdomHistory::default();
        assert_eq!(h.pose_at(1.0), None);
        h.push(odom(1.0, 0.0, 3.0));
        h.push(odom(2.0, 1.0, -3.0));
        let mid = h.pose_at(1.5).unwrap();
        assert!((mid.x - 0.5).abs() < 1e-12);
        // Across ±pi the short way round.
        assert!((mid.theta.abs() - std::f64::consts::PI).abs() < 1e-9);
        assert_eq!(h.pose_at(0.0).unwrap().x, 0.0);
        assert_eq!(h.pose_at(9.0).unwrap().x, 1.0);
        assert_eq!(h.pose_at(2.0).unwrap().x, 1.0);
    }

    #[test]
    fn late_samples_are_dropped_and_capacity_bounded() {
        let mut h = OdomHistory::default();
        assert!(h.push(odom(2.0, 0.0, 0.0)));
        assert!(!h.push(odom(1.0, 0.0, 0.0)));
        for i in 0..1000 {
            h.push(odom(3.0 + f64::from(i), 0.0, 0.0));
        }
        assert_eq!(h.samples.len(), CAPACITY);
        assert_eq!(h.latest_stamp_s(), Some(1002.0));
    }
}
