//! The mission state machine on small simulated worlds: it starts, explores, gives up on what it
//! cannot reach, and ends.

use std::path::Path;

use drivers::{
    ActuatorCommand, Odometry, Pose2, RobotDriver, RobotSpec, SensorFrame, SimConfig, Simulator,
    World,
};

use super::*;
use crate::config::{Planner, Strategy};
use crate::decision::scoring::Dominant;
use crate::map::grid::Occupancy;

/// Four rooms off a corridor along a 12 x 6 m building, 1 m doors; the robot starts in the
/// corridor.
const ROOMS_OFF_A_CORRIDOR: &str = r#"{"walls": [[[0,0],[12,0],[12,6],[0,6],[0,0]],
    [[0,2],[1,2]], [[2,2],[4,2]], [[5,2],[7,2]], [[8,2],[10,2]], [[11,2],[12,2]],
    [[3,2],[3,6]], [[6,2],[6,6]], [[9,2],[9,6]]],
    "start": {"x": 1, "y": 1, "theta": 0}}"#;

fn world(json: &str) -> World {
    World::from_json_str(json, Path::new("."), "test.json", None).expect("valid test world")
}

/// Runs engine and simulator together until the engine finishes or `max_s` passes.
fn run(world: World, max_s: f64) -> (Engine, Simulator) {
    let config = EngineConfig {
        weights: Strategy::Combined.weights(),
        ..EngineConfig::default()
    };
    run_with(world, config, max_s)
}

fn run_with(world: World, config: EngineConfig, max_s: f64) -> (Engine, Simulator) {
    let mut sim = Simulator::new(world, SimConfig::default()).expect("simulator");
    let mut engine = Engine::new(config, sim.spec().clone()).expect("engine");
    let mut frames = Vec::new();
    while engine.outcome().is_none() && sim.time_s() < max_s {
        frames.clear();
        sim.poll(&mut frames).expect("poll");
        for f in &frames {
            for c in engine.handle(f) {
                sim.send(&c).expect("send");
            }
        }
        sim.step();
    }
    (engine, sim)
}

fn odometry(t: f64, pose: Pose2) -> SensorFrame {
    SensorFrame::Odometry(Odometry {
        stamp_s: t,
        pose,
        linear_m_s: 0.0,
        angular_rad_s: 0.0,
    })
}

#[test]
fn frames_with_non_finite_values_are_rejected_and_change_nothing() {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    assert!(engine
        .handle(&odometry(f64::NAN, Pose2::default()))
        .is_empty());
    assert!(engine
        .handle(&odometry(0.1, Pose2::new(f64::INFINITY, 0.0, 0.0)))
        .is_empty());
    assert_eq!(engine.stats().rejected_frames, 2);
    assert_eq!(engine.pose(), None);
    assert_eq!(engine.phase(), MissionPhase::Starting);
}

fn laser(t: f64, pose: Pose2) -> SensorFrame {
    SensorFrame::Laser(drivers::LaserScan {
        stamp_s: t,
        pose_in_odom: pose,
        laser_in_robot: Pose2::default(),
        angle_min_rad: -1.0,
        angle_increment_rad: 0.1,
        range_min_m: 0.05,
        range_max_m: 8.0,
        ranges_m: vec![2.0; 21],
    })
}

/// Regression (issue 16): a scan at x = 1e6 m made the grid ask for 17 TB, at 1e18 m it
/// panicked with `capacity overflow`. Far poses are refused as bad frames, and a scan the
/// map could only hold past its cell limit is refused the same way, leaving the map as it was.
#[test]
fn scans_the_map_cannot_hold_are_rejected_not_allocated() {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    engine.handle(&laser(0.0, Pose2::default()));
    let before = *engine.grid().geometry();
    assert!(before.width > 0);
    for x in [1e6, 1e18, f64::MAX] {
        engine.handle(&laser(0.1, Pose2::new(x, 0.0, 0.0)));
    }
    assert_eq!(engine.stats().rejected_frames, 3);
    // Within the pose limit, but 90 km from the map: past the grid's cell limit.
    engine.handle(&laser(0.2, Pose2::new(9e4, 9e4, 0.0)));
    assert_eq!(engine.stats().rejected_frames, 4);
    assert_eq!(*engine.grid().geometry(), before);
    assert!(
        engine.grid().geometry().len() <= crate::map::geometry::MAX_GRID_CELLS,
        "{:?}",
        engine.grid().geometry()
    );
}

