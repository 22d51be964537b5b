//! `run --save-state DIR [--save-every S]`, `run --resume DIR` and `run --known-map DIR
//! [--start-pose x,y,theta]`: a headless mission saved, continued, or started on a saved map
//! (docs/saved-state.md).

use drivers::{SimResume, Simulator, World};
use engine::Engine;
use std::path::Path;

use super::run::RunArgs;
use super::UsageError;
use crate::runner::{MissionSpec, MissionStart};
use crate::saved_state::{self, SavedMission};

/// The mission `--resume DIR` continues: the world, strategy, seed and configuration are
/// the saved mission's; `--world` (when not the default) says where its world file is now,
/// and `--max-sim-time` is the whole mission's, saved part included.
pub fn resumed_spec(args: &RunArgs, dir: &Path) -> Result<MissionSpec, UsageError> {
    let saved = saved_state::load(dir).map_err(|e| UsageError(format!("--resume: {e}")))?;
    if saved.sim.is_none() {
        return Err(UsageError(format!(
            "--resume {}: a real robot's mission (no simulator state): continue it with serve --robot",
            dir.display()
        )));
    }
    let world_arg = if args.world == RunArgs::default().world {
        saved.world.clone()
    } else {
        args.world.clone()
    };
    let world = World::resolve(&world_arg, None)
        .map_err(|e| UsageError(format!("--resume {}: world: {e}", dir.display())))?;
    let mut spec = saved_state::spec::to_continue(saved, world);
    spec.max_sim_time_s = args.max_sim_time;
    Ok(spec)
}

/// `--known-map DIR`: the new mission `spec` starts on the saved map, the robot at
/// `--start-pose` in it, or found there by its first scan (the run fails, saying why, when
/// no place or two fit it).
pub fn on_known_map(args: &RunArgs, dir: &Path, spec: &mut MissionSpec) -> Result<(), UsageError> {
    let saved = saved_state::load(dir).map_err(|e| UsageError(format!("--known-map: {e}")))?;
    let at = args
        .start_pose
        .map_or(engine::PoseOnMap::Locate, engine::PoseOnMap::Told);
    saved_state::spec::on_known_map(saved, spec, at)
        .map_err(|e| UsageError(format!("--known-map {}: {e}", dir.display())))
}

/// The mission now, to save: `world` as the command line gave it.
pub fn saved_now(
    spec: &MissionSpec,
    world: &str,
    sim: &Simulator,
    engine: &Engine,
    reason: &str,
) -> SavedMission {
    SavedMission {
        state: engine.mission_state(),
        world: world.to_string(),
        strategy: spec.strategy_name.clone(),
        seed: spec.seed,
        engine_config: engine.config().clone(),
        sim: Some((
            spec.sim.clone(),
            SimResume {
                pose: sim.true_pose(),
                steps: sim.steps(),
                distance_m: sim.distance_travelled_m(),
                collisions: sim.collisions(),
            },
        )),
        reason: reason.to_string(),
    }
}

/// The world as it goes into a saved state: the saved one's for a continued mission.
pub fn world_label(args: &RunArgs, spec: &MissionSpec) -> String {
    match &spec.start {
        MissionStart::Resume(saved) if args.world == RunArgs::default().world => {
            saved.world.clone()
        }
        _ => args.world.clone(),
    }
}
