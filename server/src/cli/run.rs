//! `mission-control run`: one whole mission headless, and `worlds`.

use std::path::PathBuf;

use clap::Args;
use drivers::{OdometryNoise, Pose2, World};

use super::UsageError;
use crate::export::SemanticMap;
use crate::runner::{self, MissionSpec};
use crate::snapshot::layers::Layers;
use crate::snapshot::request::{self, SnapshotRequest};
use crate::snapshot::MapSnapshot;
use engine::localization::LocalizationMode;
use engine::{Planner, Strategy, SweepPolicy, Weights};

#[derive(Debug, Args, Clone)]
pub struct RunArgs {
    /// A built-in world name (see `worlds`) or a path to a world JSON or map_server YAML.
    #[arg(long, default_value = "pacom")]
    pub world: String,
    /// vision, frontier, combined (paper, section 5), custom, or the baselines nearest-frontier
    /// and explore-lite.
    #[arg(long, default_value = "combined")]
    pub strategy: String,
    /// How the sampling strategies choose goals: tour (the default) or paper (the paper's
    /// greedy choice, which the golden results pin).
    #[arg(long, default_value = "tour")]
    pub planner: String,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Override the strategy's weight of S_obj.
    #[arg(long, allow_negative_numbers = true)]
    pub lambda_obj: Option<f64>,
    /// Override the strategy's weight of S_map.
    #[arg(long, allow_negative_numbers = true)]
    pub lambda_map: Option<f64>,
    /// Override the strategy's weight of S_dist.
    #[arg(long, allow_negative_numbers = true)]
    pub lambda_dist: Option<f64>,
    /// Simulated seconds after which the mission stops with outcome `timeout`.
    #[arg(long, default_value_t = 3600.0, allow_negative_numbers = true)]
    pub max_sim_time: f64,
    /// When to sweep the camera at a reached goal: auto (the planner's own: when-looking for
    /// paper, where-gaining for tour), always, when-looking (goals chosen while the camera
    /// objective has weight; the paper's frontier runs do not sweep), where-gaining (only the
    /// directions that still show unseen floor) or never.
    #[arg(long, default_value = "auto")]
    pub sweep: String,
    /// Start pose `x,y,theta` (metres, radians), for worlds without one.
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true)]
    pub start: Option<Pose2>,
    /// Skip the uncertainty-reduction phase after exploration.
    #[arg(long)]
    pub no_improvement: bool,
    /// End the mission where its work ends instead of driving home (the start pose) first;
    /// the result JSON's `return_home` is then `null`.
    #[arg(long)]
    pub no_return_home: bool,
    /// scan-matching (correct odometry against the map), odometry (trust it), or slam
    /// (submaps, a pose graph and loop closure; docs/engine.md).
    #[arg(long, default_value = "scan-matching")]
    pub localization: String,
    /// SLAM settings as JSON (`engine::slam::SlamParams`, fields left out at their
    /// defaults), for `--localization slam`.
    #[arg(long)]
    pub slam_config: Option<std::path::PathBuf>,
    /// Scan matching and motion filter settings as JSON (`engine::localization::
    /// LocalizationParams`, fields left out at their defaults; the mode is `--localization`'s).
    #[arg(long)]
    pub localization_config: Option<std::path::PathBuf>,
    /// The simulator's odometry drift: default (docs/worlds.md), none, or a factor that
    /// scales every default value (2 is twice the drift).
    #[arg(long, default_value = "default")]
    pub odometry_noise: String,
    /// Write the result JSON here.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the final semantic map here (JSON, see docs/map-export.md).
    #[arg(long)]
    pub map_out: Option<PathBuf>,
    /// Write a PNG snapshot of the final map here (rendered off-screen with wgpu).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Width of the PNG snapshot, pixels (1 to 8192).
    #[arg(long, default_value_t = crate::snapshot::request::DEFAULT_WIDTH_PX)]
    pub png_width: u32,
    /// Height of the PNG snapshot, pixels; default: the explored area's shape at that width.
    #[arg(long)]
    pub png_height: Option<u32>,
    /// Layers of the PNG snapshot, comma-separated (see docs/snapshots.md), or default, all.
    #[arg(long, default_value = "default")]
    pub png_layers: String,
    /// Area of the PNG snapshot, `x_min,y_min,x_max,y_max` in metres; default: fit the map.
    #[arg(long, allow_hyphen_values = true)]
    pub png_view: Option<String>,
    /// Where detections come from: `model`, the simulator's fast error model, or `opencv`,
    /// the synthetic camera's images read by the OpenCV recogniser (docs/worlds.md).
    #[arg(long, default_value = "model")]
    pub detector: String,
    /// Record the mission into this MCAP file (docs/mcap.md): every frame, command and
    /// decision, the configuration and the world; `mission-control replay` reruns it.
    #[arg(long)]
    pub mcap: Option<PathBuf>,
    /// Object library folder for `--detector opencv` (docs/object-library.md); default: the
    /// built-in library (the pictures of assets/objects).
    #[arg(long)]
    pub object_library: Option<PathBuf>,
    /// Keep-out zones and an exploration boundary from this JSON file, in place of the
    /// world's (docs/operator.md): `{"zones": [{"kind": "keep_out", "polygon": [[x, y], ...]}]}`.
    #[arg(long)]
    pub zones: Option<PathBuf>,
    /// Write the mission report here at the end (docs/report.md): DIR/report.html, a
    /// self-contained page for the building's owner, and its map picture DIR/map.png.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Save the mission's state into this folder at the end (docs/saved-state.md), to
    /// continue it with `--resume` or start another mission on its map with `--known-map`.
    #[arg(long, value_name = "DIR")]
    pub save_state: Option<PathBuf>,
    /// With `--save-state`: also save every this many simulated seconds.
    #[arg(long, value_name = "S")]
    pub save_every: Option<f64>,
    /// Continue the mission saved in this folder (its world, strategy, seed and settings;
    /// `--max-sim-time` counts the saved part too).
    #[arg(long, value_name = "DIR", conflicts_with = "known_map")]
    pub resume: Option<PathBuf>,
    /// Start a new mission on the map saved in this folder (grid, view-map, objects, zones):
    /// the robot at `--start-pose`, or found by matching its first scan against the map.
    #[arg(long, value_name = "DIR")]
    pub known_map: Option<PathBuf>,
    /// With `--known-map`: where the robot stands in that map, `x,y,theta` (metres, radians).
    #[arg(long, value_parser = parse_pose, allow_hyphen_values = true, requires = "known_map")]
    pub start_pose: Option<Pose2>,
}

