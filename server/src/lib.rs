//! Mission control for autonomous indoor exploration robots: everything around the
//! exploration engine (the `engine` crate, sans-IO).
//!
//! - [`runner`]: the headless runner, a mission (simulator + engine) as fast as the machine
//!   allows, and its figures against ground truth (the result JSON).
//! - [`serve`]: the server (REST, WebSocket, the page) hosting a mission and its robot.
//! - [`foxglove`]: the Foxglove live view of the server's missions (channels, services).
//! - [`experiment`]: many missions in parallel, their results as CSV, summary and plots.
//! - [`export`]: the semantic map export (JSON) and map_server files.
//! - [`snapshot`]: PNG snapshots of the map through the renderer.
//! - [`replay`]: a CARMEN laser log through the engine's localisation.
//! - [`report`]: the mission report, one HTML page for the building's owner.
//! - [`saved_state`]: a mission's state on disk, to continue it or to start on its map.
//! - [`cli`]: the `mission-control` command line, one file per subcommand.

pub mod cli;
pub mod experiment;
pub mod export;
pub mod foxglove;
pub mod recording;
pub mod replay;
pub mod report;
pub mod runner;
pub mod saved_state;
pub mod serve;
pub mod snapshot;
