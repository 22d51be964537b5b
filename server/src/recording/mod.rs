//! Mission logs: every mission as an MCAP file (docs/mcap.md) that Foxglove and the `mcap`
//! CLI open, and that `mission-control replay` feeds back through the engine.
//!
//! - [`recorder`]: the mission's handle, a bounded queue to the writer thread (`writer`).
//! - [`channels`], [`messages`]: the log's own channels, their JSON messages and schemas;
//!   [`operator_input`]: the operator's changes a replay applies again.
//! - [`sink`]: the foxglove SDK sink that puts a `foxglove::Context`'s channels in the file.
//! - [`reader`]: bounded front-to-back reading; [`replay`]: the engine over the frames;
//!   [`digest`]: what a replay compares at the end; [`header`]: what a log starts with;
//!   `mission`: a run's or a served mission's log, started and ended.
//! - [`files`]: the record directory (names, listing); [`source`]: a log as a robot driver.

pub mod channels;
pub mod digest;
pub mod files;
pub mod header;
pub mod messages;
mod mission;
pub mod operator_input;
pub mod reader;
pub mod recorder;
pub mod replay;
pub mod sink;
pub mod source;
mod writer;

pub use header::mission_header;
pub use mission::{finish_run, start_run, start_served};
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