impl Default for RunArgs {
    fn default() -> Self {
        Self {
            world: "pacom".into(),
            strategy: "combined".into(),
            planner: "tour".into(),
            seed: 1,
            lambda_obj: None,
            lambda_map: None,
            lambda_dist: None,
            max_sim_time: 3600.0,
            sweep: "auto".into(),
            start: None,
            no_improvement: false,
            no_return_home: false,
            localization: "scan-matching".into(),
            slam_config: None,
            localization_config: None,
            odometry_noise: "default".into(),
            out: None,
            map_out: None,
            png: None,
            png_width: crate::snapshot::request::DEFAULT_WIDTH_PX,
            png_height: None,
            png_layers: "default".into(),
            png_view: None,
            detector: "model".into(),
            mcap: None,
            object_library: None,
            zones: None,
            report: None,
            save_state: None,
            save_every: None,
            resume: None,
            known_map: None,
            start_pose: None,
        }
    }
}

fn parse_pose(text: &str) -> Result<Pose2, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!("expected x,y,theta, got {text:?}"));
    }
    let mut v = [0.0; 3];
    for (slot, part) in v.iter_mut().zip(&parts) {
        *slot = part
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("{part:?} is not a finite number"))?;
    }
    Ok(Pose2::new(v[0], v[1], v[2]))
}

