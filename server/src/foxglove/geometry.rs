//! The small conversions every channel shares: planar poses as Foxglove's 3D poses, colours,
//! and mission time on the view's clock.

use ::foxglove::schemas::{Color, Point3, Pose, Quaternion, Timestamp, Vector3};

/// A rotation of `yaw_rad` about +z (counter-clockwise seen from above).
pub fn yaw_quaternion(yaw_rad: f64) -> Quaternion {
    let half = 0.5 * yaw_rad;
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: half.sin(),
        w: half.cos(),
    }
}

/// A planar pose at height `z_m`.
pub fn pose_2d(x_m: f64, y_m: f64, z_m: f64, yaw_rad: f64) -> Pose {
    Pose {
        position: Some(Vector3 {
            x: x_m,
            y: y_m,
            z: z_m,
        }),
        orientation: Some(yaw_quaternion(yaw_rad)),
    }
}

pub fn point(x_m: f64, y_m: f64, z_m: f64) -> Point3 {
    Point3 {
        x: x_m,
        y: y_m,
        z: z_m,
    }
}

/// An sRGB colour from bytes and an opacity in [0, 1].
pub fn colour(rgb: [u8; 3], alpha: f64) -> Color {
    Color {
        r: f64::from(rgb[0]) / 255.0,
        g: f64::from(rgb[1]) / 255.0,
        b: f64::from(rgb[2]) / 255.0,
        a: alpha,
    }
}

/// Where mission time lands on the view's clock: `epoch_ns + t_s`. Every message's stamp and
/// log time use it, so that the 3D panel finds each message's frames at its own stamp.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Clock {
    pub epoch_ns: u64,
}

impl Clock {
    /// A clock on which mission time `t_s` is now (the live server: Foxglove shows wall
    /// time).
    pub fn now_at(t_s: f64) -> Self {
        let now_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX));
        Self {
            epoch_ns: now_ns.saturating_sub(seconds_to_ns(t_s)),
        }
    }

    pub fn nanos(&self, t_s: f64) -> u64 {
        self.epoch_ns.saturating_add(seconds_to_ns(t_s))
    }

    pub fn stamp(&self, t_s: f64) -> Timestamp {
        let ns = self.nanos(t_s);
        let sec = u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX);
        // Below 1e9: fits.
        let nsec = (ns % 1_000_000_000) as u32;
        Timestamp::new(sec, nsec)
    }
}

/// Non-negative, finite seconds as nanoseconds (anything else is 0: a bad stamp never
/// panics, it only lands at the epoch).
fn seconds_to_ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        // Saturating float-to-int cast: a huge value stays u64::MAX.
        (t_s * 1e9) as u64
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_yaw_quaternion_rotates_x_onto_the_heading() {
        let q = yaw_quaternion(std::f64::consts::FRAC_PI_2);
        // Rotating (1, 0, 0) by a unit quaternion about z: (1 - 2z², 2wz, 0).
        let (x, y) = (1.0 - 2.0 * q.z * q.z, 2.0 * q.w * q.z);
        assert!((x - 0.0).abs() < 1e-12 && (y - 1.0).abs() < 1e-12);
        assert!(((q.z * q.z + q.w * q.w) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn mission_time_lands_after_the_epoch() {
        let clock = Clock {
            epoch_ns: 5_000_000_000,
        };
        let t = clock.stamp(1.25);
        assert_eq!((t.sec(), t.nsec()), (6, 250_000_000));
        assert_eq!(clock.nanos(f64::NAN), 5_000_000_000);
        assert_eq!(clock.nanos(-3.0), 5_000_000_000);
    }
}