#[test]
fn a_scan_the_motion_filter_skips_is_not_mapped_but_still_stops_the_robot() {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    let counts = |e: &Engine| e.grid().counts();
    // The first scan is always matched (against nothing) and mapped: a wall 2 m ahead.
    engine.handle(&laser(0.0, Pose2::default()));
    let mapped = counts(&engine);
    assert!(mapped.1 > 0);
    let far = engine.now.clear_ahead_m;
    assert!(far > 1.0, "{far}");
    // Standing still 0.1 s later, something 0.3 m ahead: not matched, not mapped, but the
    // safety rule sees it.
    let close = match laser(0.1, Pose2::default()) {
        SensorFrame::Laser(mut scan) => {
            scan.ranges_m.iter_mut().for_each(|r| *r = 0.3);
            SensorFrame::Laser(scan)
        }
        _ => unreachable!(),
    };
    engine.now.path_check_needed = false;
    engine.handle(&close);
    assert!(
        engine.now.clear_ahead_m < 0.3,
        "{}",
        engine.now.clear_ahead_m
    );
    assert!(engine.now.path_check_needed);
    assert_eq!(counts(&engine), mapped);
    let stats = engine.motion_filter_stats();
    assert_eq!((stats.matched, stats.skipped), (1, 1));
    assert_eq!(engine.localization().stats().scans, 1);
    // Past the travel threshold: matched and mapped again.
    let travel_m = engine.config().localization.match_travel_m;
    engine.handle(&laser(0.2, Pose2::new(travel_m + 0.01, 0.0, 0.0)));
    assert_eq!(engine.motion_filter_stats().matched, 2);
    assert_ne!(counts(&engine), mapped);
}

#[test]
fn with_odometry_alone_every_scan_is_mapped() {
    let mut config = EngineConfig::default();
    config.localization.mode = crate::localization::LocalizationMode::Odometry;
    let mut engine = Engine::new(config, RobotSpec::default()).expect("engine");
    for k in 0..3 {
        engine.handle(&laser(0.1 * k as f64, Pose2::default()));
    }
    assert_eq!(engine.localization().stats().scans, 3);
    assert_eq!(engine.motion_filter_stats(), Default::default());
}

#[test]
fn invalid_weights_are_refused() {
    let config = EngineConfig {
        weights: Weights {
            lambda_obj: -1.0,
            lambda_map: 1.0,
            lambda_dist: 0.6,
        },
        ..EngineConfig::default()
    };
    let err = Engine::new(config, RobotSpec::default()).expect_err("negative weight");
    assert!(err.to_string().contains("lambda_obj"), "{err}");
}

#[test]
fn waits_for_a_scan_then_turns_on_the_spot() {
    let mut sim = Simulator::new(
        world(r#"{"walls": [[[0,0],[4,0],[4,4],[0,4],[0,0]]], "start": {"x": 2, "y": 2}}"#),
        SimConfig::default(),
    )
    .expect("simulator");
    let mut engine = Engine::new(EngineConfig::default(), sim.spec().clone()).expect("engine");
    assert!(
        engine
            .handle(&odometry(0.0, Pose2::new(2.0, 2.0, 0.0)))
            .is_empty(),
        "no scan yet"
    );
    let mut frames = Vec::new();
    sim.poll(&mut frames).expect("poll");
    for f in &frames {
        engine.handle(f);
    }
    // The next control tick, now that a scan is in.
    let commands = engine.handle(&odometry(0.05, Pose2::new(2.0, 2.0, 0.0)));
    let Some(ActuatorCommand::Velocity(v)) = commands.last() else {
        panic!("expected a velocity command, got {commands:?}");
    };
    assert_eq!(v.linear_m_s, 0.0);
    assert_eq!(v.angular_rad_s, RobotSpec::default().max_angular_rad_s);
}

#[test]
fn a_small_room_is_explored_to_completion() {
    let (engine, sim) = run(
        world(
            r#"{"walls": [[[0,0],[4,0],[4,3],[0,3],[0,0]]],
                  "objects": [{"label": "box", "x": 3.0, "y": 1.0, "radius": 0.2}],
                  "start": {"x": 1, "y": 1.5, "theta": 0}}"#,
        ),
        600.0,
    );
    assert_eq!(engine.outcome(), Some(Outcome::Complete));
    assert_eq!(sim.collisions(), 0);
    let (seen, free) = engine.camera_coverage_counts();
    assert!(seen as f64 >= 0.95 * free as f64, "{seen} of {free}");
    assert!(engine.stats().goals_reached >= 1);
    assert!(engine.current_path().is_none());
}