/// Builds the mission a `run` asks for, checking every argument.
pub fn mission_spec(args: &RunArgs) -> Result<MissionSpec, UsageError> {
    if args.save_every.is_some_and(|s| !(s.is_finite() && s > 0.0))
        || (args.save_every.is_some() && args.save_state.is_none())
    {
        return Err(UsageError(
            "--save-every: a positive number of simulated seconds, with --save-state".into(),
        ));
    }
    if let Some(dir) = &args.resume {
        return super::run_state::resumed_spec(args, dir);
    }
    let strategy = Strategy::parse(&args.strategy).ok_or_else(|| {
        UsageError(format!(
            "--strategy: unknown strategy {:?} (expected vision, frontier, combined, custom, nearest-frontier or explore-lite)",
            args.strategy
        ))
    })?;
    let preset = strategy.weights();
    let overridden =
        args.lambda_obj.is_some() || args.lambda_map.is_some() || args.lambda_dist.is_some();
    if strategy.selection().is_baseline() && overridden {
        return Err(UsageError(format!(
            "--lambda-*: {} does not use the score's weights (it picks frontiers by its own cost)",
            strategy.name()
        )));
    }
    let weights = Weights {
        lambda_obj: args.lambda_obj.unwrap_or(preset.lambda_obj),
        lambda_map: args.lambda_map.unwrap_or(preset.lambda_map),
        lambda_dist: args.lambda_dist.unwrap_or(preset.lambda_dist),
    };
    weights
        .validate()
        .map_err(|e| UsageError(format!("weights: {e}")))?;
    if !(args.max_sim_time.is_finite() && args.max_sim_time > 0.0) {
        return Err(UsageError(format!(
            "--max-sim-time: must be a positive number of seconds, got {}",
            args.max_sim_time
        )));
    }
    let sweep = SweepPolicy::parse(&args.sweep).ok_or_else(|| {
        UsageError(format!(
            "--sweep: unknown policy {:?} (expected auto, always, when-looking, where-gaining or never)",
            args.sweep
        ))
    })?;
    let world = World::resolve(&args.world, args.start).map_err(|e| UsageError(e.to_string()))?;
    let mut spec = MissionSpec::new(world, strategy, args.seed);
    spec.weights = weights;
    if weights != preset {
        spec.strategy_name = Strategy::Custom.name().to_string();
    }
    spec.max_sim_time_s = args.max_sim_time;
    spec.engine.planner = parse_planner("--planner", &args.planner)?;
    spec.engine.sweep = sweep;
    spec.engine.improvement.enabled = !args.no_improvement;
    spec.engine.return_home = !args.no_return_home;
    if let Some(path) = &args.slam_config {
        spec.engine.slam = crate::replay::read_slam_params(path)
            .map_err(|e| crate::cli::UsageError(format!("{e:#}")))?;
    }
    if let Some(path) = &args.localization_config {
        spec.engine.localization = crate::replay::read_localization_params(path)
            .map_err(|e| UsageError(format!("{e:#}")))?;
    }
    spec.engine.localization.mode =
        LocalizationMode::parse(&args.localization).ok_or_else(|| {
            UsageError(format!(
                "--localization: unknown mode {:?} (expected scan-matching, odometry or slam)",
                args.localization
            ))
        })?;
    spec.sim.odometry = parse_odometry_noise(&args.odometry_noise)?;
    match args.detector.as_str() {
        "model" if args.object_library.is_some() => {
            return Err(UsageError(
                "--object-library: only used with --detector opencv".into(),
            ))
        }
        "model" => {}
        "opencv" => {
            spec.sim.camera = Some(drivers::CameraImageConfig {
                library_dir: args.object_library.clone(),
                ..drivers::CameraImageConfig::default()
            });
        }
        other => {
            return Err(UsageError(format!(
                "--detector: unknown detector {other:?} (expected model or opencv)"
            )))
        }
    }
    // The world file's zones, checked here so that the error names the world.
    engine::map::zones::validate(&spec.zones)
        .map_err(|e| UsageError(format!("{}: {e}", args.world)))?;
    if let Some(path) = &args.zones {
        spec.zones = read_zones(path)?;
    }
    if let Some(dir) = &args.known_map {
        super::run_state::on_known_map(args, dir, &mut spec)?;
    }
    Ok(spec)
}

