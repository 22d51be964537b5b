//! Online calibration of odometry's distance scale: a wheel a percent off its nominal
//! diameter makes every odometry metre a percent long, and along a corridor, where the walls
//! say little about the motion along it, the match leans on the odometry prediction and
//! takes that percent into the map (on the Intel log with the default drift: trajectories
//! 0.3-0.4 % too large, half the aligned ATE). Between two successful matches the distance
//! odometry reports is compared with the distance matched along the same direction,
//! weighted by what the two scans say about that direction (scan information only, no
//! prior): matches in rooms and at corners weigh, matches along corridors hardly.
//!
//! A pair is two successive good matches at least `MIN_PAIR_M` apart by odometry. (Pairs
//! of at least a metre, which weigh more each, were tried: on the Intel log they learned
//! the scale more slowly and the aligned ATE was worse on all three seeds.)
//!
//! The estimate is weighted least squares of `matched = k · odometry`, shrunk towards 1 by a
//! prior of `prior_sigma` (a base is calibrated to about a percent), with the sums fading
//! over `memory_m` of travel so that a change of floor or load is followed. The localiser
//! predicts each scan with the increment since the last match scaled by `k`; the fixed
//! point is the true scale as long as some matches see along the motion, since a match that
//! leans on the prediction then leans on a calibrated one.

use drivers::Pose2;
use nalgebra::{Matrix3, Vector2};

/// A pair's start is kept until odometry has moved this far from it.
const MIN_PAIR_M: f64 = 0.05;
/// Pairs longer than this span a gap (a run of failed matches, a teleport): not used.
const MAX_PAIR_M: f64 = 5.0;
/// The estimate stays within this of 1 whatever the data say.
const MAX_CORRECTION: f64 = 0.05;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryScale {
    prior_sigma: f64,
    memory_m: f64,
    /// Σ w·matched·odometry and Σ w·odometry², faded.
    sum_wmd: f64,
    sum_wdd: f64,
    /// The start of the next pair: odometry pose, pose in the map and scan covariance of a
    /// good match.
    anchor: Option<(Pose2, Pose2, Matrix3<f64>)>,
}

impl OdometryScale {
    /// `prior_sigma` of 0 turns the calibration off (the factor stays 1).
    pub fn new(prior_sigma: f64, memory_m: f64) -> Self {
        Self {
            prior_sigma,
            memory_m,
            sum_wmd: 0.0,
            sum_wdd: 0.0,
            anchor: None,
        }
    }

    fn enabled(&self) -> bool {
        self.prior_sigma.is_finite() && self.prior_sigma > 0.0
    }

    /// Forgets the pair's start (the map frame was set from outside).
    pub fn reset_anchor(&mut self) {
        self.anchor = None;
    }

    /// A good match: odometry pose, matched pose in the map and its scan-only covariance.
    pub fn observe_match(
        &mut self,
        pose_in_odom: &Pose2,
        pose_in_map: &Pose2,
        covariance: &Matrix3<f64>,
        odometry_sigma_per_sqrt_m: f64,
    ) {
        let current = (*pose_in_odom, *pose_in_map, *covariance);
        let Some((odom, pose, cov)) = self.anchor else {
            self.anchor = Some(current);
            return;
        };
        let odometry_delta = drivers::relative_pose(&odom, pose_in_odom);
        if odometry_delta.x.hypot(odometry_delta.y) < MIN_PAIR_M {
            return;
        }
        self.observe(
            &odometry_delta,
            &drivers::relative_pose(&pose, pose_in_map),
            pose.theta,
            [&cov, covariance],
            odometry_sigma_per_sqrt_m,
        );
        self.anchor = Some(current);
    }

    /// Matched metres per odometry metre.
    pub fn factor(&self) -> f64 {
        if !self.enabled() {
            return 1.0;
        }
        let lambda = 1.0 / self.prior_sigma.powi(2);
        let k = (self.sum_wmd + lambda) / (self.sum_wdd + lambda);
        if k.is_finite() {
            k.clamp(1.0 - MAX_CORRECTION, 1.0 + MAX_CORRECTION)
        } else {
            1.0
        }
    }

    /// Scales the translation of an odometry increment (robot frame at its start).
    pub fn correct(&self, odometry_delta: &Pose2) -> Pose2 {
        let k = self.factor();
        Pose2::new(
            odometry_delta.x * k,
            odometry_delta.y * k,
            odometry_delta.theta,
        )
    }

