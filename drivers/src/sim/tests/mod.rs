//! Simulator tests: sensor models, motion limits, collisions, determinism, real maps.

#[cfg(feature = "vision")]
mod camera;
mod detector;
mod driving;
mod sensors;

use std::path::Path;

use crate::{
    ActuatorCommand, LaserScan, Pose2, RobotDriver, SensorFrame, SimConfig, Simulator,
    VelocityCommand, World,
};

/// A closed rectangular room [0, w] x [0, h] with optional objects (JSON list items).
pub(crate) fn room(w: f64, h: f64, objects: &str, start: Pose2) -> World {
    let text = format!(
        r#"{{"name": "room", "walls": [[[0, 0], [{w}, 0], [{w}, {h}], [0, {h}], [0, 0]]],
            "objects": [{objects}], "start": {{"x": {}, "y": {}, "theta": {}}}}}"#,
        start.x, start.y, start.theta
    );
    World::from_json_str(&text, Path::new("."), "room.json", None).unwrap()
}

pub(crate) fn sim(world: World) -> Simulator {
    Simulator::new(world, SimConfig::default()).unwrap()
}

pub(crate) fn drain(sim: &mut Simulator) -> Vec<SensorFrame> {
    let mut frames = Vec::new();
    sim.poll(&mut frames).unwrap();
    frames
}

pub(crate) fn scans(frames: &[SensorFrame]) -> Vec<&LaserScan> {
    frames
        .iter()
        .filter_map(|f| match f {
            SensorFrame::Laser(l) => Some(l),
            _ => None,
        })
        .collect()
}

pub(crate) fn drive(sim: &mut Simulator, linear_m_s: f64, angular_rad_s: f64) {
    let v = VelocityCommand {
        linear_m_s,
        angular_rad_s,
    };
    sim.send(&ActuatorCommand::Velocity(v)).unwrap();
}

pub(crate) fn run_for(sim: &mut Simulator, seconds: f64) {
    let steps = (seconds / sim.config().dt_s).round() as usize;
    for _ in 0..steps {
        sim.step();
    }
}

pub(crate) fn shared(name: &str) -> std::path::PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/maps")).join(name)
}

/// A bump-and-turn wanderer: drives in gentle arcs, backs off and turns after each collision.
#[derive(Debug, Default)]
pub(crate) struct Wanderer {
    backing_steps: u32,
    seen_collisions: u64,
    step: u64,
}

impl Wanderer {
    pub fn act(&mut self, sim: &mut Simulator) {
        self.step += 1;
        // A new contact, or a command that went nowhere while in contact (the arc of a
        // command into a wall is blocked, turn and all): reverse what it was doing. Backing
        // only after a new contact left a robot that backed into a wall pressed against it.
        let pinned = sim.in_contact() && sim.velocity() == VelocityCommand::STOP;
        if sim.collisions() > self.seen_collisions || pinned {
            self.seen_collisions = sim.collisions();
            self.backing_steps = if self.backing_steps > 0 { 0 } else { 30 };
        }
        if self.backing_steps > 0 {
            self.backing_steps -= 1;
            drive(sim, -0.2, 1.0);
        } else {
            let turn = if (self.step / 60) % 3 == 0 { 0.6 } else { -0.1 };
            drive(sim, 0.4, turn);
        }
    }
}
