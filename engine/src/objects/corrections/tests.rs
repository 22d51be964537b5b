use drivers::{Detection, Detections, Pose2, RobotSpec};

use super::super::{ObjectMap, ObjectParams};
use super::*;
use crate::decision::improve::ImprovementParams;
use crate::map::grid::OccupancyGrid;
use crate::testgrid::TestGrid;

/// 8 x 8 m of open floor, walls around.
fn grid() -> OccupancyGrid {
    TestGrid::walled_square(0.1, 78).to_occupancy()
}

fn seen(stamp_s: f64, label: &str, bearing_rad: f64) -> Detections {
    Detections {
        stamp_s,
        pose_in_odom: Pose2::new(2.0, 4.0, 0.0),
        pan_rad: 0.0,
        detections: vec![Detection {
            label: label.into(),
            bearing_rad,
            range_m: 2.0,
            bearing_sigma_rad: 0.0175,
            range_sigma_m: 0.06,
            confidence: 0.8,
            image: None,
        }],
    }
}

/// The sightings of one chair 2 m ahead, `n` images of it.
fn sightings(n: usize, t0_s: f64) -> Vec<Detections> {
    (0..n)
        .map(|k| {
            seen(
                t0_s + k as f64,
                "chair",
                if k % 2 == 0 { 0.01 } else { -0.01 },
            )
        })
        .collect()
}

fn integrate_all(map: &mut ObjectMap, g: &OccupancyGrid, frames: &[Detections]) {
    let camera = RobotSpec::default().camera;
    for f in frames {
        map.integrate(f, g, &camera);
    }
}

#[test]
fn a_deleted_object_is_not_recreated_by_the_same_sightings() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    let frames = sightings(6, 0.0);
    integrate_all(&mut map, &g, &frames);
    assert_eq!(map.tracks().len(), 1);
    let id = map.tracks()[0].id;
    assert_eq!(map.delete_by_operator(id), Ok("chair".into()));
    assert!(map.tracks().is_empty());
    assert_eq!(
        map.delete_by_operator(id),
        Err(CorrectionError::UnknownObject(id))
    );

    // The same sightings again: suppressed, counted, no track.
    let again = sightings(6, 10.0);
    integrate_all(&mut map, &g, &again);
    assert!(map.tracks().is_empty(), "{:?}", map.tracks());
    assert_eq!(map.stats().suppressed_detections, 6);

    // Another label at the same place is another object.
    integrate_all(&mut map, &g, &[seen(20.0, "table", 0.0)]);
    assert_eq!(map.tracks().len(), 1);
    assert_eq!(map.tracks()[0].label, "table");
}

#[test]
fn twice_the_evidence_the_operator_saw_lifts_a_deletion() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    integrate_all(&mut map, &g, &sightings(6, 0.0));
    let id = map.tracks()[0].id;
    map.delete_by_operator(id).unwrap();
    // 6 hits seen: 12 more lift it (at least 2 x established_hits = 10).
    assert_eq!(map.suppressions()[0].lift_at_hits, 12);
    integrate_all(&mut map, &g, &sightings(12, 10.0));
    assert!(map.tracks().is_empty());
    assert!(map.suppressions().is_empty(), "lifted");
    integrate_all(&mut map, &g, &sightings(1, 30.0));
    assert_eq!(map.tracks().len(), 1, "a new track, a new id");
    assert_ne!(map.tracks()[0].id, id);
}

#[test]
fn a_confirmed_object_is_never_disproved_nor_looked_for() {
    let g = grid();
    let camera = RobotSpec::default().camera;
    let mut map = ObjectMap::new(ObjectParams::default());
    integrate_all(&mut map, &g, &sightings(1, 0.0));
    let id = map.tracks()[0].id;
    let improvement = ImprovementParams::default();
    assert!(improvement.needs_look(&map.tracks()[0]));
    assert_eq!(map.confirm(id), Ok("chair".into()));
    // Many images looking at it and not seeing it.
    for k in 0..60 {
        let empty = Detections {
            detections: Vec::new(),
            ..seen(1.0 + k as f64, "chair", 0.0)
        };
        map.integrate(&empty, &g, &camera);
    }
    let t = map.get(id).unwrap();
    assert!(t.misses() >= 60);
    assert_eq!(map.existence_probability(t), 1.0);
    assert!(!improvement.is_disproved(map.existence_probability(t)));
    assert!(!improvement.needs_look(t) && !improvement.is_uncertain(t));
    assert_eq!(map.confirm(99), Err(CorrectionError::UnknownObject(99)));
}

#[test]
fn a_relabelled_object_keeps_its_ellipse_and_the_old_label_stays_away() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    integrate_all(&mut map, &g, &sightings(4, 0.0));
    let before = map.tracks()[0].clone();
    assert_eq!(map.relabel(before.id, "  armchair "), Ok("chair".into()));
    let after = map.get(before.id).unwrap();
    assert_eq!(after.label, "armchair");
    assert!(after.confirmed);
    assert_eq!(after.filter, before.filter);
    assert_eq!(after.ellipse(), before.ellipse());
    // The recogniser goes on calling it a chair: no chair track appears there.
    integrate_all(&mut map, &g, &sightings(4, 10.0));
    assert_eq!(map.tracks().len(), 1);
    assert_eq!(map.tracks()[0].label, "armchair");
}

#[test]
fn labels_are_checked() {
    assert!(matches!(check_label(""), Err(CorrectionError::BadLabel(_))));
    assert!(matches!(
        check_label("   "),
        Err(CorrectionError::BadLabel(_))
    ));
    assert!(matches!(
        check_label("a\nb"),
        Err(CorrectionError::BadLabel(_))
    ));
    let long = "x".repeat(MAX_LABEL_CHARS + 1);
    let e = check_label(&long).unwrap_err();
    assert_eq!(e.to_string(), "label: 65 characters, at most 64");
    assert_eq!(check_label(" sofa "), Ok("sofa".into()));
}