/// Regression: under SLAM nothing matched in the engine's own localizer, so the pose
/// covariance the sightings' gates read grew with every metre of odometry (σ = 0.45 m after
/// 2 km on willow.json, where 9 of 40 objects were found). It is the front end's now.
#[test]
fn under_slam_the_pose_covariance_comes_from_the_matches_not_the_distance_driven() {
    let mut config = EngineConfig {
        weights: Strategy::Combined.weights(),
        ..EngineConfig::default()
    };
    config.localization.mode = crate::localization::LocalizationMode::Slam;
    let per_sqrt_m = config.localization.odometry_translation_sigma_per_sqrt_m;
    let (engine, _) = run_with(world(ROOMS_OFF_A_CORRIDOR), config, 2400.0);
    let trajectory = engine.trajectory();
    let driven_m: f64 = trajectory
        .windows(2)
        .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
        .sum();
    let odometry_sigma_m = per_sqrt_m * driven_m.sqrt();
    let c = engine.map.localizer.covariance();
    let sigma_m = c[(0, 0)].max(c[(1, 1)]).sqrt();
    assert!(driven_m > 10.0, "drove {driven_m} m");
    assert!(
        sigma_m < 0.5 * odometry_sigma_m,
        "σ {sigma_m} m after {driven_m} m (odometry alone: {odometry_sigma_m} m)"
    );
}

/// Four rooms off a corridor, 1 m doors. Both planners finish it; the tour's decisions carry
/// the tour, whose stops are all in the building, and it sweeps only where sweeping gains.
#[test]
fn both_planners_explore_rooms_off_a_corridor_and_the_tour_is_told() {
    let mut path_m = Vec::new();
    for planner in Planner::ALL {
        let config = EngineConfig {
            planner,
            ..EngineConfig::default()
        };
        let (mut engine, sim) = run_with(world(ROOMS_OFF_A_CORRIDOR), config, 2400.0);
        assert_eq!(engine.outcome(), Some(Outcome::Complete), "{planner:?}");
        assert_eq!(sim.collisions(), 0, "{planner:?}");
        let (seen, free) = engine.camera_coverage_counts();
        assert!(
            seen as f64 >= 0.95 * free as f64,
            "{planner:?}: {seen} of {free}"
        );
        let decisions: Vec<Decision> = engine
            .drain_events()
            .filter_map(|e| match e {
                EngineEvent::Decided(d) => Some(*d),
                _ => None,
            })
            .collect();
        let toured = decisions
            .iter()
            .filter(|d| !d.tour_in_map.is_empty())
            .count();
        match planner {
            Planner::Paper => assert_eq!(toured, 0),
            Planner::Tour => {
                assert!(toured >= 1, "no decision carried a tour");
                for d in &decisions {
                    for [x, y] in &d.tour_in_map {
                        assert!((0.0..=12.0).contains(x) && (0.0..=6.0).contains(y));
                    }
                }
                assert!(engine.stats().sweeps <= engine.stats().goals_reached);
            }
        }
        let t = engine.trajectory();
        path_m.push(
            t.windows(2)
                .map(|w| (w[1].x - w[0].x).hypot(w[1].y - w[0].y))
                .sum::<f64>(),
        );
    }
    println!("path paper {:.1} m, tour {:.1} m", path_m[0], path_m[1]);
}

/// The tour searches the travel map exactly only near the robot (three local radii) and
/// scores goals beyond on the coarse copy's costs; a goal chosen there must still get its
/// exact path, and the mission must end as it would.
#[test]
fn the_tour_goes_beyond_its_exact_travel_map_on_exact_paths() {
    let config = EngineConfig {
        planner: Planner::Tour,
        local_radius_m: 1.0,
        ..EngineConfig::default()
    };
    let reach_m = 3.0 * config.local_radius_m;
    let (engine, sim) = run_with(world(ROOMS_OFF_A_CORRIDOR), config, 2400.0);
    assert_eq!(engine.outcome(), Some(Outcome::Complete));
    assert_eq!(sim.collisions(), 0);
    let far: Vec<f64> = engine
        .goals()
        .iter()
        .map(|g| g.candidate.travel_m)
        .filter(|&d| d > reach_m)
        .collect();
    assert!(!far.is_empty(), "no goal beyond {reach_m} m");
    let reached = engine
        .goals()
        .iter()
        .filter(|g| g.candidate.travel_m > reach_m && g.outcome == GoalOutcome::Reached)
        .count();
    assert!(reached > 0, "none of {} far goals reached", far.len());
}

