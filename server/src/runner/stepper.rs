//! A robot and the engine, coupled: the robot's frames to the engine, the engine's commands
//! back. [`Stepper`] does it for the simulator (the headless runner and the server's
//! simulated missions); [`pump`] for any driver (the server's real robots).

use std::time::Instant;

use drivers::{ActuatorCommand, RobotDriver, RobotSpec, SensorFrame, SimConfig, Simulator};

use super::{MissionError, MissionSpec, MissionStart};
use crate::recording::Recorder;
use engine::{seed, Engine, EngineConfig, EngineEvent};

#[derive(Debug)]
pub struct Stepper {
    pub sim: Simulator,
    pub engine: Engine,
    frames: Vec<SensorFrame>,
    /// The mission log (`run --mcap`), when the mission is recorded.
    pub recorder: Option<Recorder>,
}

/// What one step did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Wall-clock time of the engine call that made a decision in this step, if one did.
    pub decision_ms: Option<f64>,
}

/// The mission's engine for a robot of `robot`, seeded from the spec's seed.
/// A continued mission's engine takes the saved state, one on a known map its map.
pub fn engine_for(spec: &MissionSpec, robot: RobotSpec) -> Result<Engine, MissionError> {
    let engine_config = EngineConfig {
        weights: spec.weights,
        seed: seed::derive(spec.seed, seed::ENGINE),
        ..spec.engine.clone()
    };
    let mut engine = match &spec.start {
        MissionStart::Fresh => Engine::new(engine_config, robot)?,
        MissionStart::Resume(saved) => Engine::resume(engine_config, robot, saved.state.clone())?,
        MissionStart::KnownMap(saved, at) => {
            Engine::on_known_map(engine_config, robot, &saved.state, *at)?
        }
    };
    engine.set_zones(spec.zones.clone())?;
    Ok(engine)
}

/// Polls `driver` once: each frame `keep` accepts (it may also restamp it) goes to the
/// engine, and the engine's commands go back to the driver.
pub fn pump(
    driver: &mut dyn RobotDriver,
    engine: &mut Engine,
    frames: &mut Vec<SensorFrame>,
    keep: impl FnMut(&mut SensorFrame) -> bool,
) -> Result<StepReport, MissionError> {
    pump_recorded(driver, engine, frames, keep, None)
}

/// [`pump`], with each frame the engine gets, its commands and its decisions in the
/// mission log when there is one (cloned into one batch, one `try_send` per call: recording
/// never blocks the mission).
pub fn pump_recorded(
    driver: &mut dyn RobotDriver,
    engine: &mut Engine,
    frames: &mut Vec<SensorFrame>,
    mut keep: impl FnMut(&mut SensorFrame) -> bool,
    mut recorder: Option<&mut Recorder>,
) -> Result<StepReport, MissionError> {
    frames.clear();
    driver.poll(frames)?;
    let mut report = StepReport::default();
    for frame in frames.iter_mut() {
        if !keep(frame) {
            continue;
        }
        let seq = recorder.as_deref_mut().map(|r| r.frame(frame));
        let pending = engine.pending_event_count();
        let t0 = Instant::now();
        let commands = engine.handle(frame);
        let elapsed = t0.elapsed();
        let mut decided = false;
        for event in engine.pending_events().skip(pending) {
            if let EngineEvent::Decided(d) = event {
                decided = true;
                if let (Some(r), Some(seq)) = (recorder.as_deref_mut(), seq) {
                    r.decision(seq, d);
                }
            }
        }
        if decided {
            report.decision_ms = Some(elapsed.as_secs_f64() * 1e3);
        }
        if let (Some(r), Some(seq)) = (recorder.as_deref_mut(), seq) {
            r.commands(seq, frame.stamp_s(), &commands);
        }
        for command in &commands {
            driver.send(command)?;
        }
    }
    if let Some(r) = recorder {
        r.send_batch();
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
        let sim = match &spec.start {
            // The continued simulator draws its noise afresh, from the seed and its clock.
            MissionStart::Resume(saved) => match &saved.sim {
                Some((_, at)) => Simulator::resumed(
                    spec.world.clone(),
                    SimConfig {
                        seed: sim_config.seed.wrapping_add(at.steps),
                        ..sim_config
                    },
                    *at,
                )?,
                None => Simulator::new(spec.world.clone(), sim_config)?,
            },
            _ => Simulator::new(spec.world.clone(), sim_config)?,
        };
        let engine = engine_for(spec, sim.spec().clone())?;
        Ok(Self {
            sim,
            engine,
            frames: Vec::new(),
            recorder: None,
        })
    }

    pub fn step(&mut self) -> Result<StepReport, MissionError> {
        self.sim.step();
        pump_recorded(
            &mut self.sim,
            &mut self.engine,
            &mut self.frames,
            |_| true,
            self.recorder.as_mut(),
        )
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
