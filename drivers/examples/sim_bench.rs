//! Times a simulated mission: `cargo run --release -p drivers --example sim_bench -- [WORLD] [SECONDS]`
//! (WORLD is a built-in name or a path; default pacom, 300 s).

use std::time::Instant;

use drivers::{ActuatorCommand, RobotDriver, SimConfig, Simulator, VelocityCommand, World};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let world_name = args.next().unwrap_or_else(|| "pacom".to_owned());
    let seconds: f64 = args.next().map_or(Ok(300.0), |s| s.parse())?;

    let t = Instant::now();
    let world = World::resolve(&world_name, None)?;
    let load_s = t.elapsed().as_secs_f64();
    let walls = world.walls.len();
    let mut sim = Simulator::new(world, SimConfig::default())?;

    let t = Instant::now();
    let steps = (seconds / sim.config().dt_s).round() as u64;
    let (mut frames, mut scans, mut backing, mut seen) = (Vec::new(), 0u64, 0u32, 0u64);
    for i in 0..steps {
        // Bump and turn: back off after each new collision, else drive in gentle arcs.
        if sim.collisions() > seen {
            seen = sim.collisions();
            backing = 30;
        }
        let (linear_m_s, angular_rad_s) = if backing > 0 {
            backing -= 1;
            (-0.2, 1.0)
        } else {
            (0.4, if (i / 60) % 3 == 0 { 0.6 } else { -0.1 })
        };
        let v = VelocityCommand {
            linear_m_s,
            angular_rad_s,
        };
        sim.send(&ActuatorCommand::Velocity(v))?;
        sim.step();
        sim.poll(&mut frames)?;
        scans += frames
            .iter()
            .filter(|f| matches!(f, drivers::SensorFrame::Laser(_)))
            .count() as u64;
        frames.clear();
    }
    let run_s = t.elapsed().as_secs_f64();
    println!(
        "{world_name}: {walls} wall segments, loaded in {load_s:.3} s; {steps} steps, {scans} scans in {run_s:.3} s; {:.1} m driven, {} collisions",
        sim.distance_travelled_m(),
        sim.collisions()
    );
    Ok(())
}
