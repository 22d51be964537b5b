//! A headless mission: the built-in simulator driven by the engine as fast as the machine
//! allows, measured against the world's ground truth.

pub mod coverage;
pub mod frame_tally;
pub mod localization_score;
pub mod objects_score;
pub mod reachable;
pub mod result;
pub mod return_leg;
pub mod rooms_score;
pub mod stepper;
pub mod trajectory_metrics;
pub mod trajectory_samples;
pub mod zones;

use std::time::Instant;

use drivers::{SimConfig, Simulator, World};
pub use stepper::{engine_for, pump, pump_recorded, StepReport, Stepper};

use crate::export::SemanticMap;
use engine::rooms::RoomMap;
use engine::{Engine, EngineConfig, EngineEvent, Outcome, Strategy, VisitOutcome, Weights};
pub use result::{
    DecisionTimes, GoalSummary, ImprovementSummary, MissionOutcome, MissionResult, ObjectsReport,
    SeriesSample,
};

/// Everything that defines a mission; with the same spec, the same result (timings aside).
#[derive(Debug, Clone)]
pub struct MissionSpec {
    pub world: World,
    /// Name reported in results (`custom` when weights were overridden).
    pub strategy_name: String,
    pub weights: Weights,
    pub seed: u64,
    /// Simulated time after which the mission ends with `timeout`.
    pub max_sim_time_s: f64,
    /// Base engine configuration; weights and seed are set from this spec.
    pub engine: EngineConfig,
    /// Base simulator configuration; the seed is set from this spec.
    pub sim: SimConfig,
    /// The operator's zones at the start (the world file's, unless the request or the
    /// command line gives others): `engine::map::zones`.
    pub zones: Vec<engine::map::zones::Zone>,
    /// A new mission, one that continues a saved one, or one on a saved map.
    pub start: MissionStart,
}

/// How a mission begins (docs/saved-state.md).
#[derive(Debug, Clone, Default)]
pub enum MissionStart {
    #[default]
    Fresh,
    /// Continue the saved mission: its map, objects, clock and counts, the simulated robot
    /// where it truly stood.
    Resume(std::sync::Arc<crate::saved_state::SavedMission>),
    /// A new mission on the saved mission's map (grid, view-map, objects, zones), the robot
    /// where the [`engine::PoseOnMap`] says: told, or found by its first scan.
    KnownMap(
        std::sync::Arc<crate::saved_state::SavedMission>,
        engine::PoseOnMap,
    ),
}

