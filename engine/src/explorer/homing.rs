//! Home: the mission's first pose, or a dock the operator sets. The operator can send the
//! robot home at any time (an operator goal, `operator_goal.rs`); at the end of a mission
//! (`EngineConfig::return_home`) the robot drives home before the mission is finished: the
//! outcome stays the mission's own, the return is a leg of its own ([`ReturnLeg`]).

use drivers::{ActuatorCommand, Pose2};

use super::operator_goal::{GoToError, GoalKind, ReturnLeg};
use super::{Engine, EngineEvent, Outcome, State, MAX_POSE_COORD_M};

impl Engine {
    /// Home: the operator's dock, else the first pose of the mission (`None` before it).
    pub fn home(&self) -> Option<Pose2> {
        self.operator.dock.or(self.operator.start)
    }

    /// Sets the dock the robot returns to (in the map).
    pub fn set_home(&mut self, pose: Pose2) -> Result<(), GoToError> {
        let ok = pose.is_finite()
            && pose.x.abs() <= MAX_POSE_COORD_M
            && pose.y.abs() <= MAX_POSE_COORD_M;
        if !ok {
            return Err(GoToError::BadHome);
        }
        let pose = Pose2::new(pose.x, pose.y, drivers::wrap_angle(pose.theta));
        self.operator.dock = Some(pose);
        self.events.push(EngineEvent::HomeSet {
            t_s: self.now.now_s,
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
        });
        Ok(())
    }

    /// Sends the robot home (the operator's request): exploration waits, as for any
    /// operator goal.
    pub fn return_home(&mut self) -> Result<(), GoToError> {
        let home = self.home().ok_or(GoToError::NotStarted)?;
        let before = self.phase();
        self.set_operator_goal(GoalKind::Home, home.x, home.y, Some(home.theta))?;
        self.tell_phase_change(before);
        Ok(())
    }

    /// The mission's outcome once its work is done, while the robot returns home and after.
    pub fn work_outcome(&self) -> Option<Outcome> {
        self.operator.work_outcome.or(self.outcome())
    }

    /// The return home at the end of the mission, once it has set off.
    pub fn return_leg(&self) -> Option<ReturnLeg> {
        self.operator.return_leg
    }

    /// The first pose of the mission is home until the operator sets a dock.
    pub(super) fn remember_start(&mut self, pose: Pose2) {
        if self.operator.start.is_none() {
            self.operator.start = Some(pose);
        }
    }

    /// The mission's work is done: home first when configured (and home can be reached),
    /// then finished.
    pub(super) fn finish(&mut self, outcome: Outcome) -> (State, Vec<ActuatorCommand>) {
        self.scratch.last_candidates.clear();
        let first_end = self.operator.work_outcome.is_none();
        if first_end && self.setup.config.return_home {
            self.operator.work_outcome = Some(outcome);
            self.operator.goal = None;
            let t_s = self.now.now_s;
            self.operator.return_leg = Some(ReturnLeg {
                started_s: t_s,
                ended_s: None,
                reached: false,
            });
            self.events
                .push(EngineEvent::ReturningHome { t_s, outcome });
            let set = match self.home() {
                Some(home) => {
                    self.set_operator_goal(GoalKind::HomeAtEnd, home.x, home.y, Some(home.theta))
                }
                None => Err(GoToError::NotStarted),
            };
            match set {
                Ok(()) => {
                    let state = std::mem::replace(&mut self.state, State::Operator);
                    return (state, vec![ActuatorCommand::Pan { pan_rad: 0.0 }]);
                }
                Err(reason) => {
                    self.events.push(EngineEvent::ReturnRefused {
                        t_s,
                        reason: reason.to_string(),
                    });
                    return self.end_return_leg(false);
                }
            }
        }
        self.finished(self.operator.work_outcome.unwrap_or(outcome))
    }

    /// The return at the end is over, reached or not: the mission is finished.
    pub(super) fn end_return_leg(&mut self, reached: bool) -> (State, Vec<ActuatorCommand>) {
        if let Some(leg) = self.operator.return_leg.as_mut() {
            leg.ended_s = Some(self.now.now_s);
            leg.reached = reached;
        }
        let outcome = self.operator.work_outcome.unwrap_or(Outcome::Complete);
        self.finished(outcome)
    }

    fn finished(&mut self, outcome: Outcome) -> (State, Vec<ActuatorCommand>) {
        self.scratch.last_candidates.clear();
        (
            State::Finished(outcome),
            vec![ActuatorCommand::Stop, ActuatorCommand::Pan { pan_rad: 0.0 }],
        )
    }
}
