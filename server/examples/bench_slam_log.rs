//! The SLAM alone on a CARMEN log, one seed after another (each seed its own odometry drift):
//! the figures `replay-log` reports under `loop_closure`, without its scan-matching and
//! odometry baselines, so a sweep over seeds takes a third of the time.
//!
//! `cargo run --release -p server --example bench_slam_log -- LOG [SEEDS] [SLAM_CONFIG]`
//! SEEDS is a comma-separated list (default 1,2,3); SLAM_CONFIG a `--slam-config` JSON file.
//! Prints one line per seed and the means, wall-clock times on this machine.

use anyhow::Context;
use drivers::OdometryNoise;
use engine::slam::SlamParams;
use server::replay::{carmen, noisy_odometry, with_slam};
use server::runner::trajectory_metrics::TrajectoryMetrics;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let log_path = args
        .first()
        .context("usage: bench_slam_log LOG [SEEDS] [SLAM_CONFIG]")?;
    let seeds: Vec<u64> = args
        .get(1)
        .map_or("1,2,3", String::as_str)
        .split(',')
        .map(|s| s.trim().parse().with_context(|| format!("seed {s:?}")))
        .collect::<anyhow::Result<_>>()?;
    let params = match args.get(2) {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| path.clone())?;
            let params: SlamParams = serde_json::from_str(&text)
                .with_context(|| format!("{path}: not SLAM settings"))?;
            params
                .validate()
                .map_err(|e| anyhow::anyhow!("{path}: {e}"))?;
            params
        }
        None => SlamParams::default(),
    };
    let log = carmen::read_log(log_path.as_ref()).with_context(|| log_path.clone())?;
    let truth: Vec<_> = log.scans.iter().map(|s| s.pose).collect();
    let mut sums = [0.0_f64; 4];
    for &seed in &seeds {
        let odometry = noisy_odometry(&log.scans, &OdometryNoise::default(), seed);
        let run = with_slam::replay_slam(&log.scans, &odometry, params);
        let t = TrajectoryMetrics::compute(&run.final_poses, &truth);
        if let Ok(dir) = std::env::var("SLAM_POSES_DIR") {
            // Every scan's final and true pose, for plots: x y theta x_true y_true theta_true.
            let rows: String = run
                .final_poses
                .iter()
                .zip(&truth)
                .map(|(e, g)| format!("{} {} {} {} {} {}\n", e.x, e.y, e.theta, g.x, g.y, g.theta))
                .collect();
            let path = std::path::Path::new(&dir).join(format!("poses-{seed}.txt"));
            std::fs::write(&path, rows).with_context(|| path.display().to_string())?;
        }
        println!(
            "seed {seed}: ATE aligned {:.4} m (raw {:.4}), RPE 1 m {:.4} m, RPE 10 m {:.4} m, \
             {:.2} ms per scan (max {:.0}), closures {}, searches {}, optimisations {}, odometry scale {:.4}, local matches {} failed {}",
            t.ate_aligned.rms_m,
            t.ate_raw.rms_m,
            t.rpe_1m.translation_mean_m,
            t.rpe_10m.translation_mean_m,
            run.scan_ms_mean,
            run.scan_ms_max,
            run.stats.closures,
            run.stats.searches,
            run.stats.optimizations,
            run.odometry_scale,
            run.stats.matched,
            run.stats.match_failed,
        );
        for (sum, v) in sums.iter_mut().zip([
            t.ate_aligned.rms_m,
            t.rpe_1m.translation_mean_m,
            t.rpe_10m.translation_mean_m,
            run.scan_ms_mean,
        ]) {
            *sum += v;
        }
    }
    let n = seeds.len().max(1) as f64;
    println!(
        "mean over {} seeds: ATE aligned {:.4} m, RPE 1 m {:.4} m, RPE 10 m {:.4} m, {:.2} ms per scan",
        seeds.len(),
        sums[0] / n,
        sums[1] / n,
        sums[2] / n,
        sums[3] / n
    );
    Ok(())
}
