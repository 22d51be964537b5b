//! The operator's one-off goal: "go there (and face this way)". While one is set, exploration
//! and the improvement phase make no decisions; the robot drives there, turns to the heading,
//! reports it, and stands until the operator resumes exploration (or cancels the goal and
//! resumes later). A goal the robot cannot stand on is refused with the reason.

use drivers::{ActuatorCommand, Pose2, VelocityCommand};
use nalgebra::Point2;
use serde::Serialize;

use super::{
    Engine, EngineEvent, GoalOutcome, Navigation, Purpose, State, VisitOutcome, MAX_POSE_COORD_M,
};
use crate::map::grid::Occupancy;
use crate::planning::costmap::Traversal;
use crate::planning::follower::Follower;

/// How close to the operator's goal the robot stops, by its own pose estimate, metres.
const OPERATOR_GOAL_TOLERANCE_M: f64 = 0.05;

/// Why an operator goal was refused. The texts are shown to the operator as they are.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GoToError {
    #[error("the goal is not a finite position within {MAX_POSE_COORD_M} m of the map's origin")]
    NotFinite,
    #[error("the goal ({x:.2}, {y:.2}) m is outside the map")]
    OutsideMap { x: f64, y: f64 },
    #[error("the goal ({x:.2}, {y:.2}) m is in a wall")]
    InWall { x: f64, y: f64 },
    #[error("the goal ({x:.2}, {y:.2}) m has not been mapped yet")]
    Unmapped { x: f64, y: f64 },
    /// The costmap blocks the goal: too close to an obstacle for the footprint with the
    /// planner's margin, or in a keep-out zone (keep-outs are lethal in the costmap).
    #[error("the goal ({x:.2}, {y:.2}) m is too close to an obstacle (the robot needs {clearance_m:.2} m of clearance) or in a keep-out zone")]
    Blocked { x: f64, y: f64, clearance_m: f64 },
    #[error("the goal ({x:.2}, {y:.2}) m cannot be reached from where the robot is")]
    Unreachable { x: f64, y: f64 },
    #[error("the robot has not taken its first look around yet: try again in a moment")]
    NotStarted,
    #[error("the mission's work is done: the robot is returning home or has finished")]
    MissionOver,
    #[error("no operator goal is set")]
    NoGoal,
    #[error("the home pose must be finite and within {MAX_POSE_COORD_M} m of the map's origin")]
    BadHome,
}

/// What the operator's goal is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalKind {
    /// A point the operator chose.
    Point,
    /// Home, on the operator's request.
    Home,
    /// Home, at the end of the mission (`EngineConfig::return_home`).
    HomeAtEnd,
}

/// Where the operator's goal stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalStatus {
    Driving,
    Reached,
    /// Given up on the way (the way closed, or no progress for too long).
    Failed,
    Cancelled,
}

/// The operator's goal, as the status reports it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OperatorGoal {
    pub kind: GoalKind,
    pub x: f64,
    pub y: f64,
    /// The heading to turn to at the goal; `None`: the heading it arrives with.
    pub theta: Option<f64>,
    pub status: GoalStatus,
    pub set_at_s: f64,
}

/// The engine's operator part: the goal, home, and the return at the end.
#[derive(Debug, Clone, Default)]
pub(super) struct OperatorState {
    pub(super) goal: Option<OperatorGoal>,
    /// The operator's dock; `None`: the first pose of the mission.
    pub(super) dock: Option<Pose2>,
    pub(super) start: Option<Pose2>,
    /// The mission's own outcome once its work is done and the robot is driving home.
    pub(super) work_outcome: Option<Outcome>,
    /// When the return at the end set off, and how it ended.
    pub(super) return_leg: Option<ReturnLeg>,
    /// A cancel outside a frame: the stop goes out with the next tick's commands.
    pub(super) stop_pending: bool,
}

use super::Outcome;

/// The return home at the end of a mission, as the engine saw it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReturnLeg {
    pub started_s: f64,
    /// `None` while driving.
    pub ended_s: Option<f64>,
    pub reached: bool,
}

impl Engine {
    /// Sends the robot to (`x`, `y`) in the map, turning to `theta` there when given.
    /// Exploration waits from now until [`Engine::resume_exploration`].
    pub fn go_to(&mut self, x: f64, y: f64, theta: Option<f64>) -> Result<(), GoToError> {
        let before = self.phase();
        self.set_operator_goal(GoalKind::Point, x, y, theta)?;
        self.tell_phase_change(before);
        Ok(())
    }

