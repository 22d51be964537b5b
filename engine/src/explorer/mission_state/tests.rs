//! A mission saved part-way on a small simulated building and continued: the state round
//! trips, the continued engine keeps the map and the objects, starts at the saved pose, ends
//! the mission, and does so the same way twice.

use std::path::Path;

use drivers::{RobotDriver, SimConfig, SimResume, Simulator, World};

use super::*;
use crate::config::Strategy;
use crate::localization::LocalizationMode;
use crate::SetPoseError;

/// Four rooms off a corridor (explorer/zoning_tests.rs), with two objects.
const ROOMS: &str = r#"{"walls": [[[0,0],[12,0],[12,6],[0,6],[0,0]],
    [[0,2],[1,2]], [[2,2],[4,2]], [[5,2],[7,2]], [[8,2],[10,2]], [[11,2],[12,2]],
    [[3,2],[3,6]], [[6,2],[6,6]], [[9,2],[9,6]]],
    "objects": [{"label": "chair", "x": 1.5, "y": 4.5, "radius": 0.2}, {"label": "plant", "x": 7.5, "y": 5.0, "radius": 0.2}],
    "start": {"x": 1, "y": 1, "theta": 0}}"#;

fn world() -> World {
    World::from_json_str(ROOMS, Path::new("."), "t.json", None).expect("world")
}

fn config() -> EngineConfig {
    EngineConfig {
        weights: Strategy::Combined.weights(),
        ..EngineConfig::default()
    }
}

/// Steps `sim` and `engine` until the engine finishes or `until_s` passes.
fn run(sim: &mut Simulator, engine: &mut Engine, until_s: f64) {
    let mut frames = Vec::new();
    while engine.outcome().is_none() && sim.time_s() < until_s {
        frames.clear();
        sim.poll(&mut frames).expect("poll");
        for f in &frames {
            for c in engine.handle(f) {
                sim.send(&c).expect("send");
            }
        }
        sim.step();
    }
}

/// A mission saved at 60 s: the state, and where the simulated robot really stood.
fn saved_at_60_s() -> (MissionState, SimResume) {
    let mut sim = Simulator::new(world(), SimConfig::default()).expect("simulator");
    let mut engine = Engine::new(config(), sim.spec().clone()).expect("engine");
    run(&mut sim, &mut engine, 60.0);
    assert!(
        engine.outcome().is_none(),
        "the mission is still going at 60 s"
    );
    let at = SimResume {
        pose: sim.true_pose(),
        steps: sim.steps(),
        distance_m: sim.distance_travelled_m(),
        collisions: sim.collisions(),
    };
    (engine.mission_state(), at)
}

fn continued(state: &MissionState, at: SimResume) -> (Simulator, Engine) {
    let sim_config = SimConfig {
        seed: 7,
        ..SimConfig::default()
    };
    let sim = Simulator::resumed(world(), sim_config, at).expect("simulator");
    let engine = Engine::resume(config(), sim.spec().clone(), state.clone()).expect("resume");
    (sim, engine)
}

#[test]
fn the_state_round_trips_through_a_resumed_engine() {
    let (state, _) = saved_at_60_s();
    assert!(!state.grid.geometry.is_empty() && state.seen.iter().any(|&s| s));
    let spec = drivers::RobotSpec::default();
    let resumed = Engine::resume(config(), spec, state.clone()).expect("resume");
    let mut again = resumed.mission_state();
    // The pose comes with the first frame.
    assert_eq!(again.pose_in_map, None);
    again.pose_in_map = state.pose_in_map;
    assert_eq!(again, state);
}

