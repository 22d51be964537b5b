//! The operator's corrections through the engine: what the improvement phase does with a
//! confirmed object, a deletion's events and suppression, room corrections in `rooms()`.

use drivers::{Detection, Detections, Pose2, RobotSpec};
use nalgebra::Point2;

use super::*;
use crate::objects::TrackId;

/// An 8 x 8 m room at 0.05 m, walls around; exploration over at t = 10 s.
fn improving() -> (Engine, Pose2) {
    let mut engine = Engine::new(EngineConfig::default(), RobotSpec::default()).expect("engine");
    engine.map.grid = crate::testgrid::TestGrid::walled_square(0.05, 158).to_occupancy();
    engine.record.exploration_end = Some(ExplorationEnd {
        outcome: Outcome::Complete,
        t_s: 10.0,
    });
    (engine, Pose2::new(1.0, 4.0, 0.0))
}

/// One image from `from` at `t_s` with `seen` detected (label, point).
fn image(engine: &mut Engine, t_s: f64, from: Pose2, seen: &[(&str, Point2<f64>)]) {
    let detections = seen
        .iter()
        .map(|(label, at)| {
            let d = at - from.position();
            Detection {
                label: (*label).into(),
                bearing_rad: drivers::wrap_angle(d.y.atan2(d.x) - from.theta),
                range_m: d.norm(),
                bearing_sigma_rad: 0.01,
                range_sigma_m: 0.02,
                confidence: 0.8,
                image: None,
            }
        })
        .collect();
    engine.now.now_s = t_s;
    engine.observe_detections(&Detections {
        stamp_s: t_s,
        pose_in_odom: from,
        pan_rad: 0.0,
        detections,
    });
}

fn id_of(engine: &Engine, label: &str) -> TrackId {
    let t = engine.objects().tracks().iter().find(|t| t.label == label);
    t.map(|t| t.id).expect("tracked")
}

#[test]
fn a_confirmed_object_is_neither_disproved_nor_visited_nor_dropped_by_the_improvement_phase() {
    let (mut engine, from) = improving();
    let (boxed, plant) = (Point2::new(3.0, 4.0), Point2::new(3.0, 3.6));
    image(&mut engine, 1.0, from, &[("box", boxed), ("plant", plant)]);
    // Forty images looking straight at both and seeing neither: both disproved by the images.
    for k in 0..40 {
        image(&mut engine, 2.0 + 0.2 * f64::from(k), from, &[]);
    }
    let (b, p) = (id_of(&engine, "box"), id_of(&engine, "plant"));
    let params = engine.config().improvement;
    for id in [b, p] {
        let t = engine.objects().get(id).unwrap();
        assert!(params.is_disproved(engine.objects().existence_probability(t)));
    }
    let record = engine.confirm_object(b).unwrap();
    assert_eq!(
        record.correction,
        Correction::ObjectConfirmed {
            id: b,
            label: "box".into()
        }
    );
    let (state, _) = engine.improve_next(&from);
    assert!(
        matches!(state, State::Finished(Outcome::Complete)),
        "{state:?}"
    );
    assert!(engine.objects().get(p).is_none(), "the plant is disproved");
    let kept = engine.objects().get(b).expect("the operator's box stays");
    assert!(
        kept.confirmed && kept.hits == 1,
        "one sighting, below min_hits, kept"
    );
    assert!(
        engine.improvement_visits().is_empty(),
        "no trip to a confirmed object"
    );
    let events: Vec<EngineEvent> = engine.drain_events().collect();
    assert!(events
        .iter()
        .any(|e| matches!(e, EngineEvent::MapCorrected(r)
        if matches!(r.correction, Correction::ObjectConfirmed { id, .. } if id == b))));
    assert!(events.iter().any(|e| matches!(e, EngineEvent::TrackRemoved { id, reason: TrackRemoval::Disproved, .. } if *id == p)));
}

#[test]
fn a_deletion_is_an_operator_removal_and_the_same_sightings_do_not_bring_it_back() {
    let (mut engine, from) = improving();
    let chair = Point2::new(3.0, 4.0);
    for k in 0..6 {
        image(&mut engine, f64::from(k), from, &[("chair", chair)]);
    }
    let id = id_of(&engine, "chair");
    let _ = engine.drain_events().count();
    engine.delete_object(id).unwrap();
    let events: Vec<EngineEvent> = engine.drain_events().collect();
    assert_eq!(
        events[0],
        EngineEvent::TrackRemoved {
            t_s: 5.0,
            id,
            reason: TrackRemoval::Operator
        }
    );
    assert!(matches!(&events[1], EngineEvent::MapCorrected(r)
        if r.correction == Correction::ObjectDeleted { id, label: "chair".into() }));
    for k in 0..6 {
        image(&mut engine, 6.0 + f64::from(k), from, &[("chair", chair)]);
    }
    assert!(engine.objects().tracks().is_empty());
    assert_eq!(engine.objects().stats().suppressed_detections, 6);
    assert!(matches!(
        engine.delete_object(id),
        Err(MapCorrectionError::Object(_))
    ));
    assert_eq!(engine.corrections().len(), 1);
}

#[test]
fn room_corrections_hold_in_every_segmentation_of_the_engine() {
    let (mut engine, _) = improving();
    let rooms = engine.rooms().unwrap();
    assert_eq!(rooms.rooms.len(), 1);
    engine
        .split_room(&rooms, 1, [4.0, -0.5], [4.0, 8.5])
        .unwrap();
    let split = engine.rooms().unwrap();
    assert_eq!(split.rooms.len(), 2);
    let west = split.room_at_point(2.0, 4.0).unwrap().id;
    engine.rename_room(&split, west, "west wing").unwrap();
    for _ in 0..2 {
        let again = engine.rooms().unwrap();
        assert_eq!(again.rooms.len(), 2);
        let named: Vec<Option<&str>> = again.rooms.iter().map(|r| r.name.as_deref()).collect();
        assert!(
            named.contains(&Some("west wing")) && named.contains(&None),
            "{named:?}"
        );
    }
    let kinds: Vec<&Correction> = engine.corrections().iter().map(|r| &r.correction).collect();
    assert!(matches!(kinds[0], Correction::RoomSplit { room: 1, .. }));
    assert!(matches!(kinds[1], Correction::RoomRenamed { name, .. } if name == "west wing"));
}
