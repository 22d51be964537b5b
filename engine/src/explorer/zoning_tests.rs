//! The operator's zones on a small simulated building: a keep-out is never entered, a robot
//! inside one leaves it by the shortest way, and a boundary keeps the goals inside it.

use std::path::Path;

use drivers::{Pose2, RobotDriver, SimConfig, Simulator, World};

use super::*;
use crate::config::Strategy;
use crate::map::zones::{Zone, ZoneKind};

/// Four rooms off a corridor along a 12 x 6 m building, 1 m doors; the robot starts in the
/// corridor (explorer/tests.rs).
const ROOMS_OFF_A_CORRIDOR: &str = r#"{"walls": [[[0,0],[12,0],[12,6],[0,6],[0,0]],
    [[0,2],[1,2]], [[2,2],[4,2]], [[5,2],[7,2]], [[8,2],[10,2]], [[11,2],[12,2]],
    [[3,2],[3,6]], [[6,2],[6,6]], [[9,2],[9,6]]],
    "start": {"x": 1, "y": 1, "theta": 0}}"#;

fn rect(id: u32, kind: ZoneKind, x0: f64, y0: f64, x1: f64, y1: f64) -> Zone {
    Zone {
        id,
        kind,
        vertices_in_map: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
    }
}

struct Run {
    engine: Engine,
    sim: Simulator,
}

impl Run {
    fn new(tour: bool) -> Self {
        let world = World::from_json_str(ROOMS_OFF_A_CORRIDOR, Path::new("."), "t.json", None)
            .expect("world");
        let sim = Simulator::new(world, SimConfig::default()).expect("simulator");
        let config = EngineConfig {
            weights: Strategy::Combined.weights(),
            planner: if tour { Planner::Tour } else { Planner::Paper },
            ..EngineConfig::default()
        };
        let engine = Engine::new(config, sim.spec().clone()).expect("engine");
        Self { engine, sim }
    }

    /// Steps until the engine finishes, `max_s` passes or `stop` says so; `each` sees the
    /// true pose after every step.
    fn until(&mut self, max_s: f64, mut each: impl FnMut(&Engine, Pose2) -> bool) {
        let mut frames = Vec::new();
        while self.engine.outcome().is_none() && self.sim.time_s() < max_s {
            frames.clear();
            self.sim.poll(&mut frames).expect("poll");
            for f in &frames {
                for c in self.engine.handle(f) {
                    self.sim.send(&c).expect("send");
                }
            }
            self.sim.step();
            if each(&self.engine, self.sim.true_pose()) {
                return;
            }
        }
    }
}

#[test]
fn set_zones_refuses_bad_sets_and_reports_a_change() {
    let mut run = Run::new(true);
    let bad = Zone {
        id: 1,
        kind: ZoneKind::KeepOut,
        vertices_in_map: vec![[0.0, 0.0], [1.0, 1.0]],
    };
    assert!(run.engine.set_zones(vec![bad]).is_err());
    assert!(run.engine.zones().is_empty());
    let zone = rect(1, ZoneKind::KeepOut, 3.0, 2.0, 6.0, 6.0);
    run.engine.set_zones(vec![zone.clone()]).expect("valid");
    assert_eq!(run.engine.zones(), std::slice::from_ref(&zone));
    let changed: Vec<_> = run
        .engine
        .drain_events()
        .filter(|e| {
            matches!(
                e,
                EngineEvent::ZonesChanged {
                    keep_out: 1,
                    boundary: false,
                    ..
                }
            )
        })
        .collect();
    assert_eq!(changed.len(), 1);
}

/// The room between x = 3 and 6 is a keep-out: both planners explore the rest, and the true
/// footprint never touches the room (the centre stays farther than the radius from it).
#[test]
fn a_keep_out_room_is_never_entered_by_either_planner() {
    for tour in [true, false] {
        let mut run = Run::new(tour);
        let zone = rect(1, ZoneKind::KeepOut, 3.2, 2.2, 5.8, 5.8);
        run.engine.set_zones(vec![zone.clone()]).expect("valid");
        let r = run.sim.spec().radius_m;
        let mut closest = f64::INFINITY;
        let mut entered = None;
        run.until(400.0, |_, p| {
            let at = p.position();
            let d = if zone.contains(at) {
                0.0
            } else {
                zone.distance_to_edge_m(at)
            };
            closest = closest.min(d);
            if d < r {
                entered = Some(p);
            }
            false
        });
        assert_eq!(entered, None, "tour {tour}: closest {closest}");
        // Explored the other rooms: the one beyond the keep-out too.
        let far_room = run
            .engine
            .trajectory()
            .iter()
            .any(|t| t.x > 6.5 && t.y > 2.5);
        assert!(
            far_room,
            "tour {tour}: never reached the rooms past the keep-out"
        );
    }
}

