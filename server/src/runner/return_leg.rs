//! The return home at the end of a headless mission: stepped on after the mission's figures
//! are taken, measured against ground truth.

use serde::Serialize;

use super::{MissionError, Stepper};

/// The return leg may take this much simulated time at most, past the mission's own limit:
/// the engine gives a way without progress up in seconds, so this only bounds a robot that
/// keeps progressing without arriving.
pub const MAX_RETURN_S: f64 = 900.0;

/// The `return_home` block of the result JSON (docs/result-json.md).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ReturnHomeReport {
    /// Driven from the end of the mission's work to the end of the return.
    pub distance_m: f64,
    pub time_s: f64,
    /// The robot's true distance from home at the end (home as the engine knows it: the
    /// start pose, or the dock).
    pub final_error_m: f64,
    /// The engine reached home (within its goal tolerance, by its own pose estimate).
    pub reached: bool,
}

/// Steps `stepper` until its engine has finished the return home (or [`MAX_RETURN_S`]
/// passes), calling `each_step` after every step; `None` when the engine is not returning.
pub fn drive_home(
    stepper: &mut Stepper,
    each_step: impl FnMut(&mut Stepper),
) -> Result<Option<ReturnHomeReport>, MissionError> {
    if stepper.engine.return_leg().is_none() {
        return Ok(None);
    }
    let report = measured(stepper, each_step, |s| s.engine.outcome().is_none())?;
    let reached = stepper.engine.return_leg().is_some_and(|l| l.reached);
    Ok(Some(ReturnHomeReport { reached, ..report }))
}

/// A mission cut off by its time limit, its work not done, also drives home when the
/// engine is configured to (`EngineConfig::return_home`): sent home as the operator would,
/// stepped until it gets there or gives up (or [`MAX_RETURN_S`] passes). `None` when the
/// return is off or there is no home yet.
pub fn drive_home_after_timeout(
    stepper: &mut Stepper,
    each_step: impl FnMut(&mut Stepper),
) -> Result<Option<ReturnHomeReport>, MissionError> {
    if !stepper.engine.config().return_home || stepper.engine.return_home().is_err() {
        return Ok(None);
    }
    let driving = |s: &Stepper| {
        s.engine
            .operator_goal()
            .is_some_and(|g| g.status == engine::GoalStatus::Driving)
    };
    let report = measured(stepper, each_step, driving)?;
    let reached = stepper
        .engine
        .operator_goal()
        .is_some_and(|g| g.status == engine::GoalStatus::Reached);
    Ok(Some(ReturnHomeReport { reached, ..report }))
}

/// Steps while `going` (at most [`MAX_RETURN_S`]), stops the robot if it still goes, and
/// measures the leg against ground truth (`reached` left for the caller).
fn measured(
    stepper: &mut Stepper,
    mut each_step: impl FnMut(&mut Stepper),
    going: impl Fn(&Stepper) -> bool,
) -> Result<ReturnHomeReport, MissionError> {
    let (start_s, start_m) = (stepper.sim.time_s(), stepper.sim.distance_travelled_m());
    let home = stepper.engine.home();
    while going(stepper) && stepper.sim.time_s() - start_s < MAX_RETURN_S {
        stepper.step()?;
        each_step(stepper);
    }
    if going(stepper) || stepper.engine.outcome().is_none() {
        stepper.stop_robot()?;
    }
    let truth = stepper.sim.true_pose();
    Ok(ReturnHomeReport {
        distance_m: stepper.sim.distance_travelled_m() - start_m,
        time_s: stepper.sim.time_s() - start_s,
        final_error_m: home.map_or(f64::NAN, |h| (truth.x - h.x).hypot(truth.y - h.y)),
        reached: false,
    })
}