/// Regression: a server restarted during a mission lost the operator's room names, the
/// deletions' suppressions and the parameters (they were not in the state).
#[test]
fn the_operators_corrections_and_parameters_survive_a_resume() {
    let (_, at) = saved_at_60_s();
    let mut sim = Simulator::new(world(), SimConfig::default()).expect("simulator");
    let mut engine = Engine::new(config(), sim.spec().clone()).expect("engine");
    run(&mut sim, &mut engine, 60.0);
    let id = engine.objects().tracks()[0].id;
    engine.delete_object(id).expect("delete");
    let rename = crate::rooms::RoomCorrection::Rename {
        at_m: [1.0, 1.0],
        name: "Lobby".into(),
    };
    engine
        .correct_rooms(rename.clone(), [1, 1])
        .expect("rename");
    let changes = crate::parameters::ParameterChanges {
        camera_coverage_goal: Some(0.9),
        max_linear_m_s: Some(0.3),
        ..Default::default()
    };
    let parameters = engine.set_parameters(&changes).expect("parameters");
    let state = engine.mission_state();
    assert_eq!(state.suppressions.len(), 1);
    let (_, resumed) = continued(&state, at);
    assert_eq!(resumed.room_corrections().list(), [rename]);
    assert_eq!(resumed.objects().suppressions(), state.suppressions);
    assert_eq!(resumed.parameters(), parameters);
    // A hostile suppression is refused, naming it.
    let mut bad = state.clone();
    bad.suppressions[0].radius_m = f64::NAN;
    let error = Engine::resume(config(), drivers::RobotSpec::default(), bad)
        .expect_err("refused")
        .to_string();
    assert!(error.contains("suppressions[0].radius_m"), "{error}");
}

#[test]
fn a_continued_mission_keeps_its_map_starts_where_it_stood_and_finishes_the_same_way_twice() {
    let (state, at) = saved_at_60_s();
    let seen_before = state.seen.iter().filter(|&&s| s).count();
    let ids_before: Vec<_> = state.tracks.iter().map(|t| t.id).collect();
    let (mut sim, mut engine) = continued(&state, at);
    assert_eq!(sim.time_s(), at.steps as f64 * SimConfig::default().dt_s);
    // The first frame puts the robot where it was saved, whatever odometry says.
    let soon_s = sim.time_s() + 0.05;
    run(&mut sim, &mut engine, soon_s);
    let pose = engine.pose().expect("a pose after the first frame");
    let saved = state.pose_in_map.expect("a saved pose");
    assert!(
        pose.distance_to(&saved) < 0.02,
        "{pose:?} against {saved:?}"
    );
    // Its tracks are the saved ones, ids included, and new ones get new ids.
    let ids_now: Vec<_> = engine.objects().tracks().iter().map(|t| t.id).collect();
    assert_eq!(ids_now, ids_before);
    assert!(engine.objects().next_id() >= state.next_track_id);
    run(&mut sim, &mut engine, 1500.0);
    assert!(engine.outcome().is_some(), "the continued mission finishes");
    assert!(engine.view_map().seen_count() >= seen_before);
    let (seen, free) = engine.camera_coverage_counts();
    assert!(
        seen as f64 / free as f64 > 0.9,
        "camera coverage {seen}/{free}"
    );
    // The same state and seed: the same continued mission.
    let (mut sim2, mut engine2) = continued(&state, at);
    run(&mut sim2, &mut engine2, 1500.0);
    assert_eq!(engine2.trajectory(), engine.trajectory());
    assert_eq!(engine2.stats(), engine.stats());
}

#[test]
fn a_state_that_does_not_fit_is_refused_naming_the_part() {
    let (state, _) = saved_at_60_s();
    let spec = drivers::RobotSpec::default();
    let mut short = state.clone();
    short.seen.pop();
    let e = Engine::resume(config(), spec.clone(), short).expect_err("short view-map");
    assert!(e.to_string().contains("view-map"), "{e}");
    let mut bad = state.clone();
    bad.grid.log_odds[3] = f32::NAN;
    let e = Engine::resume(config(), spec.clone(), bad).expect_err("NaN log-odds");
    assert!(e.to_string().contains("cell 3"), "{e}");
    let mut slam = config();
    slam.localization.mode = LocalizationMode::Slam;
    let e = Engine::resume(slam, spec, state).expect_err("slam");
    assert!(e.to_string().contains("slam"), "{e}");
}

/// An L-shaped floor with a stub wall and a pillar: no two places in it look alike.
const L_FLOOR: &str = r#"{"walls": [[[0,0],[10,0],[10,4],[4,4],[4,8],[0,8],[0,0]],
    [[2,0],[2,1.5]], [[6.5,2.5],[7,2.5],[7,3],[6.5,3],[6.5,2.5]]],
    "objects": [{"label": "chair", "x": 1.0, "y": 6.0, "radius": 0.2}],
    "start": {"x": 1, "y": 1, "theta": 0}}"#;