    /// A call from outside a frame changed the phase: `handle` would not see it.
    pub(super) fn tell_phase_change(&mut self, before: super::MissionPhase) {
        let phase = self.phase();
        if phase != before {
            let t_s = self.now.now_s;
            self.events.push(EngineEvent::PhaseChanged { t_s, phase });
        }
    }

    /// The operator's goal, if one is set (driving, reached, failed or cancelled).
    pub fn operator_goal(&self) -> Option<OperatorGoal> {
        self.operator.goal
    }

    /// Stops the robot where it is; exploration stays paused until resumed.
    pub fn cancel_goal(&mut self) -> Result<(), GoToError> {
        let goal = self.operator.goal.as_mut().ok_or(GoToError::NoGoal)?;
        if goal.kind == GoalKind::HomeAtEnd {
            return Err(GoToError::MissionOver);
        }
        if goal.status == GoalStatus::Driving {
            goal.status = GoalStatus::Cancelled;
            self.state = State::Operator;
            self.operator.stop_pending = true;
            self.events.push(EngineEvent::OperatorGoalCancelled {
                t_s: self.now.now_s,
            });
        }
        Ok(())
    }

    /// Clears the operator's goal: the mission decides again at the next odometry frame,
    /// where it left off (exploring, or the improvement phase).
    pub fn resume_exploration(&mut self) -> Result<(), GoToError> {
        match self.operator.goal {
            None => Err(GoToError::NoGoal),
            Some(g) if g.kind == GoalKind::HomeAtEnd => Err(GoToError::MissionOver),
            Some(_) => {
                let before = self.phase();
                self.operator.goal = None;
                self.state = State::Operator;
                self.events.push(EngineEvent::ExplorationResumed {
                    t_s: self.now.now_s,
                });
                self.tell_phase_change(before);
                Ok(())
            }
        }
    }

    pub(super) fn set_operator_goal(
        &mut self,
        kind: GoalKind,
        x: f64,
        y: f64,
        theta: Option<f64>,
    ) -> Result<(), GoToError> {
        let finite = |v: f64| v.is_finite() && v.abs() <= MAX_POSE_COORD_M;
        if !(finite(x) && finite(y) && theta.is_none_or(f64::is_finite)) {
            return Err(GoToError::NotFinite);
        }
        if self.operator.work_outcome.is_some() && kind != GoalKind::HomeAtEnd {
            return Err(GoToError::MissionOver);
        }
        match self.state {
            State::Finished(_) => return Err(GoToError::MissionOver),
            State::Starting | State::Spinning { .. } => return Err(GoToError::NotStarted),
            _ => {}
        }
        let pose = self.now.pose.ok_or(GoToError::NotStarted)?;
        let goal = Point2::new(x, y);
        let path = self.plan_operator_goal(&pose, goal)?;
        let heading_rad = theta.unwrap_or_else(|| arrival_heading(path.points(), &pose));
        self.interrupt_current_work();
        self.operator.goal = Some(OperatorGoal {
            kind,
            x,
            y,
            theta: theta.map(drivers::wrap_angle),
            status: GoalStatus::Driving,
            set_at_s: self.now.now_s,
        });
        self.events.push(EngineEvent::OperatorGoalSet {
            t_s: self.now.now_s,
            goal_kind: kind,
            x,
            y,
            theta,
        });
        self.scratch.last_candidates.clear();
        self.state = State::Navigating(Navigation {
            best_remaining_m: path.length_m(),
            follower: Follower::new(self.operator_follower_params(), path, heading_rad),
            purpose: Purpose::Operator,
            heading_rad,
            last_progress_s: self.now.now_s,
            blocked_since_s: None,
            backing_until_s: None,
            precise_until_s: f64::NEG_INFINITY,
        });
        Ok(())
    }

    /// The follower's settings for the operator's goals: the position tolerance tightened,
    /// because the operator asks for a place ("within 0.2 m of home") where exploration
    /// only needs a view (its 0.12 m tolerance plus the pose error ended 0.11-0.13 m off).
    pub(super) fn operator_follower_params(&self) -> crate::planning::follower::FollowerParams {
        let mut params = self.setup.follower_params;
        params.goal_tolerance_m = params.goal_tolerance_m.min(OPERATOR_GOAL_TOLERANCE_M);
        params
    }

