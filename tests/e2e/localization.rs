//! Localisation under odometry drift: whole missions with drift on (the default), with and
//! without scan matching, and the Intel Research Lab log replayed with drifting odometry.

use std::path::Path;

use drivers::World;
use engine::localization::LocalizationMode;
use engine::Strategy;
use server::replay::with_slam::replay_slam;
use server::replay::{carmen, noisy_odometry, replay};
use server::runner::trajectory_metrics::TrajectoryMetrics;
use server::runner::{self, MissionSpec};

fn mission_in(world: &str, mode: LocalizationMode) -> server::runner::MissionResult {
    let world = World::builtin(world).unwrap().unwrap();
    let mut spec = MissionSpec::new(world, Strategy::Combined, 1);
    spec.engine.localization.mode = mode;
    runner::run(&spec).unwrap()
}

/// The figures with the default drift, seed 1: scan matching under 0.1 m RMS and map
/// accuracy above 0.9 (README), odometry alone metres off with a map that mostly misses the
/// walls.
fn scan_matching_keeps_the_world_true_and_odometry_alone_is_clearly_worse(world: &str) {
    let matched = mission_in(world, LocalizationMode::ScanMatching);
    println!("{world}: {}", matched.summary_line());
    assert_eq!(matched.outcome.name(), "complete");
    assert!(matched.laser_coverage >= 0.97, "{}", matched.summary_line());
    assert!(
        matched.camera_coverage >= 0.95,
        "{}",
        matched.summary_line()
    );
    assert_eq!(matched.collisions, 0);
    let l = &matched.localization;
    println!("{world}: {:?}\n{:?}", l.ate, l.map_accuracy);
    assert!(l.stats.matched > l.stats.scans * 9 / 10, "{:?}", l.stats);
    assert!(l.ate.rms_m < 0.1, "ATE {:?}", l.ate);
    assert!(l.ate.rms_rad < 0.02, "ATE {:?}", l.ate);
    assert!(
        l.map_accuracy.occupied_near_true_wall > 0.9,
        "{:?}",
        l.map_accuracy
    );
    // Of the true walls seen, those mapped within a cell: measured 0.97 on pacom and on the
    // office (what is missed is mostly walls seen only at grazing angles).
    assert!(
        l.map_accuracy.true_walls_matched > 0.9,
        "{:?}",
        l.map_accuracy
    );
    assert!(
        l.odometry_ate.rms_m > 5.0 * l.ate.rms_m,
        "{:?}",
        l.odometry_ate
    );
    let odometry = mission_in(world, LocalizationMode::Odometry);
    println!("{world} odometry: {}", odometry.summary_line());
    let o = &odometry.localization;
    assert_eq!(o.stats.matched, 0);
    assert!(
        o.ate.rms_m > 5.0 * l.ate.rms_m,
        "{:?} vs {:?}",
        o.ate,
        l.ate
    );
    assert!(
        o.map_accuracy.occupied_near_true_wall + 0.3 < l.map_accuracy.occupied_near_true_wall,
        "{:?} vs {:?}",
        o.map_accuracy,
        l.map_accuracy
    );
    // Failed matches are events, one per run, never more than the failed scans.
    assert!(l.stats.failure_runs <= l.stats.failed);
    assert_eq!(
        l.events.len() as u64,
        l.stats
            .failure_runs
            .min(server::runner::localization_score::MAX_REPORTED_EVENTS as u64)
    );
}

#[test]
fn scan_matching_keeps_pacom_true_and_odometry_alone_is_clearly_worse() {
    scan_matching_keeps_the_world_true_and_odometry_alone_is_clearly_worse("pacom");
}

#[test]
fn scan_matching_keeps_the_office_true_and_odometry_alone_is_clearly_worse() {
    scan_matching_keeps_the_world_true_and_odometry_alone_is_clearly_worse("office");
}

#[test]
fn the_intel_log_replayed_with_drift_stays_within_0_25_m() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/datasets/intel-corrected.log.gz"
    ));
    let scans = carmen::read_log(path).unwrap().scans;
    assert_eq!(scans.len(), 910);
    // One seed's matcher alone is at the mercy of one bent match (with odometry's scale
    // calibrated, seed 1 went from 0.140 m to 0.261 m and seed 3 from 0.229 m to 0.117 m):
    // the bound is on the mean of three, and each stays under 0.3 m.
    let mut sum_m = 0.0;
    let mut first = None;
    for seed in 1..=3 {
        let odometry = noisy_odometry(&scans, &drivers::OdometryNoise::default(), seed);
        let matched = replay(&scans, &odometry, LocalizationMode::ScanMatching);
        let raw = replay(&scans, &odometry, LocalizationMode::Odometry).run;
        let (matched_ate, raw_ate) = (matched.run.trajectory.ate_raw, raw.trajectory.ate_raw);
        println!(
            "seed {seed}: scan matching {:?}\nodometry {:?}",
            matched.run.trajectory, raw.trajectory
        );
        assert!(matched_ate.rms_m < 0.3, "seed {seed}: {matched_ate:?}");
        assert!(raw_ate.rms_m > 10.0 * matched_ate.rms_m, "{raw_ate:?}");
        sum_m += matched_ate.rms_m;
        first.get_or_insert(matched);
    }
    // Measured 0.261, 0.178 and 0.117 m RMS; 9.2 m for odometry alone with seed 1.
    assert!(sum_m / 3.0 < 0.25, "mean {}", sum_m / 3.0);
    let matched = first.expect("three seeds ran");
    assert!(matched.grid.counts().1 > 1000);
    assert_eq!(matched.estimate.len(), 910);
    assert_eq!(matched.truth.len(), 910);
}

