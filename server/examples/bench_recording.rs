//! The mission log's cost, for the README: the same missions with and without recording
//! (`run --mcap`), interleaved in one run so that both see the same machine, and the file's
//! size per minute of mission.
//! `cargo run --release -p server --example bench_recording [-- SEEDS]`

use std::time::Instant;

use drivers::World;
use engine::Strategy;
use server::runner::{self, MissionSpec};

fn main() -> anyhow::Result<()> {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let dir = std::env::temp_dir().join(format!("bench-recording-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    println!("| world | missions | wall s without | wall s with | overhead | sim time s | MiB per file | MiB per mission minute | messages dropped |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for world in ["pacom", "office"] {
        let w = World::resolve(world, None)?;
        let (mut plain_s, mut recorded_s, mut sim_s, mut bytes, mut dropped) =
            (0.0, 0.0, 0.0, 0u64, 0u64);
        for seed in 1..=seeds {
            let spec = MissionSpec::new(w.clone(), Strategy::Combined, seed);
            let t0 = Instant::now();
            let plain = runner::run(&spec)?;
            plain_s += t0.elapsed().as_secs_f64();
            let path = dir.join(format!("{world}-{seed}.mcap"));
            let t0 = Instant::now();
            let (recorded, status) = runner::run_with_end_recorded(&spec, &path, |_, _, _| {})?;
            recorded_s += t0.elapsed().as_secs_f64();
            // Recording must not change the mission.
            anyhow::ensure!(
                recorded.sim_time_s == plain.sim_time_s && recorded.decisions == plain.decisions,
                "{world} seed {seed}: the recorded mission differs"
            );
            sim_s += recorded.sim_time_s;
            bytes += std::fs::metadata(&path)?.len();
            dropped += status.dropped;
            std::fs::remove_file(&path)?;
        }
        let n = seeds as f64;
        let mib = bytes as f64 / (1024.0 * 1024.0);
        println!(
            "| {world} | {seeds} | {:.2} | {:.2} | {:+.0} % | {:.0} | {:.1} | {:.2} | {dropped} |",
            plain_s / n,
            recorded_s / n,
            100.0 * (recorded_s / plain_s - 1.0),
            sim_s / n,
            mib / n,
            mib / (sim_s / 60.0),
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}
