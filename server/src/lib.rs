//! Mission control for autonomous indoor exploration robots.
//!
//! The exploration engine itself is the `engine` crate (sans-IO); this crate runs it.
//!
//! - [`mission`]: a headless mission (simulator + engine) run as fast as the machine allows,
//!   and its figures against ground truth.
//! - [`experiment`]: many missions in parallel, their results as CSV, summary and plots.
//! - [`export`]: the semantic map export (JSON).
//! - [`cli`]: the `mission-control` command line; [`recognise_cli`]: its `recognise`
//!   subcommand (the OpenCV recogniser on a camera or video file).

pub mod cli;
pub mod experiment;
pub mod export;
pub mod mission;
pub mod recognise_cli;
pub mod replay;
pub mod serve;
pub mod serve_cli;
pub mod snapshot;
