//! The `mission-control` command line: one file per subcommand, and the error that means
//! "the user asked for something wrong" (exit status 2).

use clap::{Parser, Subcommand};

pub mod generate_world;
pub mod mcap;
pub mod recognise;
pub mod run;
pub mod run_state;
pub mod serve;
mod usage;

pub use run::{
    list_worlds, mission_spec, parse_odometry_noise, parse_planner, snapshot_request, RunArgs,
};
pub use usage::UsageError;

#[derive(Debug, Parser)]
#[command(
    name = "mission-control",
    version,
    about = "Mission control for autonomous indoor exploration robots"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the operator's page, the REST API and the live stream, with a simulated robot
    /// (the default when no subcommand is given).
    Serve(Box<serve::ServeArgs>),
    /// Run one whole mission headless, as fast as the machine allows.
    Run(Box<run::RunArgs>),
    /// Run every (world, strategy, seed) of an experiment headless, in parallel, and write
    /// their results, a CSV, a summary and plots (docs/experiments.md).
    Experiment(Box<crate::experiment::ExperimentArgs>),
    /// List the built-in worlds.
    Worlds,
    /// Generate an office-like building of a given floor area from a seed, as a world JSON
    /// file (docs/worlds.md, "Generated buildings").
    GenerateWorld(Box<generate_world::GenerateWorldArgs>),
    /// Replay a CARMEN laser log with drifting odometry through the engine's localisation
    /// and mapping: trajectory error with and without scan matching (JSON on stdout).
    ReplayLog(Box<crate::replay::ReplayArgs>),
    /// Replay a mission log (MCAP, `run --mcap`, `serve --record`) through the engine and
    /// check that it makes the same commands, decisions and map (docs/mcap.md); exit 1 at
    /// the first divergence, 2 for a file that is not a readable mission log.
    Replay(Box<mcap::ReplayArgs>),
    /// Say what an MCAP file holds: channels, counts, duration, whether it ended cleanly or
    /// was cut off and how many chunks read.
    McapInfo(Box<mcap::McapInfoArgs>),
    /// Run the OpenCV object recogniser on a camera, stream or video file: one JSON line of
    /// detections per frame (docs/object-library.md).
    Recognise(Box<recognise::RecogniseArgs>),
}