    /// The checks a goal must pass, and the path to it over the current map.
    fn plan_operator_goal(
        &mut self,
        pose: &Pose2,
        goal: Point2<f64>,
    ) -> Result<crate::planning::path::Path, GoToError> {
        let (x, y) = (goal.x, goal.y);
        let g = *self.map.grid.geometry();
        let cell = g.cell_of(goal);
        if g.index(cell).is_none() {
            return Err(GoToError::OutsideMap { x, y });
        }
        let state = self.map.grid.state(cell);
        if state == Occupancy::Occupied || self.occupied_within(goal, self.setup.spec.radius_m) {
            return Err(GoToError::InWall { x, y });
        }
        if state == Occupancy::Unknown {
            return Err(GoToError::Unmapped { x, y });
        }
        self.prepare_travel(pose);
        let costmap = &self.scratch.costmap;
        let cg = *costmap.geometry();
        // Goals must be clear by the inflation radius: the replanner and the path check hold
        // every goal to it, so a goal closer than that would be given up on the way.
        let clear = cg
            .index(cg.cell_of(goal))
            .is_some_and(|i| costmap.traversal(i) == Traversal::Clear);
        if !clear {
            return Err(GoToError::Blocked {
                x,
                y,
                clearance_m: self.setup.costmap_params.inflation_radius_m,
            });
        }
        let cells = self
            .scratch
            .travel
            .path_to(goal)
            .ok_or(GoToError::Unreachable { x, y })?;
        Ok(self.path_along(&cells, goal))
    }

    /// What the robot was doing is given up: an exploration goal is recorded as interrupted,
    /// an improvement visit as undecided (the object keeps its remaining visits).
    fn interrupt_current_work(&mut self) {
        let t_s = self.now.now_s;
        match &self.state {
            State::Navigating(Navigation {
                purpose: Purpose::Explore(index),
                ..
            }) => {
                let index = *index;
                self.record.goals[index].outcome = GoalOutcome::Interrupted;
                self.events
                    .push(EngineEvent::GoalInterrupted { t_s, goal: index });
            }
            State::Navigating(Navigation {
                purpose: Purpose::Improve(visit),
                ..
            }) => {
                let visit = *visit;
                self.close_visit(visit, VisitOutcome::Undecided);
            }
            State::Looking(look) => {
                if let Some(visit) = look.current_visit() {
                    self.close_visit(visit, VisitOutcome::Undecided);
                }
            }
            _ => {}
        }
    }

    /// The operator's goal was reached: the robot stands there.
    pub(super) fn operator_arrived(&mut self) -> (State, Vec<ActuatorCommand>) {
        self.end_operator_goal(GoalStatus::Reached)
    }

    /// The operator's goal was given up on the way.
    pub(super) fn operator_failed(&mut self) -> (State, Vec<ActuatorCommand>) {
        self.end_operator_goal(GoalStatus::Failed)
    }

    fn end_operator_goal(&mut self, status: GoalStatus) -> (State, Vec<ActuatorCommand>) {
        let t_s = self.now.now_s;
        let Some(goal) = self.operator.goal.as_mut() else {
            // No goal (resumed meanwhile): nothing to report.
            return (State::Operator, vec![ActuatorCommand::Stop]);
        };
        goal.status = status;
        let goal = *goal;
        let pose = self.now.pose.unwrap_or_default();
        let error_m = (pose.x - goal.x).hypot(pose.y - goal.y);
        self.events.push(match status {
            GoalStatus::Reached => EngineEvent::OperatorGoalReached {
                t_s,
                goal_kind: goal.kind,
                error_m,
            },
            _ => EngineEvent::OperatorGoalFailed {
                t_s,
                goal_kind: goal.kind,
                error_m,
            },
        });
        if goal.kind == GoalKind::HomeAtEnd {
            return self.end_return_leg(status == GoalStatus::Reached);
        }
        (
            State::Operator,
            vec![ActuatorCommand::Velocity(VelocityCommand::STOP)],
        )
    }

    /// Standing at (or short of) the operator's goal; once it is cleared, the mission's
    /// next goal.
    pub(super) fn operator_wait(&mut self, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        if self.operator.goal.is_some() {
            let stop = std::mem::take(&mut self.operator.stop_pending);
            let commands = if stop {
                vec![ActuatorCommand::Velocity(VelocityCommand::STOP)]
            } else {
                Vec::new()
            };
            return (State::Operator, commands);
        }
        self.operator.stop_pending = false;
        self.next_goal(pose)
    }
}

/// The heading the path arrives with: along its last stretch, or the robot's own when the
/// goal is where it stands.
fn arrival_heading(points: &[Point2<f64>], pose: &Pose2) -> f64 {
    let goal = points.last().copied().unwrap_or(pose.position());
    let from = points
        .iter()
        .rev()
        .find(|p| (goal - **p).norm() > 0.05)
        .copied()
        .unwrap_or(pose.position());
    let d = goal - from;
    if d.norm() > 0.05 {
        d.y.atan2(d.x)
    } else {
        pose.theta
    }
}