/// Regression: the laser sees a second room through a slot too narrow for the robot. Its
/// frontier is unreachable; the mission must end instead of trying for it forever.
#[test]
fn unreachable_frontier_seen_through_a_slot_does_not_hold_the_mission() {
    let (engine, sim) = run(
        world(
            r#"{"walls": [[[0,0],[8,0],[8,4],[0,4],[0,0]],
                            [[4,0],[4,1.8]], [[4,2.2],[4,4]]],
                  "start": {"x": 1.5, "y": 2.0, "theta": 0}}"#,
        ),
        1500.0,
    );
    assert!(
        matches!(
            engine.outcome(),
            Some(Outcome::Complete | Outcome::Exhausted)
        ),
        "ended {:?} at {:.0} s, stats {:?}",
        engine.outcome(),
        sim.time_s(),
        engine.stats()
    );
    assert_eq!(sim.collisions(), 0);
    assert!(
        sim.true_pose().x < 4.0,
        "the robot got through a 0.4 m slot"
    );
}

/// A room with one real object, a clean detector, and a ghost detection injected once: the
/// ghost is seen once and never again, so the improvement phase removes it; the real object
/// stays, near its true position, and the phases go exploring, improving, finished.
#[test]
fn the_improvement_phase_removes_a_ghost_and_keeps_the_real_object() {
    let w = world(
        r#"{"walls": [[[0,0],[5,0],[5,4],[0,4],[0,0]]],
              "objects": [{"label": "box", "x": 4.0, "y": 1.0, "radius": 0.2}],
              "start": {"x": 1, "y": 2, "theta": 0}}"#,
    );
    let mut sim_config = SimConfig::default();
    sim_config.detector.p_confusion = 0.0;
    sim_config.detector.p_false_per_image = 0.0;
    // Exact odometry: the ghost is injected where this scenario was built to put it (inside
    // the room); with drift the robot faces elsewhere at 5 s and the ghost lands beyond a wall.
    sim_config.odometry = drivers::OdometryNoise::EXACT;
    let mut sim = Simulator::new(w, sim_config).expect("simulator");
    let mut engine = Engine::new(EngineConfig::default(), sim.spec().clone()).expect("engine");
    let mut frames = Vec::new();
    let mut phases = vec![engine.phase()];
    let mut events = Vec::new();
    let mut injected = false;
    while engine.outcome().is_none() && sim.time_s() < 900.0 {
        frames.clear();
        sim.poll(&mut frames).expect("poll");
        if !injected && sim.time_s() > 5.0 {
            // A "plant" 2 m ahead of the robot, wherever it is looking now.
            // Frames carry odometry poses (the engine maps them through its correction).
            let pose = sim.pose_in_odom();
            frames.push(SensorFrame::Detections(drivers::Detections {
                stamp_s: sim.time_s(),
                pose_in_odom: pose,
                pan_rad: sim.pan_rad(),
                detections: vec![drivers::Detection {
                    label: "plant".into(),
                    bearing_rad: 0.0,
                    range_m: 1.5,
                    bearing_sigma_rad: 0.02,
                    range_sigma_m: 0.05,
                    confidence: 0.6,
                    image: None,
                }],
            }));
            injected = true;
        }
        for f in &frames {
            for c in engine.handle(f) {
                sim.send(&c).expect("send");
            }
        }
        if phases.last() != Some(&engine.phase()) {
            phases.push(engine.phase());
        }
        events.extend(engine.drain_events());
        sim.step();
    }
    assert_eq!(engine.outcome(), Some(Outcome::Complete));
    the_events_tell_the_same_mission(&engine, &events, &phases);
    assert_eq!(
        phases,
        vec![
            MissionPhase::Starting,
            MissionPhase::Exploring,
            MissionPhase::Improving,
            // The return home at the end (`homing.rs`).
            MissionPhase::ReturningHome,
            MissionPhase::Finished
        ]
    );
    let at_end_of_exploration = engine.tracks_at_exploration_end();
    assert!(at_end_of_exploration.iter().any(|t| t.label == "plant"));
    let tracks = engine.objects().tracks();
    assert_eq!(tracks.len(), 1, "{tracks:?}");
    assert_eq!(tracks[0].label, "box");
    // Scan matching anchors the map to within a fraction of a cell of the true frame (its
    // walls are quantised to 0.05 m cells): 0.05 m became too tight once the engine matched
    // scans instead of taking odometry as exact.
    assert!((tracks[0].mean() - nalgebra::Point2::new(4.0, 1.0)).norm() < 0.08);
    let removed_by_visit = engine
        .improvement_visits()
        .iter()
        .any(|v| v.label == "plant" && v.outcome == VisitOutcome::Removed);
    assert!(
        removed_by_visit || engine.improvement_counts().pruned == 1,
        "{:?} {:?}",
        engine.improvement_visits(),
        engine.improvement_counts()
    );
    assert_eq!(sim.collisions(), 0);
}

