//! The mission that continues a saved one: its world (found again by the caller), strategy,
//! seed, engine and simulator settings and zones, all as saved.

use std::sync::Arc;

use drivers::World;

use super::SavedMission;
use crate::runner::{MissionSpec, MissionStart};

pub fn to_continue(saved: SavedMission, world: World) -> MissionSpec {
    let strategy = engine::Strategy::parse(&saved.strategy).unwrap_or(engine::Strategy::Custom);
    let mut spec = MissionSpec::new(world, strategy, saved.seed);
    spec.strategy_name = saved.strategy.clone();
    spec.engine = saved.engine_config.clone();
    spec.weights = saved.engine_config.weights;
    if let Some((sim, _)) = &saved.sim {
        spec.sim = sim.clone();
    }
    spec.zones = saved.state.zones.clone();
    spec.start = MissionStart::Resume(Arc::new(saved));
    spec
}
