//! Recent odometry, to give scans and camera frames the robot pose at their own stamp.

use std::collections::VecDeque;

use crate::types::{Odometry, Pose2};

/// How much odometry is kept.
const KEEP_S: f64 = 5.0;
/// A stamp farther than this from every odometry sample gets no pose (the frame is dropped):
/// with the base down, a pose from long ago would put the scan in the wrong place.
pub const MAX_GAP_S: f64 = 0.5;

#[derive(Debug, Default)]
pub struct OdometryHistory {
    samples: VecDeque<Odometry>,
}

impl OdometryHistory {
    pub fn push(&mut self, o: Odometry) {
        if self.samples.back().is_some_and(|b| o.stamp_s < b.stamp_s) {
            return;
        }
        self.samples.push_back(o);
        while self
            .samples
            .front()
            .is_some_and(|f| o.stamp_s - f.stamp_s > KEEP_S)
        {
            self.samples.pop_front();
        }
    }

    pub fn latest_stamp_s(&self) -> Option<f64> {
        self.samples.back().map(|o| o.stamp_s)
    }

    /// The pose at `stamp_s`, interpolated between the samples around it (held at the ends,
    /// within [`MAX_GAP_S`]).
    pub fn pose_at(&self, stamp_s: f64) -> Option<Pose2> {
        let after = self.samples.iter().position(|o| o.stamp_s >= stamp_s);
        let near = |o: &Odometry| ((o.stamp_s - stamp_s).abs() <= MAX_GAP_S).then_some(o.pose);
        match after {
            None => self.samples.back().and_then(near),
            Some(0) => self.samples.front().and_then(near),
            Some(i) => {
                let (a, b) = (&self.samples[i - 1], &self.samples[i]);
                let span = b.stamp_s - a.stamp_s;
                if span > 2.0 * MAX_GAP_S {
                    return None;
                }
                let f = if span > 0.0 {
                    (stamp_s - a.stamp_s) / span
                } else {
                    1.0
                };
                Some(a.pose.lerp(&b.pose, f))
            }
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
    fn interpolates_across_the_angle_wrap_and_refuses_far_stamps() {
        let mut h = OdometryHistory::default();
        h.push(odom(1.0, 0.0, 3.1));
        h.push(odom(1.1, 1.0, -3.1));
        let p = h.pose_at(1.05).unwrap();
        assert!((p.x - 0.5).abs() < 1e-9);
        assert!(p.theta.abs() > 3.1, "{p:?}");
        assert_eq!(h.pose_at(1.3).unwrap().x, 1.0);
        assert!(h.pose_at(2.0).is_none());
        assert!(h.pose_at(0.0).is_none());
    }
}