#[test]
fn bad_object_settings_are_refused_naming_the_field() {
    let mut config = EngineConfig::default();
    config.objects.gate_chi2 = f64::NAN;
    let err = Engine::new(config, RobotSpec::default()).expect_err("NaN gate");
    assert!(err.to_string().contains("objects.gate_chi2"), "{err}");
    let mut config = EngineConfig::default();
    config.improvement.look_images = 0;
    let err = Engine::new(config, RobotSpec::default()).expect_err("no look");
    assert!(err.to_string().contains("improvement.look_images"), "{err}");
}

/// A detection frame full of NaNs is counted and changes no track.
#[test]
fn nan_detections_never_reach_a_filter() {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    engine.handle(&odometry(0.0, Pose2::new(1.0, 1.0, 0.0)));
    let frame = SensorFrame::Detections(drivers::Detections {
        stamp_s: 0.1,
        pose_in_odom: Pose2::new(1.0, 1.0, 0.0),
        pan_rad: 0.0,
        detections: vec![drivers::Detection {
            label: "box".into(),
            bearing_rad: f64::NAN,
            range_m: 1.0,
            bearing_sigma_rad: 0.02,
            range_sigma_m: 0.05,
            confidence: 0.8,
            image: None,
        }],
    });
    engine.handle(&frame);
    assert!(engine.objects().tracks().is_empty());
    assert_eq!(engine.objects().stats().rejected_invalid, 1);
    let bad_pose = SensorFrame::Detections(drivers::Detections {
        stamp_s: 0.2,
        pose_in_odom: Pose2::new(f64::NAN, 1.0, 0.0),
        pan_rad: 0.0,
        detections: vec![],
    });
    engine.handle(&bad_pose);
    assert_eq!(engine.stats().rejected_frames, 1);
}

/// Both baselines map a two-room world completely, sweeping at each goal, and stop when no
/// frontier is left.
#[test]
fn the_baselines_explore_two_rooms_to_completion() {
    for selection in [
        crate::GoalSelection::NearestFrontier,
        crate::GoalSelection::EXPLORE_LITE,
    ] {
        let w = world(
            r#"{"walls": [[[0,0],[8,0],[8,4],[0,4],[0,0]], [[4,0],[4,1.5]], [[4,2.7],[4,4]]],
                  "start": {"x": 1, "y": 2, "theta": 0}}"#,
        );
        let mut sim = Simulator::new(w, SimConfig::default()).expect("simulator");
        let config = EngineConfig {
            weights: Strategy::NearestFrontier.weights(),
            selection,
            ..EngineConfig::default()
        };
        let mut engine = Engine::new(config, sim.spec().clone()).expect("engine");
        let mut frames = Vec::new();
        while engine.outcome().is_none() && sim.time_s() < 900.0 {
            frames.clear();
            sim.poll(&mut frames).expect("poll");
            for f in &frames {
                for c in engine.handle(f) {
                    sim.send(&c).expect("send");
                }
            }
            sim.step();
        }
        assert_eq!(engine.outcome(), Some(Outcome::Complete), "{selection:?}");
        assert_eq!(sim.collisions(), 0);
        assert!(engine.stats().sweeps >= engine.stats().goals_reached.min(1));
        // The far room was entered: its floor is mapped.
        let far = engine
            .grid()
            .geometry()
            .cell_of(nalgebra::Point2::new(6.5, 2.0));
        assert_eq!(engine.grid().state(far), Occupancy::Free, "{selection:?}");
        // Every goal came from a frontier region, scored by its own cost.
        assert!(engine.goals().iter().all(|g| g.candidate.map_cells > 0));
        // Regression: baseline goals counted as vision-dominated (0 >= 0) in plots.
        assert!(engine
            .goals()
            .iter()
            .all(|g| g.dominant == Dominant::Frontier));
    }
}

