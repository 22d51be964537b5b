//! Motor SIPs to [`Odometry`]: 15-bit position counters unwrapped, units converted, and the
//! pose kept continuous across reconnects (a robot may restart its counters on OPEN).

use super::models::ConvFactors;
use super::sip::MotorSip;
use crate::types::{wrap_angle, Odometry, Pose2};

/// Half the 15-bit position range: a step larger than this is a wrap the other way.
const HALF_RANGE: i32 = 0x4000;
const RANGE: i32 = 0x8000;

/// The signed change from `before` to `now` of a counter that wraps at 2^15.
pub fn wrap_delta15(now: u16, before: u16) -> i32 {
    let d = (i32::from(now) - i32::from(before)).rem_euclid(RANGE);
    if d >= HALF_RANGE {
        d - RANGE
    } else {
        d
    }
}

/// Accumulates one base's odometry.
#[derive(Debug, Clone)]
pub struct OdometryTracker {
    factors: ConvFactors,
    /// Last raw counters of this connection.
    last_raw: Option<(u16, u16)>,
    /// Unwrapped position of this connection, encoder units from where it started.
    x_units: i64,
    y_units: i64,
    /// Pose (odometry frame) of this connection's raw origin, so a new connection continues
    /// where the last one ended.
    session_origin: Pose2,
    last_pose: Option<Pose2>,
}

impl OdometryTracker {
    pub fn new(factors: ConvFactors) -> Self {
        Self {
            factors,
            last_raw: None,
            x_units: 0,
            y_units: 0,
            session_origin: Pose2::default(),
            last_pose: None,
        }
    }

    /// A new connection: the next SIP starts a new raw session.
    pub fn reconnect(&mut self) {
        self.last_raw = None;
    }

    pub fn update(&mut self, sip: &MotorSip, stamp_s: f64) -> Odometry {
        let f = &self.factors;
        let theta_raw_rad = wrap_angle(f64::from(sip.theta_raw) * f.angle_rad_per_unit);
        match self.last_raw {
            Some((x0, y0)) => {
                self.x_units += i64::from(wrap_delta15(sip.x_raw, x0));
                self.y_units += i64::from(wrap_delta15(sip.y_raw, y0));
            }
            None => {
                // The raw counters are signed 15-bit values around the robot's origin.
                self.x_units = i64::from(wrap_delta15(sip.x_raw, 0));
                self.y_units = i64::from(wrap_delta15(sip.y_raw, 0));
                let raw = self.raw_pose(theta_raw_rad);
                self.session_origin = match self.last_pose {
                    // Continue: origin ∘ raw = last pose.
                    Some(last) => {
                        Pose2::from_isometry(&(last.to_isometry() * raw.to_isometry().inverse()))
                    }
                    None => Pose2::default(),
                };
            }
        }
        self.last_raw = Some((sip.x_raw, sip.y_raw));
        let pose = self.session_origin.compose(&self.raw_pose(theta_raw_rad));
        self.last_pose = Some(pose);
        let left_mm_s = f64::from(sip.left_vel_raw) * f.vel_mm_s_per_unit;
        let right_mm_s = f64::from(sip.right_vel_raw) * f.vel_mm_s_per_unit;
        Odometry {
            stamp_s,
            pose,
            linear_m_s: (left_mm_s + right_mm_s) / 2.0 / 1000.0,
            angular_rad_s: match sip.extras.rot_vel_ddeg_s {
                // Newer firmware computes the turn rate itself (ARIA: `myRotVel =
                // bufToByte2() / 10.0` when the field is there).
                Some(ddeg_s) => (f64::from(ddeg_s) / 10.0).to_radians(),
                // ARIA otherwise: half the wheel difference times DiffConvFactor.
                None => (right_mm_s - left_mm_s) / 2.0 * f.diff_per_mm,
            },
        }
    }

    fn raw_pose(&self, theta_rad: f64) -> Pose2 {
        let mm = self.factors.dist_mm_per_unit;
        Pose2::new(
            self.x_units as f64 * mm / 1000.0,
            self.y_units as f64 * mm / 1000.0,
            theta_rad,
        )
    }
}
