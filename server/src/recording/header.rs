//! What a mission log starts with: the `mission` metadata and the attachments from which
//! replay rebuilds the engine (its exact configuration and robot) and a reader sees the
//! world.

use std::collections::BTreeMap;

use drivers::{RobotSpec, World};
use engine::EngineConfig;
use serde_json::json;

use super::channels;
use super::recorder::MissionHeader;
use crate::runner::MissionSpec;

/// The header of a mission of `spec` by an engine configured with `config` over `robot`;
/// `source` is `run` or `serve`, `world` is `None` for a real robot (no ground truth).
pub fn mission_header(
    source: &str,
    spec: &MissionSpec,
    config: &EngineConfig,
    robot: &RobotSpec,
    world: Option<&World>,
) -> Result<MissionHeader, serde_json::Error> {
    let mut metadata = BTreeMap::new();
    metadata.insert("source".into(), source.into());
    metadata.insert("world".into(), spec.world.name.clone());
    metadata.insert("strategy".into(), spec.strategy_name.clone());
    metadata.insert("planner".into(), config.planner.name().into());
    metadata.insert("seed".into(), spec.seed.to_string());
    // A served mission has no time limit (f64::MAX).
    let limit = if spec.max_sim_time_s < f64::MAX / 2.0 {
        spec.max_sim_time_s.to_string()
    } else {
        "none".into()
    };
    metadata.insert("max_sim_time_s".into(), limit);
    metadata.insert(
        "localization".into(),
        format!("{:?}", config.localization.mode),
    );
    metadata.insert("version".into(), env!("CARGO_PKG_VERSION").into());
    let mut attachments = vec![
        (
            channels::ATTACH_ENGINE_CONFIG.to_string(),
            serde_json::to_vec_pretty(config)?,
        ),
        (
            channels::ATTACH_ROBOT_SPEC.to_string(),
            serde_json::to_vec_pretty(robot)?,
        ),
    ];
    if !spec.zones.is_empty() {
        let body = crate::serve::zones::ZonesBody {
            zones: spec
                .zones
                .iter()
                .map(crate::serve::zones::ZoneJson::from)
                .collect(),
        };
        attachments.push((
            channels::ATTACH_ZONES.to_string(),
            serde_json::to_vec(&body)?,
        ));
    }
    if let Some(world) = world {
        attachments.push((
            channels::ATTACH_WORLD.to_string(),
            serde_json::to_vec(&world_json(world))?,
        ));
    }
    Ok(MissionHeader {
        metadata,
        attachments,
    })
}

/// The world as the simulator used it: walls (centre lines, metres), their thickness,
/// objects, rooms and the start pose (a map world's pixels are left out).
pub fn world_json(world: &World) -> serde_json::Value {
    json!({
        "name": world.name,
        "walls": world.walls,
        "wall_thickness_m": world.wall_thickness_m,
        "objects": world.objects,
        "rooms": world.rooms,
        "start": world.start,
    })
}
