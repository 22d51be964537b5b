//! End-to-end tests: whole missions on the built-in worlds, and the command line.

mod cli;
mod missions;
mod support;
