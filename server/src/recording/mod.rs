//! Mission logs: every mission as an MCAP file (docs/mcap.md) that Foxglove and the `mcap`
//! CLI open, and that `mission-control replay` feeds back through the engine.
//!
//! - [`recorder`]: the mission's handle, a bounded queue to the writer thread ([`writer`]).
//! - [`channels`], [`messages`]: the log's own channels, their JSON messages and schemas.
//! - [`sink`]: the foxglove SDK sink that puts a `foxglove::Context`'s channels in the file.
//! - [`reader`]: bounded front-to-back reading; [`replay`]: the engine over the frames;
//!   [`digest`]: what a replay compares at the end; [`header`]: what a log starts with.
//! - [`files`]: the record directory (names, listing); [`source`]: a log as a robot driver.

pub mod channels;
pub mod digest;
pub mod files;
pub mod header;
pub mod messages;
pub mod reader;
pub mod recorder;
pub mod replay;
pub mod sink;
pub mod source;
mod writer;

pub use header::mission_header;
pub use recorder::{MissionHeader, Queue, Recorder, RecordingStatus};
pub use sink::McapSink;

#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("{0}: {1}")]
    Io(String, #[source] std::io::Error),
    #[error("{0}: {1}")]
    Mcap(String, #[source] mcap::McapError),
    #[error("{0}: not a readable MCAP file: {1}")]
    NotMcap(String, String),
    #[error("{0}: not a mission log: {1}")]
    Foreign(String, String),
    #[error("{0}: recording failed: {1}")]
    Writer(String, String),
}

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
