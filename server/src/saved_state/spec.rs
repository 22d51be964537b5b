//! The mission that continues a saved one (its world found again by the caller, strategy,
//! seed, engine and simulator settings and zones, all as saved), and a new mission on a
//! saved one's map.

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

/// Makes the new mission `spec` start on `saved`'s map (its grid, view-map, objects, zones
/// and corrections), the robot where `at` says; refused, saying why, for a map of another
/// resolution than the mission's.
pub fn on_known_map(
    saved: SavedMission,
    spec: &mut MissionSpec,
    at: engine::PoseOnMap,
) -> Result<(), String> {
    let res = spec.engine.occupancy.resolution_m;
    let saved_res = saved.state.grid.geometry.resolution_m;
    if saved_res != res {
        return Err(format!(
            "the map's resolution is {saved_res} m, this mission's {res} m"
        ));
    }
    if spec.engine.localization.mode == engine::localization::LocalizationMode::Slam {
        return Err("a known map is not loaded under localization slam (the SLAM rebuilds its map from its own keyframes): use scan matching".into());
    }
    spec.zones = saved.state.zones.clone();
    spec.start = MissionStart::KnownMap(Arc::new(saved), at);
    Ok(())
}
