//! What the engine's examples and benches share.
pub mod sim_mission;
