//! Drives the base along a path (pure pursuit with turning on the spot), then turns to the
//! goal heading. Respects the robot's speed limits; knows nothing of maps.

use drivers::{wrap_angle, Pose2, VelocityCommand};
use nalgebra::Point2;

use crate::planning::path::Path;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FollowerParams {
    pub max_linear_m_s: f64,
    pub max_angular_rad_s: f64,
    pub lookahead_m: f64,
    pub goal_tolerance_m: f64,
    pub heading_tolerance_rad: f64,
    /// Beyond this heading error towards the lookahead point, turn on the spot first.
    pub turn_in_place_rad: f64,
    /// Turns on the spot brake at this rate (rad/s²): at full rate until the error left is
    /// what braking needs, as a time-optimal turn does. `None`: a rate proportional to the
    /// error, which spends the last half radian of every turn slowing down (the paper's
    /// planner keeps it, so that its missions stay as they were).
    pub turn_braking_rad_s2: Option<f64>,
}

/// What the follower wants now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FollowStep {
    Drive(VelocityCommand),
    /// At the goal position and heading.
    Arrived,
}

#[derive(Debug, Clone)]
pub struct Follower {
    params: FollowerParams,
    path: Path,
    goal_heading_rad: f64,
    progress_m: f64,
    at_position: bool,
    precise: bool,
}

/// In precise mode the follower aims at a point this close ahead and turns on the spot for
/// smaller errors, so it tracks the path itself instead of cutting its corners.
const PRECISE_LOOKAHEAD_M: f64 = 0.15;
const PRECISE_TURN_IN_PLACE_RAD: f64 = 0.3;

impl Follower {
    pub fn new(params: FollowerParams, path: Path, goal_heading_rad: f64) -> Self {
        Self {
            params,
            path,
            goal_heading_rad,
            progress_m: 0.0,
            at_position: false,
            precise: false,
        }
    }

    /// Moves the path with the map (an optimisation corrected it) and the goal heading by
    /// `turn_rad`; progress along it is kept.
    pub fn move_path(&mut self, f: impl Fn(&Point2<f64>) -> Point2<f64>, turn_rad: f64) {
        self.path = self.path.moved(f);
        self.goal_heading_rad = drivers::wrap_angle(self.goal_heading_rad + turn_rad);
    }

