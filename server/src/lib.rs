//! Mission control for autonomous indoor exploration robots.
//!
//! - [`engine`]: the sans-IO exploration engine.
//! - [`mission`]: a headless mission (simulator + engine) run as fast as the machine allows,
//!   and its figures against ground truth.
//! - [`cli`]: the `mission-control` command line.

pub mod cli;
pub mod engine;
pub mod mission;
