//! The operator's goal and home on a drawn map and on small simulated worlds: refused goals
//! say why, a goal is reached and exploration waits, resume goes on, and the mission ends at
//! home.

use std::path::Path;

use drivers::{Pose2, RobotDriver, RobotSpec, SimConfig, Simulator, World};

use super::*;

/// A hall 3 m x 2 m cut in two at y = 1 m by a wall without a gap; the robot below it.
fn engine_in_a_cut_hall() -> Engine {
    let mut rows = vec![".".repeat(60); 19];
    rows.push("#".repeat(60));
    rows.extend(vec![".".repeat(60); 20]);
    let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    engine.map.grid = crate::testgrid::TestGrid::from_ascii(0.05, &refs).to_occupancy();
    engine.now.pose = Some(Pose2::new(1.5, 0.45, 0.0));
    engine.state = State::Deciding;
    engine
}

#[test]
fn goals_the_robot_cannot_stand_on_are_refused_with_the_reason() {
    let mut engine = engine_in_a_cut_hall();
    let refused = |e: &mut Engine, x: f64, y: f64| e.go_to(x, y, None).expect_err("refused");
    assert!(matches!(
        refused(&mut engine, f64::NAN, 0.5),
        GoToError::NotFinite
    ));
    assert!(matches!(
        refused(&mut engine, 50.0, 0.5),
        GoToError::OutsideMap { .. }
    ));
    let in_wall = refused(&mut engine, 1.5, 0.97);
    assert!(matches!(in_wall, GoToError::InWall { .. }), "{in_wall}");
    assert_eq!(in_wall.to_string(), "the goal (1.50, 0.97) m is in a wall");
    // Free, but closer to the wall than the planner's inflation radius.
    let close = refused(&mut engine, 1.5, 0.72);
    assert!(matches!(close, GoToError::Blocked { .. }), "{close}");
    let beyond = refused(&mut engine, 1.5, 1.6);
    assert!(matches!(beyond, GoToError::Unreachable { .. }), "{beyond}");
    // Nothing was interrupted: the mission was left as it was.
    assert!(engine.operator_goal().is_none());
    assert_eq!(engine.phase(), MissionPhase::Exploring);
    // A reachable goal is accepted and pauses exploration.
    engine.go_to(0.6, 0.4, Some(1.0)).expect("reachable");
    assert_eq!(engine.phase(), MissionPhase::OperatorGoal);
    let goal = engine.operator_goal().expect("set");
    assert_eq!(
        (goal.status, goal.kind),
        (GoalStatus::Driving, GoalKind::Point)
    );
    assert!(engine.current_path().is_some());
}

#[test]
fn no_goal_before_the_first_look_around() {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    assert_eq!(engine.go_to(1.0, 1.0, None), Err(GoToError::NotStarted));
    assert_eq!(engine.return_home(), Err(GoToError::NotStarted));
    assert_eq!(engine.resume_exploration(), Err(GoToError::NoGoal));
    assert_eq!(
        engine.set_home(Pose2::new(f64::INFINITY, 0.0, 0.0)),
        Err(GoToError::BadHome)
    );
}

/// Two rooms, 1 m door; the robot starts in the left one.
const TWO_ROOMS: &str = r#"{"walls": [[[0,0],[8,0],[8,4],[0,4],[0,0]],
    [[4,0],[4,1.5]], [[4,2.5],[4,4]]],
    "start": {"x": 1, "y": 1, "theta": 0}}"#;

struct Mission {
    sim: Simulator,
    engine: Engine,
    frames: Vec<drivers::SensorFrame>,
}

impl Mission {
    fn new(config: EngineConfig) -> Self {
        let world = World::from_json_str(TWO_ROOMS, Path::new("."), "two.json", None)
            .expect("valid test world");
        let sim = Simulator::new(world, SimConfig::default()).expect("simulator");
        let engine = Engine::new(config, sim.spec().clone()).expect("engine");
        Self {
            sim,
            engine,
            frames: Vec::new(),
        }
    }

    /// Steps until `done` or `max_s` of simulated time; whether `done` held.
    fn run_until(&mut self, max_s: f64, mut done: impl FnMut(&Engine) -> bool) -> bool {
        while self.sim.time_s() < max_s {
            if done(&self.engine) {
                return true;
            }
            self.frames.clear();
            self.sim.poll(&mut self.frames).expect("poll");
            for f in &self.frames {
                for c in self.engine.handle(f) {
                    self.sim.send(&c).expect("send");
                }
            }
            self.sim.step();
        }
        done(&self.engine)
    }

    fn true_distance_to(&self, x: f64, y: f64) -> f64 {
        let p = self.sim.true_pose();
        (p.x - x).hypot(p.y - y)
    }
}