fn l_floor(start: drivers::Pose2) -> World {
    let mut w = World::from_json_str(L_FLOOR, Path::new("."), "l.json", None).expect("world");
    w.start = start;
    w
}

/// Steps a mission on `world`'s known map until `until_s`, collecting the engine's events.
fn on_known_map(
    world: World,
    state: &MissionState,
    at: PoseOnMap,
    until_s: f64,
) -> (Simulator, Engine, Vec<super::super::EngineEvent>) {
    let mut sim = Simulator::new(world, SimConfig::default()).expect("simulator");
    let mut engine =
        Engine::on_known_map(config(), sim.spec().clone(), state, at).expect("on known map");
    run(&mut sim, &mut engine, until_s);
    let events = engine.drain_events().collect();
    (sim, engine, events)
}

#[test]
fn a_mission_on_a_known_map_finds_the_robot_by_its_first_scan() {
    let first_start = drivers::Pose2::new(1.0, 1.0, 0.0);
    let mut sim = Simulator::new(l_floor(first_start), SimConfig::default()).expect("simulator");
    let mut engine = Engine::new(config(), sim.spec().clone()).expect("engine");
    run(&mut sim, &mut engine, 200.0);
    let state = engine.mission_state();
    // The second robot starts elsewhere, turned; the saved map's frame is the world's (the
    // simulator's odometry starts at the start pose).
    let start = drivers::Pose2::new(7.5, 1.5, 2.0);
    let truth = start;
    let (_, engine, events) = on_known_map(l_floor(start), &state, PoseOnMap::Locate, 1.0);
    let located = events.iter().find_map(|e| match e {
        super::super::EngineEvent::Located { pose, .. } => Some(*pose),
        _ => None,
    });
    let located = located.expect("a located event");
    assert!(
        located.distance_to(&truth) < 0.1
            && drivers::wrap_angle(located.theta - truth.theta).abs() < 0.05,
        "{located:?} against {truth:?}"
    );
    let pose = engine.pose().expect("a pose once located");
    assert!(pose.distance_to(&truth) < 0.1, "{pose:?} against {truth:?}");
    assert!(!engine.awaiting_pose());
}

#[test]
fn a_first_scan_that_fits_two_places_waits_for_the_operators_pose() {
    // The four rooms are alike: the corridor seen from the start is the corridor seen from
    // one door further.
    let (state, _) = saved_at_60_s();
    let (mut sim, mut engine, events) = on_known_map(world(), &state, PoseOnMap::Locate, 5.0);
    let reason = events.iter().find_map(|e| match e {
        super::super::EngineEvent::NotLocated { reason, .. } => Some(reason.clone()),
        _ => None,
    });
    let reason = reason.expect("a not-located event");
    assert!(reason.contains("fits two places"), "{reason}");
    assert!(engine.awaiting_pose());
    assert!(engine.pose().is_none(), "no pose while it is not known");
    assert_eq!(engine.stats().decisions, 0, "nothing decided meanwhile");
    assert_eq!(sim.distance_travelled_m(), 0.0, "the robot stood still");
    // Told where it is, it sets off.
    let bad = drivers::Pose2::new(f64::NAN, 0.0, 0.0);
    assert!(matches!(
        engine.set_pose_in_map(bad),
        Err(SetPoseError::OutOfRange { .. })
    ));
    engine
        .set_pose_in_map(drivers::Pose2::new(1.0, 1.0, 0.0))
        .expect("the operator's pose");
    run(&mut sim, &mut engine, 40.0);
    assert!(!engine.awaiting_pose());
    assert!(engine.stats().decisions > 0, "the mission started");
    let pose = engine.pose().expect("a pose");
    let truth = sim.true_pose();
    assert!(pose.distance_to(&truth) < 0.3, "{pose:?} against {truth:?}");
    assert_eq!(
        engine.set_pose_in_map(drivers::Pose2::new(0.0, 0.0, 0.0)),
        Err(SetPoseError::NotAwaiting)
    );
}