    /// Track the path closely (after the safety check stopped the robot at a corner).
    pub fn set_precise(&mut self, precise: bool) {
        self.precise = precise;
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Arc length of the path already driven.
    pub fn progress_m(&self) -> f64 {
        self.progress_m
    }

    /// Path length still to drive.
    pub fn remaining_m(&self) -> f64 {
        if self.at_position {
            0.0
        } else {
            self.path.remaining_m(self.progress_m)
        }
    }

    pub fn is_at_position(&self) -> bool {
        self.at_position
    }

    pub fn step(&mut self, pose: &Pose2) -> FollowStep {
        let p = self.params;
        let position = pose.position();
        let Some(goal) = self.path.goal() else {
            return FollowStep::Arrived;
        };
        if !self.at_position {
            self.progress_m = self.path.project(position, self.progress_m, 1.0);
            if (goal - position).norm() <= p.goal_tolerance_m {
                self.at_position = true;
            }
        }
        if self.at_position {
            let error = wrap_angle(self.goal_heading_rad - pose.theta);
            if error.abs() <= p.heading_tolerance_rad {
                return FollowStep::Arrived;
            }
            return FollowStep::Drive(turn(error, &p));
        }
        let (lookahead_m, turn_in_place_rad) = if self.precise {
            (PRECISE_LOOKAHEAD_M, PRECISE_TURN_IN_PLACE_RAD)
        } else {
            (p.lookahead_m, p.turn_in_place_rad)
        };
        let target = self.path.point_at(self.progress_m + lookahead_m);
        let to_target = target - position;
        let error = wrap_angle(to_target.y.atan2(to_target.x) - pose.theta);
        if error.abs() > turn_in_place_rad {
            return FollowStep::Drive(turn(error, &p));
        }
        let distance_to_goal = (goal - position).norm();
        // Slow down in curves and when closing in on the goal, so the stop is within tolerance.
        let linear = (p.max_linear_m_s * (1.0 - 0.7 * error.abs() / turn_in_place_rad))
            .min(0.6 * distance_to_goal + 0.05)
            .clamp(0.0, p.max_linear_m_s);
        let angular = (2.0 * error).clamp(-p.max_angular_rad_s, p.max_angular_rad_s);
        FollowStep::Drive(VelocityCommand {
            linear_m_s: linear,
            angular_rad_s: angular,
        })
    }
}

fn turn(error_rad: f64, p: &FollowerParams) -> VelocityCommand {
    let rate_rad_s = match p.turn_braking_rad_s2 {
        // The rate from which braking stops the turn at the goal heading.
        Some(braking) => (2.0 * braking.max(0.0) * error_rad.abs()).sqrt(),
        None => 2.0 * error_rad.abs(),
    };
    // With a floor, so the last degrees do not take forever.
    let magnitude = rate_rad_s.clamp(0.25, p.max_angular_rad_s);
    VelocityCommand {
        linear_m_s: 0.0,
        angular_rad_s: magnitude.copysign(error_rad),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Point2;

    fn params() -> FollowerParams {
        FollowerParams {
            max_linear_m_s: 0.4,
            max_angular_rad_s: 1.0,
            lookahead_m: 0.4,
            goal_tolerance_m: 0.1,
            heading_tolerance_rad: 0.1,
            turn_in_place_rad: 0.8,
            turn_braking_rad_s2: None,
        }
    }

    /// Integrates the follower's commands on an ideal unicycle.
    fn drive(follower: &mut Follower, mut pose: Pose2, steps: usize) -> (Pose2, bool) {
        let dt = 0.05;
        for _ in 0..steps {
            match follower.step(&pose) {
                FollowStep::Arrived => return (pose, true),
                FollowStep::Drive(v) => {
                    assert!(
                        v.linear_m_s.abs() <= 0.4 + 1e-12 && v.angular_rad_s.abs() <= 1.0 + 1e-12
                    );
                    pose.theta += v.angular_rad_s * dt;
                    pose.x += v.linear_m_s * dt * pose.theta.cos();
                    pose.y += v.linear_m_s * dt * pose.theta.sin();
                }
            }
        }
        (pose, false)
    }

    /// Steps until a quarter turn on the spot ends at the goal heading.
    fn quarter_turn_steps(braking: Option<f64>) -> usize {
        let mut p = params();
        p.turn_braking_rad_s2 = braking;
        let path = Path::from_points(vec![Point2::new(0.0, 0.0)]);
        let mut f = Follower::new(p, path, std::f64::consts::FRAC_PI_2);
        let mut pose = Pose2::new(0.0, 0.0, 0.0);
        for step in 0..1000 {
            match f.step(&pose) {
                FollowStep::Arrived => {
                    assert!(
                        (pose.theta - std::f64::consts::FRAC_PI_2).abs() <= p.heading_tolerance_rad
                    );
                    return step;
                }
                FollowStep::Drive(v) => {
                    assert!(v.angular_rad_s.abs() <= p.max_angular_rad_s + 1e-12);
                    assert_eq!(v.linear_m_s, 0.0);
                    pose.theta += v.angular_rad_s * 0.05;
                }
            }
        }
        panic!("the turn never ended");
    }

    #[test]
    fn a_braked_turn_on_the_spot_is_quicker_than_a_proportional_one() {
        let proportional = quarter_turn_steps(None);
        let braked = quarter_turn_steps(Some(1.5));
        // Full rate for all but the last ~0.3 rad: 1.42 rad at 1 rad/s is 28 steps.
        assert!(braked < proportional, "{braked} vs {proportional}");
        assert!(braked <= 33, "{braked}");
    }

    #[test]
    fn follows_an_l_shaped_path_and_ends_at_goal_heading() {
        let path = Path::from_points(vec![
            Point2::new(0.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 2.0),
        ]);
        let mut f = Follower::new(params(), path, std::f64::consts::PI);
        let (pose, arrived) = drive(&mut f, Pose2::new(0.0, 0.0, 0.0), 2000);
        assert!(arrived, "{pose:?} {}", f.remaining_m());
        assert!(
            (pose.position() - Point2::new(2.0, 2.0)).norm() <= 0.12,
            "{pose:?}"
        );
        assert!(wrap_angle(pose.theta - std::f64::consts::PI).abs() <= 0.1);
    }

    #[test]
    fn precise_mode_keeps_closer_to_a_sharp_corner() {
        let corner = Point2::new(2.0, 0.0);
        let path = Path::from_points(vec![Point2::new(0.0, 0.0), corner, Point2::new(2.0, 2.0)]);
        let closest = |precise: bool| {
            let mut f = Follower::new(params(), path.clone(), std::f64::consts::FRAC_PI_2);
            f.set_precise(precise);
            let mut pose = Pose2::new(0.0, 0.0, 0.0);
            let mut best = f64::INFINITY;
            for _ in 0..2000 {
                let FollowStep::Drive(v) = f.step(&pose) else {
                    break;
                };
                pose.theta += v.angular_rad_s * 0.05;
                pose.x += v.linear_m_s * 0.05 * pose.theta.cos();
                pose.y += v.linear_m_s * 0.05 * pose.theta.sin();
                best = best.min((pose.position() - corner).norm());
            }
            best
        };
        assert!(
            closest(true) < 0.5 * closest(false),
            "{} vs {}",
            closest(true),
            closest(false)
        );
    }

    #[test]
    fn turns_on_the_spot_when_the_path_is_behind() {
        let path = Path::from_points(vec![Point2::new(0.0, 0.0), Point2::new(-2.0, 0.0)]);
        let mut f = Follower::new(params(), path, 0.0);
        match f.step(&Pose2::new(0.0, 0.0, 0.0)) {
            FollowStep::Drive(v) => {
                assert_eq!(v.linear_m_s, 0.0);
                assert!(v.angular_rad_s.abs() > 0.0);
            }
            FollowStep::Arrived => panic!("not there yet"),
        }
    }
}