/// Largest zones file: 64 polygons of 256 corners, with room to spare.
const MAX_ZONES_FILE_BYTES: u64 = 4 << 20;

/// The `--zones` file, checked: errors name the file and the zone's field.
pub fn read_zones(path: &std::path::Path) -> Result<Vec<engine::map::zones::Zone>, UsageError> {
    let label = path.display();
    let text = drivers::input::read_text_bounded(path, MAX_ZONES_FILE_BYTES)
        .map_err(|e| UsageError(format!("--zones {label}: {e}")))?;
    let body: crate::serve::zones::ZonesBody = crate::serve::setup::parse_body(text.as_bytes())
        .map_err(|e| {
            let reason = e.message.trim_start_matches("request body: ").to_owned();
            UsageError(format!("--zones {label}: {reason}"))
        })?;
    crate::serve::zones::to_zones(&body.zones)
        .map_err(|e| UsageError(format!("--zones {label}: {e}")))
}

/// `paper` or `tour`; `flag` names the flag in the error.
pub fn parse_planner(flag: &str, name: &str) -> Result<Planner, UsageError> {
    Planner::parse(name).ok_or_else(|| {
        let names: Vec<&str> = Planner::ALL.iter().map(|p| p.name()).collect();
        UsageError(format!(
            "{flag}: unknown planner {name:?} (expected {})",
            names.join(" or ")
        ))
    })
}

/// `default`, `none`, or a non-negative factor on the default drift.
pub fn parse_odometry_noise(text: &str) -> Result<OdometryNoise, UsageError> {
    match text {
        "default" => Ok(OdometryNoise::default()),
        "none" => Ok(OdometryNoise::EXACT),
        _ => {
            let factor = text
                .parse::<f64>()
                .ok()
                .filter(|f| f.is_finite() && *f >= 0.0)
                .ok_or_else(|| {
                    UsageError(format!(
                        "--odometry-noise: expected default, none or a non-negative factor, got {text:?}"
                    ))
                })?;
            let d = OdometryNoise::default();
            let noise = OdometryNoise {
                enabled: factor > 0.0,
                translation_sigma_per_sqrt_m: d.translation_sigma_per_sqrt_m * factor,
                rotation_sigma_per_sqrt_rad: d.rotation_sigma_per_sqrt_rad * factor,
                rotation_sigma_per_sqrt_m: d.rotation_sigma_per_sqrt_m * factor,
                translation_scale_bias: d.translation_scale_bias * factor,
                rotation_scale_bias: d.rotation_scale_bias * factor,
                heading_bias_rad_per_m: d.heading_bias_rad_per_m * factor,
            };
            noise.check().map_err(|(field, rule, value)| {
                UsageError(format!(
                    "--odometry-noise {text}: {field} would be {value}, must be {rule}"
                ))
            })?;
            Ok(noise)
        }
    }
}

/// The snapshot a `run` asks for, checked before the mission starts.
pub fn snapshot_request(args: &RunArgs) -> Result<Option<SnapshotRequest>, UsageError> {
    if args.png.is_none() {
        return Ok(None);
    }
    let side = |flag: &str, v: u32| request::parse_side(flag, &v.to_string()).map_err(UsageError);
    Ok(Some(SnapshotRequest {
        width_px: side("--png-width", args.png_width)?,
        height_px: args
            .png_height
            .map(|h| side("--png-height", h))
            .transpose()?,
        layers: Layers::parse(&args.png_layers)
            .map_err(|e| UsageError(format!("--png-layers: {e}")))?,
        view_m: args
            .png_view
            .as_deref()
            .map(|v| request::parse_view(v).map_err(|e| UsageError(format!("--png-{e}"))))
            .transpose()?,
    }))
}

