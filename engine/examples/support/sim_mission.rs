//! A simulated mission without the server: the built-in simulator and the engine, seeded as
//! `mission-control run` seeds them (`engine::seed`), so that the same world, strategy and
//! seed give the same mission. For the engine's benches and developer tools, which cannot use
//! the server's runner (the server depends on the engine, not the other way round).

use drivers::{RobotDriver, SensorFrame, SimConfig, Simulator, World};
use engine::{seed, Engine, EngineConfig, Strategy};

pub struct SimMission {
    pub sim: Simulator,
    pub engine: Engine,
    frames: Vec<SensorFrame>,
}

impl SimMission {
    pub fn new(world: World, strategy: Strategy, mission_seed: u64) -> anyhow::Result<Self> {
        Self::with_configs(world, strategy, mission_seed, |_, _| {})
    }

    /// As [`new`](Self::new), with the simulator's and the engine's settings changed by
    /// `adjust` before either starts (odometry drift, localisation mode).
    #[allow(dead_code)] // Not every tool that includes this file changes settings.
    pub fn with_configs(
        world: World,
        strategy: Strategy,
        mission_seed: u64,
        adjust: impl FnOnce(&mut SimConfig, &mut EngineConfig),
    ) -> anyhow::Result<Self> {
        let mut sim_config = SimConfig {
            seed: seed::derive(mission_seed, seed::SIMULATOR),
            ..SimConfig::default()
        };
        let mut engine_config = EngineConfig {
            weights: strategy.weights(),
            selection: strategy.selection(),
            seed: seed::derive(mission_seed, seed::ENGINE),
            ..EngineConfig::default()
        };
        adjust(&mut sim_config, &mut engine_config);
        let sim = Simulator::new(world, sim_config)?;
        let engine = Engine::new(engine_config, sim.spec().clone())?;
        Ok(Self {
            sim,
            engine,
            frames: Vec::new(),
        })
    }

    /// One simulator step; `see` is shown each frame before the engine handles it.
    pub fn step(&mut self, mut see: impl FnMut(&SensorFrame)) -> anyhow::Result<()> {
        self.sim.step();
        self.frames.clear();
        self.sim.poll(&mut self.frames)?;
        for frame in &self.frames {
            see(frame);
            for command in self.engine.handle(frame) {
                self.sim.send(&command)?;
            }
        }
        Ok(())
    }
}
