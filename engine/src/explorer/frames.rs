//! Which frames the engine accepts: finite, and with poses a map could hold.

use drivers::{Pose2, SensorFrame};

/// Largest |x| or |y| of a pose in a frame, metres: beyond it no map could hold the robot
/// (`geometry::MAX_GRID_CELLS`), and such a pose is a corrupt frame, not a journey.
pub const MAX_POSE_COORD_M: f64 = 1e5;

fn pose_ok(p: &Pose2) -> bool {
    p.is_finite() && p.x.abs() <= MAX_POSE_COORD_M && p.y.abs() <= MAX_POSE_COORD_M
}

pub(super) fn frame_is_finite(frame: &SensorFrame) -> bool {
    match frame {
        SensorFrame::Odometry(o) => {
            o.stamp_s.is_finite()
                && pose_ok(&o.pose)
                && o.linear_m_s.is_finite()
                && o.angular_rad_s.is_finite()
        }
        SensorFrame::Laser(l) => {
            l.stamp_s.is_finite()
                && pose_ok(&l.pose_in_odom)
                && pose_ok(&l.laser_in_robot)
                && l.angle_min_rad.is_finite()
                && l.angle_increment_rad.is_finite()
                && l.range_max_m.is_finite()
                && l.range_max_m > 0.0
                && l.range_max_m <= 100.0
                && l.ranges_m.len() <= 100_000
        }
        SensorFrame::Camera(c) => {
            c.stamp_s.is_finite()
                && c.pan_rad.is_finite()
                && c.tilt_rad.is_finite()
                && pose_ok(&c.pose_in_odom)
        }
        // Each detection is checked (and counted) by the object map.
        SensorFrame::Detections(d) => {
            d.stamp_s.is_finite() && d.pan_rad.is_finite() && pose_ok(&d.pose_in_odom)
        }
    }
}