/// The engine's events agree with its state: every decision, goal, sweep and phase change
/// is told once, in order, and the story ends with the mission's end.
fn the_events_tell_the_same_mission(
    engine: &Engine,
    events: &[EngineEvent],
    phases: &[MissionPhase],
) {
    let count = |f: &dyn Fn(&EngineEvent) -> bool| events.iter().filter(|e| f(e)).count() as u64;
    let stats = engine.stats();
    assert_eq!(
        count(&|e| matches!(e, EngineEvent::Decided(_))),
        stats.decisions
    );
    assert_eq!(
        count(&|e| matches!(e, EngineEvent::GoalReached { .. })),
        stats.goals_reached
    );
    assert_eq!(
        count(&|e| matches!(e, EngineEvent::GoalAbandoned { .. })),
        stats.goals_abandoned
    );
    assert_eq!(
        count(&|e| matches!(e, EngineEvent::SweepStarted { .. })),
        stats.sweeps
    );
    let told_phases: Vec<MissionPhase> = events
        .iter()
        .filter_map(|e| match e {
            EngineEvent::PhaseChanged { phase, .. } => Some(*phase),
            _ => None,
        })
        .collect();
    assert_eq!(told_phases, phases[1..]);
    assert_eq!(
        count(&|e| matches!(e, EngineEvent::ExplorationEnded { .. })),
        1
    );
    assert_eq!(
        events.last(),
        Some(&EngineEvent::MissionFinished {
            t_s: match events.last() {
                Some(EngineEvent::MissionFinished { t_s, .. }) => *t_s,
                _ => f64::NAN,
            },
            outcome: Outcome::Complete,
        })
    );
    // Every track the map holds was added, and the plant that was removed was told so.
    for track in engine.objects().tracks() {
        assert!(events
            .iter()
            .any(|e| matches!(e, EngineEvent::TrackAdded { id, .. } if *id == track.id)));
    }
    let plant = events.iter().find_map(|e| match e {
        EngineEvent::TrackAdded { id, label, .. } if label == "plant" => Some(*id),
        _ => None,
    });
    assert!(plant.is_some_and(|plant| events
        .iter()
        .any(|e| matches!(e, EngineEvent::TrackRemoved { id, .. } if *id == plant))));
    // Each decision's goal is the goal it set, and its chosen candidate is that goal.
    let mut goal = 0;
    for e in events {
        if let EngineEvent::Decided(d) = e {
            if let Some(g) = d.goal {
                assert_eq!(g, goal);
                assert_eq!(
                    d.candidates[d.chosen.expect("a chosen candidate")].pose,
                    engine.goals()[g].candidate.pose
                );
                goal += 1;
            }
        }
    }
    assert_eq!(goal, engine.goals().len());
}

/// A hall 3 m wide, 2 m deep, crossed at y = 1 m by a wall with a gap of `gap_cells` (5 cm)
/// in its middle.
fn hall_with_gap(gap_cells: usize) -> crate::map::grid::OccupancyGrid {
    let side = (60 - gap_cells) / 2;
    let wall = format!(
        "{}{}{}",
        "#".repeat(side),
        ".".repeat(gap_cells),
        "#".repeat(60 - side - gap_cells)
    );
    let mut rows = vec![".".repeat(60); 19];
    rows.push(wall);
    rows.extend(vec![".".repeat(60); 20]);
    let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
    crate::testgrid::TestGrid::from_ascii(0.05, &refs).to_occupancy()
}

/// The path the robot was on, from below the wall through the gap, and the engine on the
/// hall with a gap too narrow for it (as the laser drew it near).
fn blocked_at_the_gap(planner: Planner) -> (Engine, Navigation, Pose2) {
    let config = EngineConfig {
        planner,
        ..EngineConfig::default()
    };
    let mut engine = Engine::new(config, RobotSpec::default()).expect("engine");
    engine.map.grid = hall_with_gap(8);
    let pose = Pose2::new(1.5, 0.4, std::f64::consts::FRAC_PI_2);
    let path = crate::planning::path::Path::from_points(vec![
        nalgebra::Point2::new(1.5, 0.4),
        nalgebra::Point2::new(1.5, 1.0),
        nalgebra::Point2::new(1.5, 1.7),
    ]);
    let follower =
        crate::planning::follower::Follower::new(engine.setup.follower_params, path, pose.theta);
    let nav = Navigation {
        follower,
        purpose: Purpose::Explore(0),
        heading_rad: pose.theta,
        best_remaining_m: 1.3,
        last_progress_s: 0.0,
        blocked_since_s: None,
        backing_until_s: None,
        precise_until_s: f64::NEG_INFINITY,
    };
    engine.prepare_costmap(&pose);
    (engine, nav, pose)
}

