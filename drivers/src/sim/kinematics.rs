//! Differential-drive motion and the pan head: acceleration and rate limits, exact arcs.

use crate::types::{wrap_angle, Pose2};

/// Moves `current` toward `target` by at most `max_step`.
pub(crate) fn approach(current: f64, target: f64, max_step: f64) -> f64 {
    let delta = target - current;
    if delta.abs() <= max_step {
        target
    } else {
        current + max_step.copysign(delta)
    }
}

/// Pose after driving at constant `linear_m_s` and `angular_rad_s` for `dt_s`, along the exact
/// circular arc (a straight line when not turning).
pub(crate) fn integrate_arc(pose: Pose2, linear_m_s: f64, angular_rad_s: f64, dt_s: f64) -> Pose2 {
    let dtheta = angular_rad_s * dt_s;
    let theta = pose.theta + dtheta;
    let (dx, dy) = if dtheta.abs() < 1e-9 {
        let mid = pose.theta + dtheta / 2.0;
        (linear_m_s * dt_s * mid.cos(), linear_m_s * dt_s * mid.sin())
    } else {
        let r = linear_m_s / angular_rad_s;
        (
            r * (theta.sin() - pose.theta.sin()),
            -r * (theta.cos() - pose.theta.cos()),
        )
    };
    Pose2::new(pose.x + dx, pose.y + dy, wrap_angle(theta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn approach_is_rate_limited() {
        assert_eq!(approach(0.0, 1.0, 0.25), 0.25);
        assert_eq!(approach(0.0, -1.0, 0.25), -0.25);
        assert_eq!(approach(0.9, 1.0, 0.25), 1.0);
    }

    #[test]
    fn arcs_and_lines() {
        let p = integrate_arc(Pose2::new(1.0, 2.0, 0.0), 0.5, 0.0, 2.0);
        assert!((p.x - 2.0).abs() < 1e-12 && (p.y - 2.0).abs() < 1e-12);
        // A quarter circle of radius 1 from the origin heading +x ends at (1, 1) heading +y.
        let half_pi = std::f64::consts::FRAC_PI_2;
        let p = integrate_arc(Pose2::default(), half_pi, half_pi, 1.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.0).abs() < 1e-12);
        assert!((p.theta - half_pi).abs() < 1e-12);
    }
}