/// `--localization slam` on the office with three times the default drift: the mission
/// completes, the map and the objects stay true, and the pose graph closed loops.
#[test]
fn a_slam_mission_under_three_times_the_drift_keeps_the_office_true() {
    let world = World::builtin("office").unwrap().unwrap();
    let mut spec = MissionSpec::new(world, Strategy::Combined, 1);
    spec.engine.localization.mode = LocalizationMode::Slam;
    spec.sim.odometry = server::cli::parse_odometry_noise("3").unwrap();
    let result = runner::run(&spec).unwrap();
    let l = &result.localization;
    println!(
        "{}\n{:?}\n{:?}\n{:?}",
        result.summary_line(),
        l.trajectory,
        l.map_accuracy,
        l.slam
    );
    assert_eq!(
        result.outcome.name(),
        "complete",
        "{}",
        result.summary_line()
    );
    let slam = l.slam.expect("the SLAM's counts");
    assert!(
        slam.stats.closures > 0 && slam.stats.keyframes > 100,
        "{slam:?}"
    );
    assert!(l.trajectory.ate_aligned.rms_m < 0.05, "{:?}", l.trajectory);
    assert!(
        l.map_accuracy.occupied_near_true_wall >= 0.97,
        "{:?}",
        l.map_accuracy
    );
    assert!(
        result.objects.after.precision >= 0.9,
        "{:?}",
        result.objects.after
    );
    assert!(
        result.objects.after.recall >= 0.9,
        "{:?}",
        result.objects.after
    );
}

/// The Intel log with loop closure: the optimised trajectory beats the matcher alone, after
/// alignment and over 1 m, and every scan keeps its pose.
#[test]
fn the_intel_log_with_loop_closure_is_straighter_than_the_matcher_alone() {
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/datasets/intel-corrected.log.gz"
    ));
    let scans = carmen::read_log(path).unwrap().scans;
    let odometry = noisy_odometry(&scans, &drivers::OdometryNoise::default(), 1);
    let slam = replay_slam(&scans, &odometry, engine::slam::SlamParams::default());
    let matched = replay(&scans, &odometry, LocalizationMode::ScanMatching);
    let closed = TrajectoryMetrics::compute(&slam.final_poses, &matched.truth);
    let alone = &matched.run.trajectory;
    println!(
        "loop closure {closed:?}\nmatcher alone {alone:?}\n{:?}",
        slam.stats
    );
    // Measured with seed 1: aligned 0.066 m RMS against 0.077 m, 1 m segments 0.027 m
    // against 0.030 m mean; about 430 closures, none taken out by the optimisation check.
    assert!(slam.stats.closures > 100, "{:?}", slam.stats);
    assert!(closed.ate_aligned.rms_m < 0.08, "{closed:?}");
    assert!(
        closed.ate_aligned.rms_m < alone.ate_aligned.rms_m,
        "{closed:?} vs {alone:?}"
    );
    assert!(closed.rpe_1m.translation_mean_m < 0.03, "{closed:?}");
    assert!(closed.rpe_10m.translation_mean_m < alone.rpe_10m.translation_mean_m);
    assert_eq!(slam.final_poses.len(), 910);
    assert!(slam.grid.counts().1 > 1000);
}

/// `replay-log --png` on the log's first 60 scans: a PNG of the requested width, with walls
/// and free floor on it; a bad width exits 2 before the replay.
#[test]
fn replay_log_writes_the_map_as_png() {
    let dir = crate::support::temp_dir("replay-png");
    let path = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../shared/datasets/intel-corrected.log.gz"
    ));
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()),
        &mut text,
    )
    .unwrap();
    let head: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("FLASER"))
        .take(60)
        .collect();
    let log = dir.join("head.log");
    std::fs::write(&log, head.join("\n")).unwrap();
    let png = dir.join("map.png");
    let replay = |width: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_mission-control"))
            .args(["replay-log", log.to_str().unwrap()])
            .args(["--png", png.to_str().unwrap(), "--png-width", width])
            .output()
            .unwrap()
    };
    let o = replay("640");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let image = renderer::Image::decode_png(&std::fs::read(&png).unwrap()).unwrap();
    assert_eq!(image.width, 640);
    let (mut dark, mut light) = (0, 0);
    for p in image.rgba.chunks_exact(4) {
        let v = p[0] as u32 + p[1] as u32 + p[2] as u32;
        dark += usize::from(v < 150);
        light += usize::from(v > 700);
    }
    assert!(
        dark > 100 && light > 5000,
        "walls {dark}, floor {light} pixels"
    );
    let o = replay("0");
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}
