//! The improvement phase's stops and trips on a hand-made room: which objects one stop looks
//! at, which get a trip, and a trip that is settled on the way.

use drivers::{Detection, Detections, Pose2, RobotSpec};
use nalgebra::Point2;

use super::*;
use crate::objects::TrackId;

/// An 8 x 8 m room at 0.05 m, walls around.
fn open_room() -> OccupancyGrid {
    crate::testgrid::TestGrid::walled_square(0.05, 158).to_occupancy()
}

fn engine_in_the_room() -> Engine {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    engine.map.grid = open_room();
    engine
}

/// One image from `from` (facing +x, head ahead) at `t_s`, with `label` detected at `at`.
fn sighting(engine: &mut Engine, t_s: f64, from: Pose2, label: &str, at: Point2<f64>) {
    let d = at - from.position();
    let frame = Detections {
        stamp_s: t_s,
        pose_in_odom: from,
        pan_rad: 0.0,
        detections: vec![Detection {
            label: label.into(),
            bearing_rad: drivers::wrap_angle(d.y.atan2(d.x) - from.theta),
            range_m: d.norm(),
            bearing_sigma_rad: 0.01,
            range_sigma_m: 0.02,
            confidence: 0.8,
            image: None,
        }],
    };
    engine.now.now_s = t_s;
    engine.observe_detections(&frame);
}

/// The engine in the room, exploration over since `t_s`, and where the robot stands.
fn improving_since(t_s: f64) -> (Engine, Pose2) {
    let mut engine = engine_in_the_room();
    engine.record.exploration_end = Some(ExplorationEnd {
        outcome: Outcome::Complete,
        t_s,
    });
    (engine, Pose2::new(1.0, 4.0, 0.0))
}

fn track_at(engine: &Engine, label: &str) -> TrackId {
    let track = engine
        .map
        .objects
        .tracks()
        .iter()
        .find(|t| t.label == label);
    track.map(|t| t.id).expect("tracked")
}

fn start_trip(engine: &mut Engine, track: TrackId, pose: Pose2) -> usize {
    engine.record.visits.push(ImprovementVisit {
        decided_at_s: engine.now.now_s,
        track,
        label: String::new(),
        pose,
        travel_m: 1.0,
        semi_major_before_m: 0.1,
        semi_major_after_m: None,
        outcome: VisitOutcome::Pending,
    });
    engine.record.visits.len() - 1
}

#[test]
fn one_stop_looks_at_the_one_off_sightings_the_head_can_reach_and_no_others() {
    let mut engine = engine_in_the_room();
    let from = Pose2::new(1.0, 4.0, 0.0);
    sighting(&mut engine, 0.0, from, "box", Point2::new(3.0, 4.0));
    // Other one-off sightings: beside the box, off to the left, behind the robot, too far.
    let others = [
        (0.5, from, "plant", (2.5, 5.0)),
        (1.0, Pose2::new(2.0, 4.0, 1.5), "cup", (2.0, 6.0)),
        (1.5, Pose2::new(4.0, 4.0, 3.1), "lamp", (1.0, 4.2)),
        (2.0, Pose2::new(3.0, 1.0, 0.0), "bin", (6.0, 1.0)),
    ];
    for (t_s, seen_from, label, (x, y)) in others {
        sighting(&mut engine, t_s, seen_from, label, Point2::new(x, y));
    }
    // An object seen often is believed already.
    for k in 0..4 {
        sighting(
            &mut engine,
            2.5 + f64::from(k),
            from,
            "chair",
            Point2::new(3.0, 3.0),
        );
    }
    let stop = Pose2::new(2.0, 4.0, 0.0);
    let box_id = track_at(&engine, "box");
    let trip = start_trip(&mut engine, box_id, stop);
    let (state, commands) = engine.start_look(trip, &stop);
    let State::Looking(_) = state else {
        panic!("looking, got {state:?}");
    };
    assert!(
        commands.contains(&ActuatorCommand::Pan { pan_rad: 0.0 }),
        "{commands:?}"
    );
    let looked_at: Vec<&str> = engine.record.visits[trip + 1..]
        .iter()
        .map(|v| v.label.as_str())
        .collect();
    // The head turns right from the box to the plant, then on to the cup at 90 degrees.
    assert_eq!(looked_at, vec!["plant", "cup"]);
    for v in &engine.record.visits[trip + 1..] {
        assert_eq!((v.pose, v.travel_m), (stop, 0.0));
    }
    // A look in passing does not use up the plant's own trips unless it decides it.
    let plant = track_at(&engine, "plant");
    assert_eq!(engine.map.objects.get(plant).map(|t| t.visits), Some(0));
    assert_eq!(engine.record.passing_looks.get(&plant), Some(&1));
}

