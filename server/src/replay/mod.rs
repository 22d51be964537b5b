//! `mission-control replay-log`: a real laser log through the engine's localisation and
//! mapping. The log's poses (corrected, so ground truth) give the true motion between scans;
//! odometry is that motion distorted by the drift model (`drivers::OdometryNoise`, seeded);
//! each scan is matched and integrated as the engine does, once with scan matching and once
//! with odometry alone, and both trajectories are compared with the log's.

pub mod carmen;
pub mod with_slam;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use clap::Args;
use drivers::{relative_pose, LaserScan, OdometryNoise, Pose2};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::runner::trajectory_metrics::TrajectoryMetrics;
use crate::snapshot::layers::Layers;
use crate::snapshot::request::{self, SnapshotRequest};
use crate::snapshot::MapSnapshot;
use carmen::LogScan;
use engine::localization::{LocalizationMode, LocalizationParams, LocalizationStats, Localizer};
use engine::map::grid::{OccupancyGrid, OccupancyParams};
use engine::slam::{SlamParams, SlamStats};

#[derive(Debug, Args, Clone)]
pub struct ReplayArgs {
    /// A CARMEN log (`.log` or `.log.gz`) whose FLASER poses are the ground truth.
    pub file: PathBuf,
    /// Odometry drift added to the log's motion: default, none, or a factor on the default.
    #[arg(long, default_value = "default")]
    pub odometry_noise: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Write the scan-matched map here as map_server files: PATH.pgm and PATH.yaml.
    #[arg(long)]
    pub map_out: Option<PathBuf>,
    /// Draw the scan-matched map and the estimated trajectory into this PNG (the renderer;
    /// needs a graphics driver, checked before the replay).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Width of the PNG in pixels (its height follows the map's shape).
    #[arg(long, default_value_t = 2048)]
    pub png_width: u32,
    /// The scan matcher alone: no submaps, no pose graph, no loop closure.
    #[arg(long)]
    pub no_loop_closure: bool,
    /// SLAM settings as JSON (`engine::slam::SlamParams`; fields left out keep their
    /// defaults, docs/engine.md lists them).
    #[arg(long)]
    pub slam_config: Option<PathBuf>,
}

/// The loop-closing run's figures.
#[derive(Debug, Clone, Serialize)]
pub struct SlamRun {
    /// Every scan's pose after the last optimisation, against the log's: the figure SLAM
    /// benchmarks report.
    pub trajectory: TrajectoryMetrics,
    /// Every scan's pose as it was when the scan arrived (what the robot acted on).
    pub online_trajectory: TrajectoryMetrics,
    pub stats: SlamStats,
    pub rejected_scans: u64,
    /// Mean and largest wall-clock time of one scan, loop search and optimisation included.
    pub scan_ms_mean: f64,
    pub scan_ms_max: f64,
}

/// One mode's figures.
#[derive(Debug, Clone, Serialize)]
pub struct ReplayRun {
    pub mode: LocalizationMode,
    /// The estimated pose of every scan against the log's (`trajectory.ate_raw` is the
    /// unaligned ATE this report called `ate` before).
    pub trajectory: TrajectoryMetrics,
    pub stats: LocalizationStats,
    /// Scans the map could not grow to hold (past `engine::map::geometry::MAX_GRID_CELLS`): not
    /// integrated, as the engine rejects such frames.
    pub rejected_scans: u64,
    /// Mean wall-clock time of one localisation step (the match), milliseconds.
    pub match_ms_mean: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ReplayReport {
    pub file: String,
    pub scans: usize,
    /// Bad FLASER lines left out (docs/carmen-log.md), and the first few with their reason.
    pub skipped_lines: usize,
    pub skipped: Vec<carmen::SkippedLine>,
    pub seed: u64,
    pub odometry_noise: OdometryNoise,
    /// With loop closure (the default; absent under `--no-loop-closure`).
    pub loop_closure: Option<SlamRun>,
    /// The scan-to-map matcher alone.
    pub scan_matching: ReplayRun,
    pub odometry: ReplayRun,
}

/// The log's laser: 1 degree beams from the right (CARMEN's front laser); readings at or
/// beyond `RANGE_MAX_M` are no return (the Intel log writes 81.83 m for them).
const RANGE_MAX_M: f64 = 80.0;
/// Scans are up to a metre apart in the log (the simulator's 0.1 s apart): a wider window.
pub(crate) fn replay_params(mode: LocalizationMode) -> LocalizationParams {
    LocalizationParams {
        mode,
        search_xy_m: 0.3,
        search_theta_rad: 0.25,
        // Odometry's distance scale calibrated online (docs/engine.md, "Localisation"): on
        // the Intel log with loop closure (closures tied to the nearest keyframe) the aligned
        // ATE went from 0.061 / 0.055 / 0.050 m to 0.043 / 0.053 / 0.042 m, seeds 1-3.
        odometry_scale_prior_sigma: 0.01,
        ..LocalizationParams::default()
    }
}

pub(crate) fn laser_scan(log: &LogScan, pose_in_odom: Pose2) -> LaserScan {
    let n = log.ranges_m.len().max(1);
    LaserScan {
        stamp_s: log.stamp_s,
        pose_in_odom,
        laser_in_robot: Pose2::default(),
        angle_min_rad: -std::f64::consts::FRAC_PI_2,
        angle_increment_rad: std::f64::consts::PI / n as f64,
        range_min_m: 0.05,
        range_max_m: RANGE_MAX_M,
        ranges_m: log.ranges_m.clone(),
    }
}

/// The drifting odometry of every scan, starting at the log's first pose.
pub fn noisy_odometry(scans: &[LogScan], noise: &OdometryNoise, seed: u64) -> Vec<Pose2> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut poses = Vec::with_capacity(scans.len());
    let mut odom = scans.first().map_or(Pose2::default(), |s| s.pose);
    for (k, scan) in scans.iter().enumerate() {
        if k > 0 {
            let delta = relative_pose(&scans[k - 1].pose, &scan.pose);
            odom = odom.compose(&noise.distort(&delta, &mut rng));
        }
        poses.push(odom);
    }
    poses
}

