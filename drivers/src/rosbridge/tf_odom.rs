//! Odometry from TF, for robots that publish the `odom → base_link` transform but no
//! `nav_msgs/Odometry`. Velocities come from successive poses.

use super::messages::RosTransform;
use crate::types::{wrap_angle, Odometry, Pose2};

#[derive(Debug, Clone)]
pub struct TfOdometry {
    odom_frame: String,
    base_frame: String,
    last: Option<(Pose2, f64)>,
}

impl TfOdometry {
    pub fn new(odom_frame: &str, base_frame: &str) -> Self {
        Self {
            odom_frame: odom_frame.trim_start_matches('/').into(),
            base_frame: base_frame.trim_start_matches('/').into(),
            last: None,
        }
    }

    /// The odometry in one TF message, if it holds our transform (the last one if several).
    pub fn accept(&mut self, transforms: &[RosTransform]) -> Option<Odometry> {
        let t = transforms
            .iter()
            .rev()
            .find(|t| t.parent_frame == self.odom_frame && t.child_frame == self.base_frame)?;
        let (linear_m_s, angular_rad_s) = match self.last {
            Some((p, stamp_s)) if t.stamp_s > stamp_s => {
                let dt_s = t.stamp_s - stamp_s;
                // Forward speed: the displacement along the mean heading (a diff-drive base
                // does not move sideways).
                let heading = p.theta + wrap_angle(t.pose.theta - p.theta) / 2.0;
                let forward_m = (t.pose.x - p.x) * heading.cos() + (t.pose.y - p.y) * heading.sin();
                (forward_m / dt_s, wrap_angle(t.pose.theta - p.theta) / dt_s)
            }
            _ => (0.0, 0.0),
        };
        // A jump between poses near f64::MAX overflows: no speed is better than an infinite
        // one (the engine reads speeds as numbers, and inf - inf is NaN).
        let (linear_m_s, angular_rad_s) = if linear_m_s.is_finite() && angular_rad_s.is_finite() {
            (linear_m_s, angular_rad_s)
        } else {
            (0.0, 0.0)
        };
        self.last = Some((t.pose, t.stamp_s));
        Some(Odometry {
            stamp_s: t.stamp_s,
            pose: t.pose,
            linear_m_s,
            angular_rad_s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tf(parent: &str, child: &str, stamp_s: f64, pose: Pose2) -> RosTransform {
        RosTransform {
            stamp_s,
            parent_frame: parent.into(),
            child_frame: child.into(),
            pose,
            upside_down: false,
        }
    }

    #[test]
    fn picks_our_transform_and_differentiates() {
        let mut t = TfOdometry::new("/odom", "base_link");
        assert_eq!(t.accept(&[tf("map", "odom", 1.0, Pose2::default())]), None);
        let first = t
            .accept(&[tf("odom", "base_link", 1.0, Pose2::new(0.0, 0.0, 0.0))])
            .unwrap();
        assert_eq!(first.linear_m_s, 0.0);
        let second = t
            .accept(&[
                tf("map", "odom", 1.5, Pose2::default()),
                tf("odom", "base_link", 1.5, Pose2::new(0.1, 0.0, 0.2)),
            ])
            .unwrap();
        assert_eq!(second.pose, Pose2::new(0.1, 0.0, 0.2));
        assert!((second.angular_rad_s - 0.4).abs() < 1e-12);
        assert!((second.linear_m_s - 0.2 * 0.1_f64.cos()).abs() < 1e-12);
    }

    #[test]
    fn tf_jump_across_f64_range_gave_an_infinite_speed() {
        let mut t = TfOdometry::new("odom", "base_link");
        t.accept(&[tf("odom", "base_link", 1.0, Pose2::new(f64::MAX, 0.0, 0.0))]);
        let o = t
            .accept(&[tf("odom", "base_link", 2.0, Pose2::new(f64::MIN, 0.0, 0.0))])
            .unwrap();
        assert_eq!((o.linear_m_s, o.angular_rad_s), (0.0, 0.0));
    }
}
