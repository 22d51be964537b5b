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
        let sim_config = SimConfig {
            seed: seed::derive(mission_seed, seed::SIMULATOR),
            ..SimConfig::default()
        };
        let sim = Simulator::new(world, sim_config)?;
        let engine_config = EngineConfig {
            weights: strategy.weights(),
            selection: strategy.selection(),
            seed: seed::derive(mission_seed, seed::ENGINE),
            ..EngineConfig::default()
        };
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
