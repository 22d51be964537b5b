//! A whole mission, side by side (`cargo bench -p engine --bench mission`): pacom, combined,
//! seed 1, from the start to the end, three ways: scan matching with the motion filter (the
//! default), scan matching on every scan (the filter's thresholds at zero), and odometry alone
//! with exact odometry (the README's comparison, `--localization odometry --odometry-noise
//! none`). Each iteration is a mission of 1 to 10 s, so the group takes the fewest samples
//! criterion allows: about two minutes in all.

// A benchmark: a failed expectation in its setup is a failed run.
#![allow(clippy::expect_used)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, SamplingMode};
#[path = "../examples/support/sim_mission.rs"]
mod sim_mission;
use drivers::{OdometryNoise, SimConfig, World};
use engine::localization::LocalizationMode;
use engine::{EngineConfig, Strategy};
use sim_mission::SimMission;

/// Simulated seconds after which a mission is cut off (the runner's default).
const MAX_SIM_S: f64 = 3600.0;

fn run_to_end(mut mission: SimMission) -> SimMission {
    while mission.sim.time_s() < MAX_SIM_S && mission.engine.outcome().is_none() {
        mission.step(|_| {}).expect("step");
    }
    mission
}

fn missions(c: &mut Criterion) {
    let world = World::builtin("pacom").expect("built in").expect("valid");
    type Adjust = fn(&mut SimConfig, &mut EngineConfig);
    // None: the defaults.
    let modes: [(&str, Option<Adjust>); 3] = [
        ("motion-filter", None),
        (
            "every-scan",
            Some(|_, engine| {
                let l = &mut engine.localization;
                (l.match_travel_m, l.match_turn_rad, l.match_interval_s) = (0.0, 0.0, 0.0);
            }),
        ),
        (
            "odometry-exact",
            Some(|sim, engine| {
                sim.odometry = OdometryNoise::EXACT;
                engine.localization.mode = LocalizationMode::Odometry;
            }),
        ),
    ];
    let mut group = c.benchmark_group("pacom-mission");
    // One mission per sample: criterion's flat sampling, meant for long iterations.
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_millis(1));
    group.measurement_time(Duration::from_secs(10));
    for (name, adjust) in modes {
        group.bench_function(name, |b| {
            b.iter_batched(
                || {
                    let (world, strategy) = (world.clone(), Strategy::Combined);
                    match adjust {
                        None => SimMission::new(world, strategy, 1),
                        Some(adjust) => SimMission::with_configs(world, strategy, 1, adjust),
                    }
                    .expect("mission")
                },
                |mission| black_box(run_to_end(mission).engine.outcome()),
                BatchSize::PerIteration,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, missions);
criterion_main!(benches);
