//! The one rule for scans with readings a driver could not measure: too many unknown ranges
//! ahead of the robot slow it down or stop its forward motion.
//!
//! An unknown reading is a NaN range: rosbridge's `null` (rosbridge_suite's
//! `message_conversion._from_inst` maps NaN, +Inf and −Inf alike to `null`), a range below
//! the scanner's minimum, a SICK "no echo" 0. Such a beam may have been stopped by something
//! closer than the scanner can measure, so it never clears cells (the engine skips NaN beams)
//! and, when many of the beams ahead are unknown, the robot must not drive into them.
//!
//! Every driver (the simulator, the hardware robot, the rosbridge robot) feeds its scans to a
//! [`ScanGuard`] and passes each velocity through [`ScanGuard::limit`] after the clamp; the
//! rule exists here only. A `Stop` is never delayed by it: it only ever lowers a forward
//! speed.

use crate::types::{wrap_angle, LaserScan, VelocityCommand};

/// Half-width of the sector ahead of the robot whose beams are judged (robot frame).
pub const AHEAD_HALF_ANGLE_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// From this fraction of unknown beams ahead, forward speed is halved.
pub const SLOW_FRACTION: f64 = 0.2;
/// From this fraction, forward motion stops (turning and backing away stay allowed).
pub const STOP_FRACTION: f64 = 0.5;
/// Forward speed factor while slowed.
pub const SLOW_FACTOR: f64 = 0.5;

/// What the last scan said about the way ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ahead {
    /// Beams in the sector ahead.
    pub beams: usize,
    /// Of those, unknown (NaN).
    pub unknown: usize,
    /// The factor applied to forward speed: 1, [`SLOW_FACTOR`] or 0.
    pub factor: f64,
}

impl Ahead {
    const CLEAR: Self = Self {
        beams: 0,
        unknown: 0,
        factor: 1.0,
    };

    /// For an operator: "12 of 20 readings ahead unknown: forward motion stopped".
    pub fn describe(&self) -> String {
        let what = if self.factor == 0.0 {
            "forward motion stopped".to_string()
        } else if self.factor < 1.0 {
            format!("forward speed x{}", self.factor)
        } else {
            "full speed again".to_string()
        };
        format!(
            "{} of {} readings ahead unknown (too close to measure or no echo): {what}",
            self.unknown, self.beams
        )
    }
}

/// Judges each scan and limits velocities by the latest judgement.
#[derive(Debug, Clone)]
pub struct ScanGuard {
    ahead: Ahead,
}

impl Default for ScanGuard {
    fn default() -> Self {
        Self {
            ahead: Ahead::CLEAR,
        }
    }
}

impl ScanGuard {
    pub fn ahead(&self) -> Ahead {
        self.ahead
    }

    /// Judges a scan. Returns the new judgement when the speed factor changed (worth a
    /// health note), `None` when it stayed.
    pub fn observe(&mut self, scan: &LaserScan) -> Option<Ahead> {
        self.observe_beams(
            scan.angle_min_rad,
            scan.angle_increment_rad,
            scan.laser_in_robot.theta,
            &scan.ranges_m,
        )
    }

    /// [`Self::observe`] for beams not yet in a [`LaserScan`]: first beam and increment in
    /// the laser frame, the laser's heading on the robot.
    pub fn observe_beams(
        &mut self,
        angle_min_rad: f64,
        angle_increment_rad: f64,
        laser_heading_rad: f64,
        ranges_m: &[f32],
    ) -> Option<Ahead> {
        let (mut beams, mut unknown) = (0usize, 0usize);
        for (i, r) in ranges_m.iter().enumerate() {
            let bearing =
                wrap_angle(laser_heading_rad + angle_min_rad + angle_increment_rad * i as f64);
            // A NaN bearing (a NaN angle) is not ahead; `<=` is false for it.
            if bearing.abs() <= AHEAD_HALF_ANGLE_RAD {
                beams += 1;
                unknown += usize::from(r.is_nan());
            }
        }
        let fraction = if beams == 0 {
            0.0
        } else {
            unknown as f64 / beams as f64
        };
        let factor = if fraction >= STOP_FRACTION {
            0.0
        } else if fraction >= SLOW_FRACTION {
            SLOW_FACTOR
        } else {
            1.0
        };
        let changed = factor != self.ahead.factor;
        self.ahead = Ahead {
            beams,
            unknown,
            factor,
        };
        changed.then_some(self.ahead)
    }

    /// The velocity to send: forward speed scaled by the latest judgement; backing away,
    /// turning and stopping unchanged.
    pub fn limit(&self, v: VelocityCommand) -> VelocityCommand {
        if v.linear_m_s > 0.0 {
            VelocityCommand {
                linear_m_s: v.linear_m_s * self.ahead.factor,
                ..v
            }
        } else {
            v
        }
    }
}

#[cfg(test)]
#[path = "scan_guard_tests.rs"]
mod tests;