/// A keep-out drawn under the robot across the corridor: it leaves by the nearest edge (0.3 m
/// behind it along the corridor, the other 3 m ahead) and never comes back.
#[test]
fn a_robot_inside_a_keep_out_leaves_it_by_the_shortest_way() {
    let mut run = Run::new(true);
    // Explore for a while first, then draw the zone where the robot stands.
    run.until(30.0, |_, _| false);
    let p = run.sim.true_pose();
    let zone = rect(1, ZoneKind::KeepOut, p.x - 0.3, -0.5, p.x + 3.0, 2.5);
    run.engine.set_zones(vec![zone.clone()]).expect("valid");
    let r = run.sim.spec().radius_m;
    let start = p.position();
    let mut out_at = None;
    let mut reentered = false;
    let mut driven = 0.0;
    let mut last = start;
    run.until(120.0, |_, q| {
        let at = q.position();
        driven += (at - last).norm();
        last = at;
        let outside = !zone.contains(at) && zone.distance_to_edge_m(at) >= r;
        match out_at {
            None if outside => out_at = Some((at, driven)),
            Some(_) if !outside => reentered = true,
            _ => {}
        }
        false
    });
    let (exit, driven_out) = out_at.expect("the robot left the zone");
    assert!(!reentered, "came back into the zone");
    assert!(
        exit.x < start.x,
        "left by the far side: {exit:?} from {start:?}"
    );
    // The shortest way out is 0.3 m + r along the corridor; allow for the planner's margin.
    assert!(driven_out < 1.5, "drove {driven_out} m to leave");
}

/// A boundary around the corridor's left half and the first room: no goal is chosen outside
/// it, the rooms to the right stay unseen by the camera, and the mission ends.
#[test]
fn a_boundary_keeps_goals_and_coverage_inside() {
    for tour in [true, false] {
        let mut run = Run::new(tour);
        let boundary = rect(1, ZoneKind::Boundary, 0.0, 0.0, 4.5, 6.0);
        run.engine.set_zones(vec![boundary]).expect("valid");
        run.until(400.0, |_, _| false);
        let outcome = run.engine.outcome();
        assert!(outcome.is_some(), "tour {tour}: did not end");
        let view = run.engine.view_map();
        let g = *view.layer().geometry();
        let seen_beyond = view
            .layer()
            .as_slice()
            .iter()
            .enumerate()
            .filter(|&(i, &s)| s && g.center_of(g.cell_at(i)).x > 7.0)
            .count();
        let seen_total = view.layer().as_slice().iter().filter(|&&s| s).count();
        assert!(
            (seen_beyond as f64) < 0.05 * seen_total as f64,
            "tour {tour}: {seen_beyond} of {seen_total} seen cells beyond x = 7 m"
        );
        for goal in run.engine.goals() {
            assert!(
                goal.candidate.pose.x < 7.0,
                "tour {tour}: goal {:?}",
                goal.candidate.pose
            );
        }
    }
}

/// The safety check's distance ahead to a keep-out: where the centre would come within the
/// robot's radius of it; none looking away or from inside (the way out).
#[test]
fn the_safety_check_sees_a_keep_out_ahead() {
    let mut run = Run::new(true);
    let r = run.sim.spec().radius_m;
    run.engine
        .set_zones(vec![rect(1, ZoneKind::KeepOut, 5.0, 0.0, 6.0, 2.0)])
        .expect("valid");
    let facing = Pose2::new(4.5, 1.0, 0.0);
    let clear = run.engine.clear_ahead_of_keep_outs_m(&facing, 0.5);
    assert!((clear - (0.5 - r)).abs() <= 0.021, "{clear}");
    let away = Pose2::new(4.5, 1.0, std::f64::consts::PI);
    assert!(run
        .engine
        .clear_ahead_of_keep_outs_m(&away, 0.5)
        .is_infinite());
    let inside = Pose2::new(5.5, 1.0, 0.0);
    assert!(run
        .engine
        .clear_ahead_of_keep_outs_m(&inside, 0.5)
        .is_infinite());
}
