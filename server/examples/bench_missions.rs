//! Speed and quality figures for the README: whole missions, timed by the runner itself.
//! `cargo run --release -p server --example bench_missions [-- SEEDS [WILLOW_MAX_SIM_S]]`
//! Prints two markdown tables, one row per world and strategy, means over the seeds: the
//! exploration figures, then the semantic map's (objects before and after the improvement
//! phase, rooms).

use drivers::World;
use engine::Strategy;
use server::runner::{self, MissionResult, MissionSpec};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let seeds: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let willow_max_s: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(8000.0);
    let willow = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/maps/willow.json");
    let mut runs: Vec<(&str, Strategy, u64, f64)> = Vec::new();
    for world in ["pacom", "office", "house"] {
        for strategy in Strategy::PRESETS {
            runs.push((world, strategy, seeds, 3600.0));
        }
    }
    runs.push((willow, Strategy::Combined, 1, willow_max_s));
    println!("| world | strategy | runs | outcomes | sim time s | wall time s | x real time | decision ms median | p95 | laser cov. | camera cov. | path m | collisions |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut semantic = Vec::new();
    for (world, strategy, n, max_s) in runs {
        let w = World::resolve(world, None)?;
        let rooms_truth = w.rooms.len();
        let mut results: Vec<MissionResult> = Vec::new();
        for seed in 1..=n {
            let mut spec = MissionSpec::new(w.clone(), strategy, seed);
            spec.max_sim_time_s = max_s;
            results.push(runner::run(&spec)?);
        }
        let mean = |f: &dyn Fn(&MissionResult) -> f64| {
            results.iter().map(f).sum::<f64>() / results.len() as f64
        };
        let mut medians: Vec<f64> = results.iter().map(|r| r.decision_ms.median).collect();
        medians.sort_by(f64::total_cmp);
        let mut outcomes: Vec<&str> = results.iter().map(|r| r.outcome.name()).collect();
        outcomes.sort_unstable();
        outcomes.dedup();
        let outcome_counts: Vec<String> = outcomes
            .iter()
            .map(|o| {
                format!(
                    "{} {o}",
                    results.iter().filter(|r| r.outcome.name() == *o).count()
                )
            })
            .collect();
        println!(
            "| {} | {} | {} | {} | {:.0} | {:.2} | {:.0} | {:.1} | {:.1} | {:.3} | {:.3} | {:.0} | {} |",
            w.name,
            strategy.name(),
            results.len(),
            outcome_counts.join(", "),
            mean(&|r| r.sim_time_s),
            mean(&|r| r.wall_time_s),
            mean(&|r| r.sim_time_s) / mean(&|r| r.wall_time_s),
            medians[medians.len() / 2],
            mean(&|r| r.decision_ms.p95),
            mean(&|r| r.laser_coverage),
            mean(&|r| r.camera_coverage),
            mean(&|r| r.path_length_m),
            results.iter().map(|r| r.collisions).sum::<u64>(),
        );
        semantic.push(format!(
            "| {} | {} | {} | {:.2} / {:.2} | {:.2} / {:.2} | {:.1} / {:.1} | {:.2} | {:.0} / {:.0} | {:.1} of {} | {} |",
            w.name,
            strategy.name(),
            results.len(),
            mean(&|r| r.objects.before_improvement.recall),
            mean(&|r| r.objects.after.recall),
            mean(&|r| r.objects.before_improvement.precision),
            mean(&|r| r.objects.after.precision),
            1000.0 * mean(&|r| r.objects.before_improvement.mean_error_m.unwrap_or(0.0)),
            1000.0 * mean(&|r| r.objects.after.mean_error_m.unwrap_or(0.0)),
            mean(&|r| r.objects.after.consistency.unwrap_or(0.0)),
            mean(&|r| r.improvement.sim_time_s),
            mean(&|r| r.improvement.path_length_m),
            mean(&|r| r.rooms.detected as f64),
            rooms_truth,
            if rooms_truth == 0 {
                "-".to_string()
            } else {
                format!("{:.2}", mean(&|r| r.rooms.match_fraction.unwrap_or(0.0)))
            },
        ));
    }
    println!();
    println!("| world | strategy | runs | recall before / after | precision before / after | mean error mm before / after | in 95 % ellipse | improvement s / m | rooms | room match |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for row in semantic {
        println!("{row}");
    }
    Ok(())
}
