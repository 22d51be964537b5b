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
    mut each_step: impl FnMut(&mut Stepper),
) -> Result<Option<ReturnHomeReport>, MissionError> {
    if stepper.engine.return_leg().is_none() {
        return Ok(None);
    }
    let (start_s, start_m) = (stepper.sim.time_s(), stepper.sim.distance_travelled_m());
    let home = stepper.engine.home();
    while stepper.engine.outcome().is_none() && stepper.sim.time_s() - start_s < MAX_RETURN_S {
        stepper.step()?;
        each_step(stepper);
    }
    if stepper.engine.outcome().is_none() {
        stepper.stop_robot()?;
    }
    let truth = stepper.sim.true_pose();
    let final_error_m = home.map_or(f64::NAN, |h| (truth.x - h.x).hypot(truth.y - h.y));
    let reached = stepper.engine.return_leg().is_some_and(|l| l.reached);
    Ok(Some(ReturnHomeReport {
        distance_m: stepper.sim.distance_travelled_m() - start_m,
        time_s: stepper.sim.time_s() - start_s,
        final_error_m,
        reached,
    }))
}
