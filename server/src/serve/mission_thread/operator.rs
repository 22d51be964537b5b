//! The operator's goal and home, on the mission thread: each command goes to the engine
//! (which refuses a goal it cannot reach, with the reason) and is logged as the operator's.
//! None of them touches the hold: a paused or e-stopped mission takes a goal and drives to
//! it once it runs again.

use super::super::error::ApiError;
use super::super::messages::EventKind;
use super::super::served::Mission;
use super::MissionThread;
use crate::recording::operator_input::OperatorInput;
use drivers::Pose2;
use engine::GoToError;

/// What the operator asks of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatorCommand {
    /// Go to (`x`, `y`) in the map, facing `theta` there when given.
    GoTo {
        x: f64,
        y: f64,
        theta: Option<f64>,
    },
    /// Stop short of the goal; exploration stays paused.
    Cancel,
    /// Clear the goal: exploration goes on.
    Explore,
    ReturnHome,
    SetHome(Pose2),
    /// Where the robot stands on the known map, while the mission waits for it.
    SetPose(Pose2),
}

/// Refused goals: 422 when the goal itself is the problem, 409 when the mission's state is.
fn refused(e: &GoToError) -> ApiError {
    match e {
        GoToError::NotStarted | GoToError::MissionOver | GoToError::NoGoal => {
            ApiError::conflict(e.to_string())
        }
        _ => ApiError::unprocessable(e.to_string()),
    }
}

impl MissionThread {
    pub(super) fn operator(
        &mut self,
        command: OperatorCommand,
    ) -> Result<Option<(EventKind, String)>, ApiError> {
        let m = self
            .mission
            .as_mut()
            .filter(|m| m.hold.is_active())
            .ok_or_else(|| ApiError::conflict("no mission is running"))?;
        if matches!(m.drive, super::super::drive::Drive::Replay(_)) {
            return Err(ApiError::conflict(
                "a replay plays its log back: the robot cannot be sent anywhere",
            ));
        }
        let applied = apply(m, command)?;
        m.record_operator_input(recorded(command));
        Ok(applied)
    }
}

/// The command as the mission log keeps it, for a replay to apply again.
fn recorded(command: OperatorCommand) -> OperatorInput {
    match command {
        OperatorCommand::GoTo { x, y, theta } => OperatorInput::GoTo { x, y, theta },
        OperatorCommand::Cancel => OperatorInput::CancelGoal,
        OperatorCommand::Explore => OperatorInput::Explore,
        OperatorCommand::ReturnHome => OperatorInput::ReturnHome,
        OperatorCommand::SetHome(pose) => OperatorInput::SetHome { pose },
        OperatorCommand::SetPose(pose) => OperatorInput::SetPose { pose },
    }
}

fn apply(
    m: &mut Mission,
    command: OperatorCommand,
) -> Result<Option<(EventKind, String)>, ApiError> {
    let engine = &mut m.engine;
    let (kind, message) = match command {
        OperatorCommand::GoTo { x, y, theta } => {
            engine.go_to(x, y, theta).map_err(|e| refused(&e))?;
            let facing = theta.map_or_else(String::new, |t| format!(", facing {t:.2} rad"));
            (
                EventKind::OperatorGoalSet,
                format!("operator: go to ({x:.2}, {y:.2}) m{facing}; exploration waits"),
            )
        }
        OperatorCommand::Cancel => {
            engine.cancel_goal().map_err(|e| refused(&e))?;
            (
                EventKind::OperatorGoalCancelled,
                "operator: goal cancelled, the robot stops; exploration waits".into(),
            )
        }
        OperatorCommand::Explore => {
            engine.resume_exploration().map_err(|e| refused(&e))?;
            (
                EventKind::ExplorationResumed,
                "operator: exploration resumed".into(),
            )
        }
        OperatorCommand::ReturnHome => {
            engine.return_home().map_err(|e| refused(&e))?;
            let home = engine.home().unwrap_or_default();
            (
                EventKind::OperatorGoalSet,
                format!(
                    "operator: return home to ({:.2}, {:.2}) m; exploration waits",
                    home.x, home.y
                ),
            )
        }
        OperatorCommand::SetHome(pose) => {
            engine.set_home(pose).map_err(|e| refused(&e))?;
            (
                EventKind::HomeSet,
                format!(
                    "operator: home set to ({:.2}, {:.2}) m, facing {:.2} rad",
                    pose.x, pose.y, pose.theta
                ),
            )
        }
        OperatorCommand::SetPose(pose) => {
            engine.set_pose_in_map(pose).map_err(|e| match e {
                engine::SetPoseError::NotAwaiting => ApiError::conflict(e.to_string()),
                engine::SetPoseError::OutOfRange { .. } => ApiError::unprocessable(e.to_string()),
            })?;
            (
                EventKind::PoseSet,
                format!(
                    "operator: the robot stands at ({:.2}, {:.2}) m, facing {:.2} rad; the mission starts",
                    pose.x, pose.y, pose.theta
                ),
            )
        }
    };
    Ok(Some((kind, message)))
}
