//! The simulator and the engine, coupled: one simulator step, its frames to the engine, the
//! engine's commands back. Shared by the headless runner and the server's mission thread.

use std::time::Instant;

use drivers::{ActuatorCommand, RobotDriver, SensorFrame, SimConfig, Simulator};

use super::{seed, MissionError, MissionSpec};
use crate::engine::{Engine, EngineConfig};

#[derive(Debug)]
pub struct Stepper {
    pub sim: Simulator,
    pub engine: Engine,
    frames: Vec<SensorFrame>,
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Wall-clock time of the engine call that made a decision in this step, if one did.
    pub decision_ms: Option<f64>,
}

impl Stepper {
    /// The mission's simulator and engine, seeded from the spec's seed.
    pub fn new(spec: &MissionSpec) -> Result<Self, MissionError> {
        let sim_config = SimConfig {
            seed: seed::derive(spec.seed, seed::SIMULATOR),
            ..spec.sim.clone()
        };
        let sim = Simulator::new(spec.world.clone(), sim_config)?;
        let engine_config = EngineConfig {
            weights: spec.weights,
            seed: seed::derive(spec.seed, seed::ENGINE),
            ..spec.engine.clone()
        };
        let engine = Engine::new(engine_config, sim.spec().clone())?;
        Ok(Self {
            sim,
            engine,
            frames: Vec::new(),
        })
    }

    pub fn step(&mut self) -> Result<StepReport, MissionError> {
        self.sim.step();
        self.frames.clear();
        self.sim.poll(&mut self.frames)?;
        let mut report = StepReport::default();
        for frame in &self.frames {
            let before = self.engine.stats().decisions;
            let t0 = Instant::now();
            let commands = self.engine.handle(frame);
            if self.engine.stats().decisions > before {
                report.decision_ms = Some(t0.elapsed().as_secs_f64() * 1e3);
            }
            for command in &commands {
                self.sim.send(command)?;
            }
        }
        Ok(report)
    }

    /// Stops the robot now (the engine keeps its map).
    pub fn stop_robot(&mut self) -> Result<(), MissionError> {
        self.sim.send(&ActuatorCommand::Stop)?;
        Ok(())
    }
}