/// What one replay gives: its figures, its map and the trajectories they were measured on.
#[derive(Debug, Clone)]
pub struct Replayed {
    pub run: ReplayRun,
    pub grid: OccupancyGrid,
    /// The pose of every scan as the replay estimated it, online (each scan placed when it
    /// arrived). The figures are computed from this and `truth` once the replay is over, so a
    /// pass that replaces it (an optimised trajectory) is measured the same way.
    pub estimate: Vec<Pose2>,
    /// The log's pose of every scan.
    pub truth: Vec<Pose2>,
}

/// Replays `scans` in one mode.
pub fn replay(scans: &[LogScan], odometry: &[Pose2], mode: LocalizationMode) -> Replayed {
    let mut grid = OccupancyGrid::new(OccupancyParams::default());
    let mut localizer = Localizer::new(replay_params(mode));
    let mut match_s = 0.0;
    let mut estimate = Vec::with_capacity(scans.len());
    let mut truth = Vec::with_capacity(scans.len());
    let mut rejected_scans = 0;
    // The map frame is the log's frame at the first scan: odometry starts there.
    for (log, odom) in scans.iter().zip(odometry) {
        let scan = laser_scan(log, *odom);
        let t0 = Instant::now();
        let pose = localizer.localize(&scan, &grid);
        match_s += t0.elapsed().as_secs_f64();
        if grid.integrate_scan(&scan, &pose).is_err() {
            rejected_scans += 1;
        }
        estimate.push(pose);
        truth.push(log.pose);
    }
    let run = ReplayRun {
        mode,
        trajectory: TrajectoryMetrics::compute(&estimate, &truth),
        stats: localizer.stats(),
        rejected_scans,
        match_ms_mean: 1e3 * match_s / scans.len().max(1) as f64,
    };
    Replayed {
        run,
        grid,
        estimate,
        truth,
    }
}

/// A `--slam-config` file: JSON, fields left out at their defaults, checked.
pub(crate) fn read_slam_params(path: &std::path::Path) -> anyhow::Result<SlamParams> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--slam-config {}", path.display()))?;
    let params: SlamParams = serde_json::from_str(&text)
        .with_context(|| format!("--slam-config {}: not SLAM settings", path.display()))?;
    params
        .validate()
        .map_err(|e| anyhow::anyhow!("--slam-config {}: {e}", path.display()))?;
    Ok(params)
}