impl MissionSpec {
    pub fn new(world: World, strategy: Strategy, seed: u64) -> Self {
        Self {
            zones: zones::from_world(&world),
            world,
            strategy_name: strategy.name().to_string(),
            weights: strategy.weights(),
            seed,
            max_sim_time_s: 3600.0,
            engine: EngineConfig {
                selection: strategy.selection(),
                ..EngineConfig::default()
            },
            sim: SimConfig::default(),
            start: MissionStart::Fresh,
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum MissionError {
    #[error(transparent)]
    Engine(#[from] engine::EngineError),
    #[error("simulator: {0}")]
    Simulator(#[from] drivers::SimError),
    #[error("robot driver: {0}")]
    Driver(#[from] drivers::DriverError),
    #[error("--max-sim-time must be a positive number of seconds, got {0}")]
    MaxSimTime(f64),
    #[error("internal error: the semantic map was not exported")]
    NoMap,
    #[error("zones: {0}")]
    Zones(#[from] engine::map::zones::ZoneError),
    #[error("mission log: {0}")]
    Recording(#[from] crate::recording::RecordingError),
    #[error("the robot was not found on the known map: {0}; give its pose in the map (--start-pose x,y,theta)")]
    NotLocated(String),
}

/// Coverage is sampled at every decision and at least this often.
const SERIES_PERIOD_S: f64 = 10.0;

/// Runs a whole mission.
pub fn run(spec: &MissionSpec) -> Result<MissionResult, MissionError> {
    run_observed(spec, |_, _| {})
}

/// Runs a whole mission and exports its final semantic map.
pub fn run_with_map(spec: &MissionSpec) -> Result<(MissionResult, SemanticMap), MissionError> {
    let mut map = None;
    let result = run_with_end(spec, |sim, engine, rooms| {
        map = Some(SemanticMap::from_engine(
            &spec.world.name,
            sim.time_s(),
            engine,
            rooms,
        ));
    })?;
    // `run_hooked` calls `at_end` once before it returns a result; a missing map would be a bug.
    map.map(|m| (result, m)).ok_or(MissionError::NoMap)
}

/// Runs a whole mission, calling `at_end` once with the simulator, the engine and the rooms
/// at the end, after the return home (for exports of the final map).
pub fn run_with_end(
    spec: &MissionSpec,
    at_end: impl FnOnce(&Simulator, &Engine, &RoomMap),
) -> Result<MissionResult, MissionError> {
    run_hooked(spec, None, |_, _| {}, |_, _, _| {}, at_end).map(|(result, _)| result)
}

/// [`run_with_end`], recorded into the MCAP file `mcap` (docs/mcap.md): the result, and
/// what the recording wrote (its drops among them).
pub fn run_with_end_recorded(
    spec: &MissionSpec,
    mcap: &std::path::Path,
    at_end: impl FnOnce(&Simulator, &Engine, &RoomMap),
) -> Result<(MissionResult, crate::recording::RecordingStatus), MissionError> {
    let (result, status) = run_hooked(spec, Some(mcap), |_, _| {}, |_, _, _| {}, at_end)?;
    // `run_hooked` finishes a recorder it was given, or fails.
    status.map(|s| (result, s)).ok_or(MissionError::Recording(
        crate::recording::RecordingError::Writer(mcap.display().to_string(), "no recording".into()),
    ))
}

/// Runs a whole mission, calling `observe` after every simulator step with the simulator and
/// the engine, for tools that record more than the result.
pub fn run_observed(
    spec: &MissionSpec,
    observe: impl FnMut(&Simulator, &Engine),
) -> Result<MissionResult, MissionError> {
    run_hooked(spec, None, observe, |_, _, _| {}, |_, _, _| {}).map(|(result, _)| result)
}

/// Runs a whole mission (recorded into `mcap` when given), handing every step's engine
/// events to `on_events` with the engine and the mission time (the report's event lines,
/// `report::events`), and calling `at_end` as [`run_with_end`] does.
pub fn run_with_events(
    spec: &MissionSpec,
    mcap: Option<&std::path::Path>,
    on_events: impl FnMut(&Engine, f64, &[EngineEvent]),
    at_end: impl FnOnce(&Simulator, &Engine, &RoomMap),
) -> Result<(MissionResult, Option<crate::recording::RecordingStatus>), MissionError> {
    run_hooked(spec, mcap, |_, _| {}, on_events, at_end)
}

/// Runs a whole mission with every hook: recorded into `mcap` when given, `observe` after
/// every step, `at_end` once at the end, after the return home.
pub fn run_hooked(
    spec: &MissionSpec,
    mcap: Option<&std::path::Path>,
    mut observe: impl FnMut(&Simulator, &Engine),
    mut on_events: impl FnMut(&Engine, f64, &[EngineEvent]),
    at_end: impl FnOnce(&Simulator, &Engine, &RoomMap),
) -> Result<(MissionResult, Option<crate::recording::RecordingStatus>), MissionError> {
    if !(spec.max_sim_time_s.is_finite() && spec.max_sim_time_s > 0.0) {
        return Err(MissionError::MaxSimTime(spec.max_sim_time_s));
    }
    let wall_start = Instant::now();
    let mut stepper = Stepper::new(spec)?;
    // The Foxglove view's channels go into the log beside its frames (docs/mcap.md).
    let mut recorded_channels = None;
    if let Some(path) = mcap {
        let recorder = crate::recording::start_run(path, spec, &stepper)?;
        let sink = crate::recording::McapSink::new(recorder.queue());
        let head_in_robot = drivers::RobotDriver::spec(&stepper.sim)
            .camera
            .head_in_robot;
        recorded_channels = Some(crate::foxglove::recorded::RecordedChannels::new(
            sink,
            head_in_robot,
        ));
        stepper.recorder = Some(recorder);
    }
    let resolution_m = stepper.engine.grid().params().resolution_m;
    let truth = spec.world.truth_grid(resolution_m);
    let robot_radius_m = drivers::RobotDriver::spec(&stepper.sim).radius_m;
    let reachable = reachable::reachable_floor(
        &truth,
        robot_radius_m,
        [spec.world.start.x, spec.world.start.y],
    );
    // With a boundary, every coverage figure is of the floor inside it.
    let (truth, reachable) = match zones::boundary(&spec.zones) {
        Some(b) => (
            zones::bounded_truth(&truth, b),
            zones::bounded_truth(&reachable, b),
        ),
        None => (truth, reachable),
    };
    let mut keep_out_watch = zones::KeepOutWatch::new(&spec.zones, robot_radius_m);

    let mut decision_ms = Vec::new();
    let mut series = Vec::new();
    let mut last_sample_s = f64::NEG_INFINITY;
    let mut before_improvement = None;
    let mut ate = localization_score::AteAccumulator::default();
    let mut odometry_ate = localization_score::AteAccumulator::default();
    let mut trajectories = trajectory_samples::TrajectorySamples::default();
    let outcome = loop {
        if let Some(ms) = stepper.step()?.decision_ms {
            decision_ms.push(ms);
            last_sample_s = f64::NEG_INFINITY;
        }
        // The engine's events since the last step: the runner needs only the end of
        // exploration, the recorded channels all of them.
        let events = drain_and_record(&mut stepper, recorded_channels.as_mut());
        on_events(&stepper.engine, stepper.sim.time_s(), &events);
        // A headless mission has no operator to say where the robot is.
        if let Some(reason) = events.iter().find_map(|e| match e {
            EngineEvent::NotLocated { reason, .. } => Some(reason.clone()),
            _ => None,
        }) {
            return Err(MissionError::NotLocated(reason));
        }
        let exploration_ended = events
            .iter()
            .any(|e| matches!(e, EngineEvent::ExplorationEnded { .. }));
        let (sim, engine) = (&stepper.sim, &stepper.engine);
        keep_out_watch.observe(&sim.true_pose());
        observe(sim, engine);
        if let Some(estimate) = engine.pose() {
            ate.add(&estimate, &sim.true_pose());
            odometry_ate.add(&sim.pose_in_odom(), &sim.true_pose());
            trajectories.offer(sim.time_s(), sim.true_pose(), estimate, sim.pose_in_odom());
        }
        if exploration_ended {
            before_improvement = Some((sim.time_s(), sim.distance_travelled_m()));
        }
        if sim.time_s() - last_sample_s >= SERIES_PERIOD_S
            && series.last().map(|s: &SeriesSample| s.t) != Some(sim.time_s())
        {
            series.push(sample(sim, engine, &truth));
            last_sample_s = sim.time_s();
        }
        // The mission's figures are taken as its work ends; the return home follows.
        if let Some(o) = engine.work_outcome() {
            break match o {
                Outcome::Complete => MissionOutcome::Complete,
                Outcome::Exhausted => MissionOutcome::Exhausted,
                Outcome::Stalled => MissionOutcome::Stalled,
            };
        }
        if sim.time_s() >= spec.max_sim_time_s {
            stepper.stop_robot()?;
            break MissionOutcome::Timeout;
        }
    };
    let (sim, engine) = (&stepper.sim, &stepper.engine);
    let last = sample(sim, engine, &truth);
    let reached = coverage::measure(&reachable, engine.grid(), engine.view_map());
    if series.last().map(|s: &SeriesSample| s.t) != Some(last.t) {
        series.push(last);
    }
    let (seen, free) = engine.camera_coverage_counts();
    let (end_t_s, end_m) = (sim.time_s(), sim.distance_travelled_m());
    let (before_t_s, before_m) = before_improvement.unwrap_or((end_t_s, end_m));
    let truth_objects = &spec.world.objects;
    let before_tracks = if engine.exploration_end().is_some() {
        engine.tracks_at_exploration_end()
    } else {
        engine.objects().tracks()
    };
    let objects = ObjectsReport {
        after: objects_score::score(truth_objects, engine.objects().tracks()),
        before_improvement: objects_score::score(truth_objects, before_tracks),
        stats: engine.objects().stats(),
    };
    let visits = engine.improvement_visits();
    let count = |o: VisitOutcome| visits.iter().filter(|v| v.outcome == o).count();
    let improvement = ImprovementSummary {
        started_at_s: engine.exploration_end().map(|e| e.t_s),
        exploration_outcome: engine.exploration_end().map(|e| e.outcome),
        path_length_m: end_m - before_m,
        sim_time_s: end_t_s - before_t_s,
        visits: visits.len(),
        confirmed: count(VisitOutcome::Confirmed),
        removed: count(VisitOutcome::Removed),
        not_visible: count(VisitOutcome::NotVisible),
        undecided: count(VisitOutcome::Undecided),
        unreachable: count(VisitOutcome::Unreachable),
        pruned: engine.improvement_counts().pruned,
        unconfirmed_dropped: engine.improvement_counts().unconfirmed,
    };
    let goals = engine
        .goals()
        .iter()
        .map(|g| GoalSummary {
            t: g.decided_at_s,
            pose: g.candidate.pose,
            s_obj: g.candidate.s_obj,
            s_map: g.candidate.s_map,
            s_dist: g.candidate.s_dist,
            score: g.candidate.score,
            obj_cells: g.candidate.obj_cells,
            map_cells: g.candidate.map_cells,
            travel_m: g.candidate.travel_m,
            dominant: g.dominant,
            source: g.candidate.source,
            outcome: g.outcome,
        })
        .collect();
    let localizer = engine.localization();
    let walls = localization_score::true_wall_cells(&spec.world, resolution_m);
    let localization = localization_score::LocalizationReport {
        mode: localizer.params().mode,
        ate: ate.report(),
        odometry_ate: odometry_ate.report(),
        trajectory: trajectories.estimate_metrics(),
        odometry_trajectory: trajectories.odometry_metrics(),
        map_accuracy: localization_score::map_accuracy(&walls, engine.grid()),
        stats: localizer.stats(),
        motion_filter: engine.motion_filter_stats(),
        events: localizer
            .events()
            .iter()
            .take(localization_score::MAX_REPORTED_EVENTS)
            .copied()
            .collect(),
        slam: engine
            .slam_stats()
            .map(|(stats, map_rebuilds)| localization_score::SlamReport {
                stats,
                map_rebuilds,
            }),
    };
    let rooms_report = rooms_score::score(&spec.world, &engine.rooms()?);
    let result = MissionResult {
        world: spec.world.name.clone(),
        strategy: spec.strategy_name.clone(),
        planner: spec.engine.planner,
        lambdas: spec.weights,
        sweep: spec.engine.sweep_policy(),
        seed: spec.seed,
        outcome,
        sim_time_s: sim.time_s(),
        path_length_m: sim.distance_travelled_m(),
        decisions: engine.stats().decisions,
        collisions: sim.collisions(),
        laser_coverage: last.laser_coverage,
        camera_coverage: last.camera_coverage,
        camera_coverage_of_known: if free > 0 {
            seen as f64 / free as f64
        } else {
            0.0
        },
        free_area_m2: truth.free_count() as f64 * resolution_m * resolution_m,
        laser_coverage_reachable: reached.laser,
        camera_coverage_reachable: reached.camera,
        reachable_area_m2: reachable.free_area_m2(),
        wall_time_s: wall_start.elapsed().as_secs_f64(),
        decision_ms: DecisionTimes::from_ms(decision_ms),
        engine: engine.stats(),
        series,
        goals,
        objects,
        improvement,
        rooms: rooms_report,
        localization,
        zones: (!spec.zones.is_empty()).then(|| keep_out_watch.report(&spec.zones)),
        return_home: None,
    };
    let mut result = result;
    let each_step = |stepper: &mut Stepper| {
        let events = drain_and_record(stepper, recorded_channels.as_mut());
        on_events(&stepper.engine, stepper.sim.time_s(), &events);
        observe(&stepper.sim, &stepper.engine);
    };
    result.return_home = if outcome == MissionOutcome::Timeout {
        return_leg::drive_home_after_timeout(&mut stepper, each_step)?
    } else {
        return_leg::drive_home(&mut stepper, each_step)?
    };
    // The exports (the map, the PNG) are of the mission as it ended, home again.
    let (sim, engine) = (&stepper.sim, &stepper.engine);
    let rooms = engine.rooms()?;
    if let Some(channels) = recorded_channels.as_mut() {
        // The rooms are segmented at the end only: the log's `/rooms` gets them with the
        // mission's last publication.
        let msg = crate::serve::messages::RoomsMsg {
            rooms: rooms.rooms.clone(),
            doors: rooms.doors.clone(),
        };
        channels.finish_with_rooms(engine, sim.time_s(), sim.pan_rad(), msg);
    }
    at_end(sim, engine, &rooms);
    let recording = match stepper.recorder.take() {
        Some(r) => Some(crate::recording::finish_run(r, &stepper.engine, &result)?),
        None => None,
    };
    Ok((result, recording))
}

/// The engine's events since the last step, after the mission log's Foxglove channels (when
/// recording) took the step with them.
fn drain_and_record(
    stepper: &mut Stepper,
    channels: Option<&mut crate::foxglove::recorded::RecordedChannels>,
) -> Vec<EngineEvent> {
    let events: Vec<EngineEvent> = stepper.engine.drain_events().collect();
    if let Some(channels) = channels {
        channels.step(
            &stepper.engine,
            stepper.sim.time_s(),
            stepper.sim.pan_rad(),
            stepper.last_frames(),
            &events,
        );
    }
    events
}

fn sample(sim: &Simulator, engine: &Engine, truth: &drivers::TruthGrid) -> SeriesSample {
    let c = coverage::measure(truth, engine.grid(), engine.view_map());
    SeriesSample {
        t: sim.time_s(),
        distance_m: sim.distance_travelled_m(),
        laser_coverage: c.laser,
        camera_coverage: c.camera,
    }
}