/// Runs a mission, prints its summary, writes its result JSON and the exports asked for.
pub fn run(args: &RunArgs) -> anyhow::Result<()> {
    use anyhow::Context;
    let spec = mission_spec(args)?;
    let png_request = snapshot_request(args)?;
    // The device is made before the mission, so a machine without a graphics driver fails
    // at once rather than after the mission; the report goes without its picture instead.
    let mut renderer = None;
    let mut renderer_error = None;
    if png_request.is_some() || args.report.is_some() {
        match renderer::Renderer::new() {
            Ok(r) => renderer = Some(r),
            Err(e) if png_request.is_some() => return Err(anyhow::Error::new(e).context("--png")),
            Err(e) => renderer_error = Some(e.to_string()),
        }
    }
    let mut map = None;
    let mut snapshot = None;
    let mut report_end = None;
    let mut event_log = crate::report::events::EventLog::default();
    let mut saved = None;
    let world_label = super::run_state::world_label(args, &spec);
    // Periodic saves go through the writer thread; the one at the end is written here.
    let writer = match (&args.save_state, args.save_every) {
        (Some(_), Some(_)) => Some(crate::saved_state::writer::StateWriter::spawn()?),
        _ => None,
    };
    let mut next_save_s = args.save_every.unwrap_or(f64::INFINITY);
    let observe = |sim: &drivers::Simulator, engine: &engine::Engine| {
        if let (Some(w), Some(dir), Some(every)) = (&writer, &args.save_state, args.save_every) {
            if sim.time_s() >= next_save_s {
                next_save_s = sim.time_s() + every;
                let saved =
                    super::run_state::saved_now(&spec, &world_label, sim, engine, "periodic");
                w.offer(crate::saved_state::writer::SaveJob {
                    dir: dir.clone(),
                    saved,
                });
            }
        }
    };
    let at_end =
        |sim: &drivers::Simulator, engine: &engine::Engine, rooms: &engine::rooms::RoomMap| {
            if args.save_state.is_some() {
                let s = super::run_state::saved_now(&spec, &world_label, sim, engine, "end");
                saved = Some((s, rooms.clone()));
            }
            if args.map_out.is_some() {
                map = Some(SemanticMap::from_engine(
                    &spec.world.name,
                    sim.time_s(),
                    engine,
                    rooms,
                ));
            }
            if png_request.is_some() {
                snapshot = Some(MapSnapshot::from_engine(engine, rooms));
            }
            if args.report.is_some() {
                report_end = Some(crate::report::from_run::RunEnd::from_engine(engine, rooms));
            }
        };
    let on_events = |engine: &engine::Engine, t_s: f64, events: &[engine::EngineEvent]| {
        for e in events {
            if let engine::EngineEvent::Located {
                pose, hit_fraction, ..
            } = e
            {
                eprintln!(
                    "found on the known map at ({:.2}, {:.2}, {:.2}), {:.0} % of the scan on its walls",
                    pose.x,
                    pose.y,
                    pose.theta,
                    hit_fraction * 100.0
                );
            }
        }
        if args.report.is_some() {
            event_log.add(engine, t_s, events);
        }
    };
    let (result, recording) =
        runner::run_hooked(&spec, args.mcap.as_deref(), observe, on_events, at_end)
            .context("mission failed")?;
    if let Some(mut w) = writer {
        w.finish();
    }
    if let (Some(dir), Some((s, rooms))) = (&args.save_state, &saved) {
        crate::saved_state::save(dir, s, Some(rooms)).context("--save-state")?;
        println!(
            "saved state {} at t = {:.1} s",
            dir.display(),
            s.state.now_s
        );
    }
    println!("{}", result.summary_line());
    if let Some(r) = &result.return_home {
        println!(
            "return home: {:.1} m in {:.1} s, ended {:.3} m from home ({})",
            r.distance_m,
            r.time_s,
            r.final_error_m,
            if r.reached { "reached" } else { "not reached" }
        );
    }
    if let Some(s) = recording {
        println!(
            "mission log {}: {} messages, {} bytes, {} dropped",
            s.file, s.written, s.bytes, s.dropped
        );
    }
    if let Some(path) = &args.out {
        let json = serde_json::to_string_pretty(&result).context("serialising the result")?;
        std::fs::write(path, json + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let (Some(path), Some(map)) = (&args.map_out, map) {
        let json = serde_json::to_string(&map).context("serialising the semantic map")?;
        std::fs::write(path, json + "\n").with_context(|| format!("writing {}", path.display()))?;
    }
    if let (Some(path), Some(req), Some(snapshot), Some(r)) =
        (&args.png, &png_request, &snapshot, renderer.as_mut())
    {
        let prepared = crate::snapshot::prepare(snapshot, req).map_err(anyhow::Error::msg)?;
        let png = r
            .render_png(&prepared.scene, prepared.width_px, prepared.height_px)
            .context("rendering the snapshot")?;
        std::fs::write(path, png).with_context(|| format!("writing {}", path.display()))?;
    }
    if let (Some(dir), Some(end)) = (&args.report, &report_end) {
        use crate::report::{from_run, picture};
        let why = renderer_error.as_deref().unwrap_or("no device");
        let picture = picture::render(renderer.as_mut().ok_or(why), &end.snapshot);
        if let crate::report::Picture::Unavailable(why) = &picture {
            eprintln!("report: without the map picture: {why}");
        }
        let report = from_run::report(&result, end, event_log, picture);
        let path = from_run::write_dir(dir, &report).context("--report")?;
        println!("report {}", path.display());
    }
    Ok(())
}

pub fn list_worlds() -> anyhow::Result<()> {
    for name in World::builtin_names() {
        match World::builtin(name) {
            Some(Ok(w)) => println!(
                "{name:10} {:6.1} m2 free, {:2} objects, {} rooms",
                w.free_area_m2(0.05),
                w.objects.len(),
                w.rooms.len()
            ),
            Some(Err(e)) => println!("{name:10} (invalid: {e})"),
            None => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_parse_and_bad_ones_say_why() {
        assert_eq!(parse_pose("1, -2.5,0.3"), Ok(Pose2::new(1.0, -2.5, 0.3)));
        assert!(parse_pose("1,2").unwrap_err().contains("x,y,theta"));
        assert!(parse_pose("1,2,NaN").unwrap_err().contains("NaN"));
        assert!(parse_pose("1,two,3").unwrap_err().contains("two"));
    }

    #[test]
    fn overridden_weights_make_a_custom_mission_and_flags_are_checked() {
        let args = RunArgs {
            lambda_dist: Some(0.2),
            sweep: "always".into(),
            ..RunArgs::default()
        };
        let spec = mission_spec(&args).expect("valid");
        assert_eq!(spec.strategy_name, "custom");
        assert_eq!(spec.weights.lambda_dist, 0.2);
        assert_eq!(spec.engine.sweep, SweepPolicy::Always);
        let preset = mission_spec(&RunArgs::default()).expect("valid");
        assert_eq!(preset.strategy_name, "combined");
        let bad = RunArgs {
            sweep: "sometimes".into(),
            ..RunArgs::default()
        };
        assert!(mission_spec(&bad)
            .unwrap_err()
            .to_string()
            .contains("--sweep"));
    }

    #[test]
    fn localization_and_drift_flags_are_checked() {
        let spec = mission_spec(&RunArgs::default()).expect("valid");
        assert_eq!(
            spec.engine.localization.mode,
            LocalizationMode::ScanMatching
        );
        assert_eq!(spec.sim.odometry, OdometryNoise::default());
        let args = RunArgs {
            localization: "odometry".into(),
            odometry_noise: "2".into(),
            ..RunArgs::default()
        };
        let spec = mission_spec(&args).expect("valid");
        assert_eq!(spec.engine.localization.mode, LocalizationMode::Odometry);
        assert_eq!(
            spec.sim.odometry.translation_scale_bias,
            2.0 * OdometryNoise::default().translation_scale_bias
        );
        assert!(!parse_odometry_noise("none").unwrap().enabled);
        for bad in ["-1", "NaN", "lots", "100"] {
            assert!(
                parse_odometry_noise(bad)
                    .unwrap_err()
                    .0
                    .contains("--odometry-noise"),
                "{bad}"
            );
        }
        assert_eq!(spec.engine.planner, Planner::Tour);
        let paper = RunArgs {
            planner: "paper".into(),
            ..RunArgs::default()
        };
        assert_eq!(mission_spec(&paper).unwrap().engine.planner, Planner::Paper);
        let bad = RunArgs {
            planner: "greedy".into(),
            ..RunArgs::default()
        };
        let e = mission_spec(&bad).unwrap_err().0;
        assert!(e.contains("--planner") && e.contains("greedy"), "{e}");
        let slam = RunArgs {
            localization: "slam".into(),
            ..RunArgs::default()
        };
        assert_eq!(
            mission_spec(&slam).expect("valid").engine.localization.mode,
            LocalizationMode::Slam
        );
        let bad = RunArgs {
            localization: "gmapping".into(),
            ..RunArgs::default()
        };
        assert!(mission_spec(&bad).unwrap_err().0.contains("--localization"));
        let dir = std::env::temp_dir().join(format!("slam-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("bad.json");
        std::fs::write(&file, r#"{"window_xy_m": -1}"#).unwrap();
        let bad = RunArgs {
            slam_config: Some(file.clone()),
            ..RunArgs::default()
        };
        let e = mission_spec(&bad).unwrap_err().0;
        assert!(e.contains("window_xy_m") && e.contains("bad.json"), "{e}");
        std::fs::write(&file, r#"{"submap_travel_m": 12}"#).unwrap();
        let ok = RunArgs {
            slam_config: Some(file),
            ..RunArgs::default()
        };
        assert_eq!(
            mission_spec(&ok)
                .expect("valid")
                .engine
                .slam
                .submap_travel_m,
            12.0
        );
    }

    #[test]
    fn a_localization_config_file_sets_the_matcher_and_names_its_errors() {
        let dir = std::env::temp_dir().join(format!("localization-config-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("matcher.json");
        let with = |text: &str| {
            std::fs::write(&file, text).unwrap();
            mission_spec(&RunArgs {
                localization_config: Some(file.clone()),
                localization: "slam".into(),
                ..RunArgs::default()
            })
        };
        let spec =
            with(r#"{"match_travel_m": 0.1, "odometry_scale_prior_sigma": 0.01}"#).expect("valid");
        let l = spec.engine.localization;
        assert_eq!(
            (l.match_travel_m, l.odometry_scale_prior_sigma),
            (0.1, 0.01)
        );
        // Fields left out keep their defaults; the mode is --localization's.
        let defaults = engine::localization::LocalizationParams::default();
        assert_eq!(l.search_xy_m, defaults.search_xy_m);
        assert_eq!(l.mode, LocalizationMode::Slam);
        for (text, names) in [
            (r#"{"search_xy_m": -1}"#, "search_xy_m"),
            (r#"{"serch_xy_m": 0.1}"#, "serch_xy_m"),
            (r#"{"mode": "odometry"}"#, "mode"),
            (r#"{"max_points": "many"}"#, "not localisation settings"),
            ("[1, 2]", "not a JSON object"),
        ] {
            let e = with(text).unwrap_err().0;
            assert!(
                e.contains(names) && e.contains("matcher.json"),
                "{text}: {e}"
            );
        }
    }
}