/// A `--localization-config` file: JSON, the fields it names laid over the defaults (an
/// unknown field, or `mode`, which `--localization` sets, is an error), checked.
pub(crate) fn read_localization_params(
    path: &std::path::Path,
) -> anyhow::Result<LocalizationParams> {
    let name = || format!("--localization-config {}", path.display());
    let text = std::fs::read_to_string(path).with_context(name)?;
    let given: serde_json::Map<String, serde_json::Value> =
        serde_json::from_str(&text).with_context(|| format!("{}: not a JSON object", name()))?;
    let mut fields = match serde_json::to_value(LocalizationParams::default())? {
        serde_json::Value::Object(fields) => fields,
        _ => anyhow::bail!("{}: the defaults are not an object", name()),
    };
    for (key, value) in given {
        if key == "mode" || !fields.contains_key(&key) {
            anyhow::bail!(
                "{}: unknown field {key:?} (the mode is --localization's)",
                name()
            );
        }
        fields.insert(key, value);
    }
    let params: LocalizationParams = serde_json::from_value(serde_json::Value::Object(fields))
        .with_context(|| format!("{}: not localisation settings", name()))?;
    params
        .validate()
        .map_err(|e| anyhow::anyhow!("{}: {e}", name()))?;
    Ok(params)
}

pub fn run(args: &ReplayArgs) -> anyhow::Result<()> {
    let noise = crate::cli::parse_odometry_noise(&args.odometry_noise)?;
    let png_request = match &args.png {
        Some(_) => Some(SnapshotRequest {
            width_px: request::parse_side("--png-width", &args.png_width.to_string())
                .map_err(crate::cli::UsageError)?,
            layers: Layers::parse("occupancy,trajectory,scale")
                .map_err(|e| anyhow::anyhow!("replay layers: {e}"))?,
            ..SnapshotRequest::default()
        }),
        None => None,
    };
    // The device is made first, so a machine without a graphics driver fails at once.
    let mut renderer = match png_request {
        Some(_) => Some(renderer::Renderer::new().context("--png")?),
        None => None,
    };
    // A bad log is the user's input: one line, exit status 2.
    let log = carmen::read_log(&args.file).map_err(|e| crate::cli::UsageError(e.to_string()))?;
    if log.skipped_lines > 0 {
        let first = &log.skipped[0];
        eprintln!(
            "warning: {}: skipped {} bad FLASER line(s); the first, line {}: {}",
            args.file.display(),
            log.skipped_lines,
            first.line,
            first.reason
        );
    }
    let scans = log.scans;
    let odometry = noisy_odometry(&scans, &noise, args.seed);
    let slam_params = match &args.slam_config {
        Some(path) => read_slam_params(path).map_err(|e| crate::cli::UsageError(e.to_string()))?,
        None => SlamParams::default(),
    };
    let slam =
        (!args.no_loop_closure).then(|| with_slam::replay_slam(&scans, &odometry, slam_params));
    let matched = replay(&scans, &odometry, LocalizationMode::ScanMatching);
    let odometry_run = replay(&scans, &odometry, LocalizationMode::Odometry).run;
    // The map and the drawn trajectory are the best estimate's: the loop-closed one.
    let (grid, drawn) = match &slam {
        Some(s) => (s.grid.clone(), s.final_poses.clone()),
        None => (matched.grid.clone(), matched.estimate.clone()),
    };
    let loop_closure = slam.map(|s| SlamRun {
        trajectory: TrajectoryMetrics::compute(&s.final_poses, &matched.truth),
        online_trajectory: TrajectoryMetrics::compute(&s.online_poses, &matched.truth),
        stats: s.stats,
        rejected_scans: s.rejected_scans,
        scan_ms_mean: s.scan_ms_mean,
        scan_ms_max: s.scan_ms_max,
    });
    let report = ReplayReport {
        file: args.file.display().to_string(),
        scans: scans.len(),
        skipped_lines: log.skipped_lines,
        skipped: log.skipped,
        seed: args.seed,
        odometry_noise: noise,
        loop_closure,
        scan_matching: matched.run,
        odometry: odometry_run,
    };
    println!(
        "{}",
        serde_json::to_string_pretty(&report).context("serialising the report")?
    );
    if let Some(base) = &args.map_out {
        let pgm = base.with_extension("pgm");
        let yaml = base.with_extension("yaml");
        let image = pgm
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        std::fs::write(&pgm, crate::export::map_server::pgm(&grid))
            .with_context(|| format!("writing {}", pgm.display()))?;
        std::fs::write(
            &yaml,
            crate::export::map_server::yaml(grid.geometry(), &image),
        )
        .with_context(|| format!("writing {}", yaml.display()))?;
    }
    if let (Some(path), Some(req), Some(r)) = (&args.png, &png_request, renderer.as_mut()) {
        let points = drawn.iter().map(|p| [p.x, p.y]).collect();
        let snapshot = MapSnapshot::of_grid(&grid, points);
        let prepared = crate::snapshot::prepare(&snapshot, req).map_err(anyhow::Error::msg)?;
        let png = r
            .render_png(&prepared.scene, prepared.width_px, prepared.height_px)
            .context("rendering the map")?;
        std::fs::write(path, png).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
