//! A mission's log, started and ended: a headless run's (`run --mcap`) and a served
//! mission's (`serve --record`).

use super::{channels, digest, files, mission_header, Recorder, RecordingError, RecordingStatus};

/// Starts the log of a headless mission (`run --mcap`).
pub fn start_run(
    path: &std::path::Path,
    spec: &crate::runner::MissionSpec,
    stepper: &crate::runner::Stepper,
) -> Result<Recorder, RecordingError> {
    let label = path.display().to_string();
    let header = mission_header(
        "run",
        spec,
        stepper.engine.config(),
        drivers::RobotDriver::spec(&stepper.sim),
        Some(&spec.world),
    )
    .map_err(|e| RecordingError::Writer(label, e.to_string()))?;
    Recorder::create(path, &header)
}

/// Ends the log of a headless mission: the engine's figures and the result JSON.
pub fn finish_run(
    recorder: Recorder,
    engine: &engine::Engine,
    result: &crate::runner::MissionResult,
) -> Result<RecordingStatus, RecordingError> {
    let label = recorder.path().display().to_string();
    let result_json = serde_json::to_vec_pretty(result)
        .map_err(|e| RecordingError::Writer(label, e.to_string()))?;
    recorder.finish(
        digest::engine_figures(engine),
        vec![(channels::ATTACH_RESULT.to_string(), result_json)],
    )
}

/// Starts the log of served mission `id` in `dir` (`serve --record`), named by its start
/// and the mission; `world` is the simulator's, `None` for a real robot.
pub fn start_served(
    dir: &std::path::Path,
    id: u64,
    label: &str,
    spec: &crate::runner::MissionSpec,
    engine: &engine::Engine,
    robot: &drivers::RobotSpec,
    world: Option<&drivers::World>,
) -> Result<Recorder, RecordingError> {
    let path = dir.join(files::file_name(std::time::SystemTime::now(), id, label));
    let label_s = path.display().to_string();
    let mut header = mission_header("serve", spec, engine.config(), robot, world)
        .map_err(|e| RecordingError::Writer(label_s, e.to_string()))?;
    header.metadata.insert("mission_id".into(), id.to_string());
    header.metadata.insert("label".into(), label.into());
    Recorder::create(&path, &header)
}
