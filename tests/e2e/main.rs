//! End-to-end tests: whole missions on the built-in worlds, and the command line.

// A test binary: a failed expectation is a failed test.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod adversarial;
mod browser;
mod browser_corrections;
mod browser_report;
mod browser_zones;
mod cdp;
mod cli;
mod continue_mission;
mod corrections;
mod experiment;
mod foxglove;
mod generated_worlds;
mod golden_results;
mod known_map;
mod localization;
mod mission_logs;
mod missions;
mod operator;
mod operator_browser;
mod parameters;
mod report;
mod robot;
mod semantic;
mod server;
mod sharding;
mod snapshot;
mod support;
mod vision;
mod zones;