#[test]
fn an_object_first_seen_once_during_the_phase_gets_no_trip_and_is_dropped_unconfirmed() {
    let (mut engine, from) = improving_since(10.0);
    sighting(&mut engine, 12.0, from, "plant", Point2::new(3.0, 4.0));
    let (state, _) = engine.improve_next(&from);
    assert!(
        matches!(state, State::Finished(Outcome::Complete)),
        "{state:?}"
    );
    assert!(engine.record.visits.is_empty());
    assert!(engine.map.objects.tracks().is_empty());
    assert_eq!(engine.record.improvement_counts.unconfirmed, 1);
}

/// The phase's drives pass objects exploration never saw (`vision` stops early): one seen
/// twice is more likely an object than not and gets its trip.
#[test]
fn an_object_first_seen_twice_during_the_phase_gets_a_trip() {
    let (mut engine, from) = improving_since(10.0);
    sighting(&mut engine, 12.0, from, "plant", Point2::new(3.0, 4.0));
    sighting(&mut engine, 12.5, from, "plant", Point2::new(3.0, 4.0));
    let (state, _) = engine.improve_next(&from);
    assert!(matches!(state, State::Navigating(_)), "{state:?}");
    assert_eq!(engine.record.visits.len(), 1);
    assert_eq!(engine.record.visits[0].label, "plant");
}

#[test]
fn a_trip_whose_object_is_disproved_on_the_way_ends_there() {
    let (mut engine, from) = improving_since(0.0);
    sighting(&mut engine, 0.0, from, "plant", Point2::new(3.0, 4.0));
    let plant = track_at(&engine, "plant");
    let trip = start_trip(&mut engine, plant, Pose2::new(2.0, 4.0, 0.0));
    assert!(engine.settled_on_the_way(trip, &from).is_none());
    // Sharp images that show a chair beside it, again and again, and never the plant: the
    // rate they measure makes each miss count.
    for k in 1..=40 {
        sighting(
            &mut engine,
            0.5 * f64::from(k),
            from,
            "chair",
            Point2::new(3.0, 3.6),
        );
        if engine.map.objects.get(plant).is_none() {
            break;
        }
    }
    let (state, _) = engine.settled_on_the_way(trip, &from).expect("settled");
    assert_eq!(engine.record.visits[trip].outcome, VisitOutcome::Removed);
    assert!(engine.map.objects.get(plant).is_none());
    assert!(!matches!(state, State::Navigating(_)), "{state:?}");
}

/// While exploring (doubt_gaze.rs): the head scans while unseen floor is within the camera's
/// reach, rests on a one-off sighting once the floor around is seen, and goes back to the
/// scan when the sighting has had its time.
#[test]
fn the_head_rests_on_a_sighting_in_doubt_only_where_the_floor_around_is_seen() {
    let mut engine = engine_in_the_room();
    engine.map.view = ViewMap::new(*engine.map.grid.geometry());
    let from = Pose2::new(1.0, 4.0, 0.0);
    let at = Point2::new(3.0, 5.0);
    sighting(&mut engine, 0.0, from, "box", at);
    let toward_rad = (at.y - from.y).atan2(at.x - from.x);
    let pans = |commands: Option<ActuatorCommand>| match commands {
        Some(ActuatorCommand::Pan { pan_rad }) => Some(pan_rad),
        _ => None,
    };
    engine.now.now_s = 1.0;
    let scanning = pans(engine.head_while_exploring(&from));
    assert!(
        scanning.is_none_or(|p| (p - toward_rad).abs() > 0.1),
        "{scanning:?}"
    );

    let everywhere = crate::map::visibility::Fan {
        origin: Point2::new(4.0, 4.0),
        start_rad: -std::f64::consts::PI,
        end_rad: std::f64::consts::PI,
        range_min_m: 0.0,
        range_max_m: 12.0,
    };
    let grid = engine.map.grid.clone();
    engine.map.view.observe(&grid, &everywhere);
    engine.now.now_s = 2.0;
    let resting = pans(engine.head_while_exploring(&from)).expect("a pan to the sighting");
    assert!(
        (resting - toward_rad).abs() < 1e-6,
        "{resting} vs {toward_rad}"
    );

    engine.now.now_s = 4.0;
    let back = pans(engine.head_while_exploring(&from)).expect("back to the scan");
    assert_eq!(back, engine.now.scan_target_rad);
}