#[test]
fn the_robot_drives_to_the_goal_waits_there_and_resumes_on_request() {
    let mut m = Mission::new(EngineConfig::default());
    assert!(m.run_until(60.0, |e| e.phase() == MissionPhase::Exploring
        && e.stats().decisions >= 2));
    let (x, y, theta) = (2.5, 3.0, std::f64::consts::FRAC_PI_2);
    m.engine
        .go_to(x, y, Some(theta))
        .expect("a free goal in the first room");
    let reached = m.run_until(m.sim.time_s() + 60.0, |e| {
        e.operator_goal().map(|g| g.status) == Some(GoalStatus::Reached)
    });
    assert!(reached, "{:?}", m.engine.operator_goal());
    let error_m = m.true_distance_to(x, y);
    assert!(error_m < 0.2, "{error_m} m from the goal");
    let heading_error = drivers::wrap_angle(m.sim.true_pose().theta - theta).abs();
    assert!(heading_error < 0.25, "{heading_error} rad off");
    // Exploration waits: no decision, the robot stays.
    let decisions = m.engine.stats().decisions;
    let at = m.sim.true_pose();
    m.run_until(m.sim.time_s() + 20.0, |_| false);
    assert_eq!(m.engine.stats().decisions, decisions);
    assert!(m.sim.true_pose().distance_to(&at) < 0.05);
    assert_eq!(m.engine.phase(), MissionPhase::OperatorGoal);
    // Resumed, it explores on, and returns home at the end.
    m.engine.resume_exploration().expect("a goal to clear");
    assert!(m.engine.operator_goal().is_none());
    assert!(m.run_until(1200.0, |e| e.outcome().is_some()));
    assert!(m.engine.stats().decisions > decisions);
    let leg = m.engine.return_leg().expect("returned");
    assert!(leg.reached);
    let home_m = m.true_distance_to(1.0, 1.0);
    assert!(home_m < 0.2, "ended {home_m} m from home");
    assert_eq!(m.sim.collisions(), 0);
}

#[test]
fn a_cancelled_goal_stops_the_robot_and_an_operator_return_goes_home() {
    let mut m = Mission::new(EngineConfig::default());
    assert!(m.run_until(60.0, |e| e.stats().decisions >= 2));
    m.engine.go_to(3.0, 3.0, None).expect("free");
    m.run_until(m.sim.time_s() + 1.5, |_| false);
    m.engine.cancel_goal().expect("driving");
    assert_eq!(
        m.engine.operator_goal().map(|g| g.status),
        Some(GoalStatus::Cancelled)
    );
    m.run_until(m.sim.time_s() + 5.0, |_| false);
    let at = m.sim.true_pose();
    m.run_until(m.sim.time_s() + 5.0, |_| false);
    assert!(m.sim.true_pose().distance_to(&at) < 0.02, "stands still");
    m.engine
        .set_home(Pose2::new(2.0, 2.0, 0.0))
        .expect("a dock");
    m.engine.return_home().expect("home is reachable");
    assert!(m.run_until(m.sim.time_s() + 60.0, |e| {
        e.operator_goal().map(|g| g.status) == Some(GoalStatus::Reached)
    }));
    assert!(m.true_distance_to(2.0, 2.0) < 0.2);
    assert_eq!(
        m.engine.operator_goal().map(|g| g.kind),
        Some(GoalKind::Home)
    );
}

#[test]
fn without_return_home_the_mission_ends_where_its_work_ends() {
    let config = EngineConfig {
        return_home: false,
        ..EngineConfig::default()
    };
    let mut m = Mission::new(config);
    assert!(m.run_until(1200.0, |e| e.outcome().is_some()));
    assert!(m.engine.return_leg().is_none());
    assert_eq!(m.engine.work_outcome(), m.engine.outcome());
    let mut home = Mission::new(EngineConfig::default());
    assert!(home.run_until(1200.0, |e| e.work_outcome().is_some()));
    // The same mission up to the end of its work; then the return.
    assert_eq!(home.engine.stats().decisions, m.engine.stats().decisions);
    assert_eq!(home.sim.time_s(), m.sim.time_s());
    assert_eq!(home.engine.phase(), MissionPhase::ReturningHome);
    assert!(home.engine.go_to(2.0, 2.0, None) == Err(GoToError::MissionOver));
    let tracks = home.engine.objects().tracks().to_vec();
    assert!(home.run_until(1800.0, |e| e.outcome().is_some()));
    assert!(home.true_distance_to(1.0, 1.0) < 0.2);
    // The drive home adds nothing to the object map.
    assert_eq!(home.engine.objects().tracks(), tracks.as_slice());
}

#[test]
fn a_configuration_from_before_the_return_home_does_not_return() {
    let mut value = serde_json::to_value(EngineConfig::default()).expect("serialises");
    assert_eq!(value["return_home"], true);
    value
        .as_object_mut()
        .expect("an object")
        .remove("return_home");
    let old: EngineConfig = serde_json::from_value(value).expect("an old log's config");
    assert!(!old.return_home);
}
