//! What leaves the engine as files: the semantic map export (`--map-out`, documented in
//! docs/map-export.md). Only this side of the engine knows JSON.

pub mod map_server;
pub mod semantic_map;

pub use semantic_map::{SemanticMap, FORMAT, VERSION};
