//! Helpers shared by the end-to-end tests.

use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};

use drivers::World;
use engine::Strategy;
use server::runner::{self, MissionResult, MissionSpec};

pub fn run_builtin(world: &str, strategy: Strategy, seed: u64) -> MissionResult {
    run_builtin_with(
        world,
        strategy,
        seed,
        engine::EngineConfig::default().planner,
    )
}

/// [`run_builtin`] with the given planner.
pub fn run_builtin_with(
    world: &str,
    strategy: Strategy,
    seed: u64,
    planner: engine::Planner,
) -> MissionResult {
    let world = World::builtin(world)
        .expect("built-in world")
        .expect("valid world");
    let mut spec = MissionSpec::new(world, strategy, seed);
    spec.engine.planner = planner;
    runner::run(&spec).expect("mission runs")
}

/// A fresh empty directory under the system temp dir.
pub fn temp_dir(tag: &str) -> PathBuf {
    static COUNTER: AtomicU32 = AtomicU32::new(0);
    let n = COUNTER.fetch_add(1, Ordering::SeqCst);
    let dir =
        std::env::temp_dir().join(format!("mission-control-{tag}-{}-{n}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create temp dir");
    dir
}

/// ../shared/maps/NAME, beside the repository.
pub fn shared_map(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/maps")
        .join(name)
}

/// How long a test waits for something that must happen, however loaded the machine: only a
/// real hang (or the behaviour under test broken) runs out of it. Tests wait for what they
/// need and assert on what happened, never on how fast.
pub const PATIENCE: std::time::Duration = std::time::Duration::from_secs(120);
