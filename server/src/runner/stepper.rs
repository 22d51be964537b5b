//! A robot and the engine, coupled: the robot's frames to the engine, the engine's commands
//! back. [`Stepper`] does it for the simulator (the headless runner and the server's
//! simulated missions); [`pump`] for any driver (the server's real robots).

use std::time::Instant;

use drivers::{ActuatorCommand, RobotDriver, RobotSpec, SensorFrame, SimConfig, Simulator};

use super::{MissionError, MissionSpec};
use engine::{seed, Engine, EngineConfig, EngineEvent};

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

/// The mission's engine for a robot of `robot`, seeded from the spec's seed.
pub fn engine_for(spec: &MissionSpec, robot: RobotSpec) -> Result<Engine, MissionError> {
    let engine_config = EngineConfig {
        weights: spec.weights,
        seed: seed::derive(spec.seed, seed::ENGINE),
        ..spec.engine.clone()
    };
    Ok(Engine::new(engine_config, robot)?)
}

/// Polls `driver` once: each frame `keep` accepts (it may also restamp it) goes to the
/// engine, and the engine's commands go back to the driver.
pub fn pump(
    driver: &mut dyn RobotDriver,
    engine: &mut Engine,
    frames: &mut Vec<SensorFrame>,
    mut keep: impl FnMut(&mut SensorFrame) -> bool,
) -> Result<StepReport, MissionError> {
    frames.clear();
    driver.poll(frames)?;
    let mut report = StepReport::default();
    for frame in frames.iter_mut() {
        if !keep(frame) {
            continue;
        }
        let pending = engine.pending_event_count();
        let t0 = Instant::now();
        let commands = engine.handle(frame);
        let decided = engine
            .pending_events()
            .skip(pending)
            .any(|e| matches!(e, EngineEvent::Decided(_)));
        if decided {
            report.decision_ms = Some(t0.elapsed().as_secs_f64() * 1e3);
        }
        for command in &commands {
            driver.send(command)?;
        }
    }
    Ok(report)
}

impl Stepper {
    /// The mission's simulator and engine, seeded from the spec's seed.
    pub fn new(spec: &MissionSpec) -> Result<Self, MissionError> {
        let sim_config = SimConfig {
            seed: seed::derive(spec.seed, seed::SIMULATOR),
            ..spec.sim.clone()
        };
        let sim = Simulator::new(spec.world.clone(), sim_config)?;
        let engine = engine_for(spec, sim.spec().clone())?;
        Ok(Self {
            sim,
            engine,
            frames: Vec::new(),
        })
    }

    pub fn step(&mut self) -> Result<StepReport, MissionError> {
        self.sim.step();
        pump(&mut self.sim, &mut self.engine, &mut self.frames, |_| true)
    }

    /// The frames the last step handed to the engine (for recorders and the Foxglove feed).
    pub fn last_frames(&self) -> &[SensorFrame] {
        &self.frames
    }

    /// Stops the robot now (the engine keeps its map).
    pub fn stop_robot(&mut self) -> Result<(), MissionError> {
        self.sim.send(&ActuatorCommand::Stop)?;
        Ok(())
    }

    pub fn into_parts(self) -> (Simulator, Engine) {
        (self.sim, self.engine)
    }
}