/// Regression (willow.json seed 2, perfect odometry): a gap about as wide as the robot looked
/// open from afar and closed as the robot came near, five times over 1,600 s, each time after
/// a drive across the building. Under the tour the gap stays closed to the planner.
#[test]
fn a_gap_that_closed_in_front_of_the_robot_stays_closed_to_the_tour() {
    let (mut engine, nav, pose) = blocked_at_the_gap(Planner::Tour);
    engine.close_passage(&nav);
    let keepouts = engine.map.keepouts.clone();
    assert_eq!(keepouts.len(), 1);
    let at = keepouts[0].center_in_map;
    assert!(
        (at.x - 1.5).abs() < 0.05 && (0.6..=1.1).contains(&at.y),
        "{at:?}"
    );
    let told = engine
        .drain_events()
        .filter(|e| matches!(e, EngineEvent::PassageClosed { .. }))
        .count();
    assert_eq!(told, 1);
    // Seen from afar, the gap is drawn a little wider again (16 cells, 0.8 m): still closed.
    engine.map.grid = hall_with_gap(16);
    let beyond = nalgebra::Point2::new(1.5, 1.7);
    let reaches = |engine: &mut Engine| {
        engine.prepare_costmap(&pose);
        let travel =
            crate::planning::travel::TravelMap::compute(&engine.scratch.costmap, pose.position());
        travel.cost_to(beyond).is_some()
    };
    assert!(!reaches(&mut engine), "the keepout holds the gap closed");
    engine.map.keepouts.clear();
    assert!(reaches(&mut engine), "without it the 0.8 m gap is open");
}

#[test]
fn the_paper_planner_closes_no_passage() {
    let (mut engine, nav, _) = blocked_at_the_gap(Planner::Paper);
    engine.close_passage(&nav);
    assert!(engine.map.keepouts.is_empty());
}

/// Regression (willow.json seed 2): the robot came into a room through a doorway the map drew
/// narrower than the robot, the laser stop held it in that doorway on the way out, and the
/// marks forgotten there were its only way out: the mission ended `exhausted` at 48 % of the
/// floor. Before it ends shut in, the forgotten marks come back.
#[test]
fn the_trodden_marks_forgotten_in_the_only_doorway_out_are_given_back() {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    // 0.5 m: closed to a 0.25 m robot unless it has been through.
    engine.map.grid = hall_with_gap(10);
    let mut drive = 0.4;
    while drive <= 1.7 {
        engine.map.grid.tread(nalgebra::Point2::new(1.5, drive));
        drive += 0.05;
    }
    let (inside, beyond) = (
        Pose2::new(1.5, 0.7, std::f64::consts::FRAC_PI_2),
        nalgebra::Point2::new(1.5, 1.7),
    );
    let reaches = |engine: &mut Engine| {
        engine.prepare_costmap(&inside);
        let travel =
            crate::planning::travel::TravelMap::compute(&engine.scratch.costmap, inside.position());
        travel.cost_to(beyond).is_some()
    };
    assert!(reaches(&mut engine), "the robot came through");
    // Held facing the doorway, 5 cm from what the laser sees in it.
    engine.now.clear_ahead_m = 0.05;
    engine.forget_trodden_ahead(&inside);
    assert_eq!(engine.stats().trodden_forgotten, 1);
    assert!(!reaches(&mut engine), "forgotten: shut in");
    assert!(engine.restore_forgotten_trodden());
    assert!(reaches(&mut engine), "given back");
    assert_eq!(engine.stats().trodden_restored, 1);
    assert!(
        !engine.restore_forgotten_trodden(),
        "nothing forgotten since"
    );
    for _ in 0..5 {
        engine.forget_trodden_ahead(&inside);
        engine.restore_forgotten_trodden();
    }
    assert_eq!(engine.stats().trodden_restored, 3, "at most three times");
}
