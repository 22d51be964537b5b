//! `mission-control`: serves the operator's page and API (default), runs missions and
//! experiments headless, lists worlds.

use std::process::ExitCode;

use clap::Parser;
use server::cli::{self, Cli, Command, UsageError};

fn main() -> ExitCode {
    // Mesa's Vulkan device-select layer connects to a display server to rank GPUs, and
    // prints an error on headless machines. Off-screen rendering needs no display, and the
    // renderer picks its adapter itself. Set before any thread starts; a user's own value wins.
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            // One line, like every other usage error: clap's first paragraph (a missing
            // argument is named on the lines after the first); `--help` has the rest.
            let text = e.to_string();
            let first: Vec<&str> = text
                .lines()
                .map(str::trim)
                .take_while(|l| !l.is_empty())
                .collect();
            let first = if first.is_empty() {
                "error: invalid arguments".to_string()
            } else {
                first.join(" ")
            };
            eprintln!("{first} (see --help)");
            return ExitCode::from(2);
        }
        Err(e) => {
            // --help and --version: clap prints them and exits 0.
            e.exit()
        }
    };
    let outcome = match &cli.command {
        None => server::cli::serve::serve(&server::cli::serve::ServeArgs::default()),
        Some(Command::Serve(args)) => server::cli::serve::serve(args),
        Some(Command::Run(args)) => cli::run::run(args),
        Some(Command::Experiment(args)) => server::experiment::run(args),
        Some(Command::Worlds) => cli::list_worlds(),
        Some(Command::GenerateWorld(args)) => cli::generate_world::run(args),
        Some(Command::ReplayLog(args)) => server::replay::run(args),
        Some(Command::Recognise(args)) => server::cli::recognise::run(args),
        Some(Command::Replay(args)) => cli::mcap::replay(args),
        Some(Command::McapInfo(args)) => cli::mcap::info(args),
    };
    match outcome {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Usage errors (bad world file, bad flag) exit 2 like clap's own; others 1.
            let code = if e.downcast_ref::<UsageError>().is_some() {
                2
            } else {
                1
            };
            eprintln!("error: {e:#}");
            ExitCode::from(code)
        }
    }
}