    /// One pair of matches: the odometry increment between them, the matched
    /// increment (both in the robot frame at the first), the heading of the first in the map,
    /// and the scan-only covariances of the two matches (map frame).
    fn observe(
        &mut self,
        odometry_delta: &Pose2,
        matched_delta: &Pose2,
        heading_rad: f64,
        covariances: [&Matrix3<f64>; 2],
        odometry_sigma_per_sqrt_m: f64,
    ) {
        if !self.enabled() {
            return;
        }
        let d = odometry_delta.x.hypot(odometry_delta.y);
        if !(MIN_PAIR_M..=MAX_PAIR_M).contains(&d) || !matched_delta.is_finite() {
            return;
        }
        let u_robot = Vector2::new(odometry_delta.x / d, odometry_delta.y / d);
        let along_m = u_robot.x * matched_delta.x + u_robot.y * matched_delta.y;
        let (s, c) = heading_rad.sin_cos();
        let u_map = Vector2::new(c * u_robot.x - s * u_robot.y, s * u_robot.x + c * u_robot.y);
        let var_along: f64 = covariances
            .iter()
            .map(|cov| {
                let xy = cov.fixed_view::<2, 2>(0, 0);
                (u_map.transpose() * xy * u_map)[(0, 0)]
            })
            .sum::<f64>()
            + odometry_sigma_per_sqrt_m.powi(2) * d;
        if !(var_along.is_finite() && var_along > 0.0) {
            return;
        }
        let w = 1.0 / var_along;
        let fade = if self.memory_m > 0.0 {
            (-d / self.memory_m).exp()
        } else {
            1.0
        };
        self.sum_wmd = self.sum_wmd * fade + w * along_m * d;
        self.sum_wdd = self.sum_wdd * fade + w * d * d;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cov(along_x_m: f64, along_y_m: f64) -> Matrix3<f64> {
        Matrix3::from_diagonal(&nalgebra::Vector3::new(
            along_x_m.powi(2),
            along_y_m.powi(2),
            1e-6,
        ))
    }

    #[test]
    fn well_seen_pairs_find_a_long_odometry() {
        let mut scale = OdometryScale::new(0.01, 200.0);
        let good = cov(0.01, 0.01);
        for _ in 0..200 {
            // Odometry says 0.5025 m where the robot matched 0.5 m: 0.5 % long.
            scale.observe(
                &Pose2::new(0.5025, 0.0, 0.0),
                &Pose2::new(0.5, 0.0, 0.0),
                0.0,
                [&good, &good],
                0.01,
            );
        }
        let k = scale.factor();
        assert!((k - 1.0 / 1.005).abs() < 5e-4, "{k}");
        let corrected = scale.correct(&Pose2::new(1.005, 0.0, 0.1));
        assert!((corrected.x - 1.0).abs() < 1e-3 && corrected.theta == 0.1);
    }

    #[test]
    fn corridor_pairs_hardly_move_the_scale() {
        let mut scale = OdometryScale::new(0.01, 200.0);
        // Driving along x in a corridor along x: the scans say nothing along x (1 m sigma).
        let corridor = cov(1.0, 0.01);
        for _ in 0..200 {
            scale.observe(
                &Pose2::new(0.5, 0.0, 0.0),
                &Pose2::new(0.45, 0.0, 0.0),
                0.0,
                [&corridor, &corridor],
                0.01,
            );
        }
        assert!((scale.factor() - 1.0).abs() < 0.01, "{}", scale.factor());
    }

    #[test]
    fn the_correction_is_bounded_and_off_when_asked() {
        let mut scale = OdometryScale::new(0.01, 200.0);
        let good = cov(0.001, 0.001);
        for _ in 0..1000 {
            scale.observe(
                &Pose2::new(1.0, 0.0, 0.0),
                &Pose2::new(2.0, 0.0, 0.0),
                0.0,
                [&good, &good],
                0.01,
            );
        }
        assert!((scale.factor() - 1.05).abs() < 1e-12);
        let mut off = OdometryScale::new(0.0, 200.0);
        off.observe(
            &Pose2::new(1.0, 0.0, 0.0),
            &Pose2::new(2.0, 0.0, 0.0),
            0.0,
            [&good, &good],
            0.01,
        );
        assert_eq!(off.factor(), 1.0);
    }
}
