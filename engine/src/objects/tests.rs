use drivers::{Detection, Detections, Pose2, RobotSpec};
use nalgebra::Point2;

use super::*;
use crate::testgrid::TestGrid;

/// 6 x 4 m of free floor at 0.1 m, walls around, and a wall segment at x = 3 m for y < 2 m.
fn grid() -> OccupancyGrid {
    let mut rows = Vec::new();
    for r in 0..42 {
        let y = 41 - r;
        let row: String = (0..62)
            .map(|x| {
                if x == 0 || x == 61 || y == 0 || y == 41 || (x == 30 && y < 20) {
                    '#'
                } else {
                    '.'
                }
            })
            .collect();
        rows.push(row);
    }
    let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
    TestGrid::from_ascii(0.1, &rows).to_occupancy()
}

fn camera() -> CameraSpec {
    RobotSpec::default().camera
}

fn detection(label: &str, bearing_rad: f64, range_m: f64) -> Detection {
    Detection {
        label: label.into(),
        bearing_rad,
        range_m,
        bearing_sigma_rad: 0.0175,
        range_sigma_m: 0.03 * range_m,
        confidence: 0.8,
        image: None,
    }
}

fn frame(stamp_s: f64, pose: Pose2, detections: Vec<Detection>) -> Detections {
    Detections {
        stamp_s,
        pose_in_odom: pose,
        pan_rad: 0.0,
        detections,
    }
}

/// The grid, a map with one chair seen 2 m ahead at t = 0, and the pose it was seen from.
fn one_chair_seen() -> (OccupancyGrid, ObjectMap, Pose2) {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    let pose = Pose2::new(1.0, 3.0, 0.0);
    map.integrate(
        &frame(0.0, pose, vec![detection("chair", 0.0, 2.0)]),
        &g,
        &camera(),
    );
    (g, map, pose)
}

#[test]
fn repeated_detections_make_one_track_with_hits() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    let pose = Pose2::new(1.0, 3.0, 0.0);
    for k in 0..10 {
        let jitter = if k % 2 == 0 { 0.01 } else { -0.01 };
        map.integrate(
            &frame(k as f64, pose, vec![detection("chair", jitter, 2.0)]),
            &g,
            &camera(),
        );
    }
    assert_eq!(map.tracks().len(), 1);
    let t = &map.tracks()[0];
    assert_eq!((t.hits, t.misses()), (10, 0));
    assert!((t.mean() - Point2::new(3.0, 3.0)).norm() < 0.02);
    assert_eq!(map.stats().tracks_created, 1);
}

#[test]
fn the_gate_rejects_far_detections_and_labels_never_mix() {
    let (g, mut map, pose) = one_chair_seen();
    // 0.6 m farther along the ray: ten range sigmas away.
    map.integrate(
        &frame(1.0, pose, vec![detection("chair", 0.0, 2.6)]),
        &g,
        &camera(),
    );
    assert_eq!(
        map.tracks().len(),
        2,
        "a far detection starts its own track"
    );
    // Same place, other label: a new track, not an update.
    map.integrate(
        &frame(2.0, pose, vec![detection("plant", 0.0, 2.0)]),
        &g,
        &camera(),
    );
    assert_eq!(map.tracks().len(), 3);
    assert_eq!(map.tracks()[0].hits, 1);
}

#[test]
fn a_track_in_view_that_is_not_detected_gets_a_miss() {
    let (g, mut map, pose) = one_chair_seen();
    let out = map.integrate(&frame(1.0, pose, vec![]), &g, &camera());
    assert_eq!(out.missed, vec![map.tracks()[0].id]);
    // Looking the other way: no miss.
    let away = Pose2::new(1.0, 3.0, std::f64::consts::PI);
    let out = map.integrate(&frame(2.0, away, vec![]), &g, &camera());
    assert!(out.missed.is_empty());
    assert_eq!(map.tracks()[0].misses(), 1);
}

/// The real-time Pioneer e2e test once lost its only chair: images smeared by the head's
/// sweep, in which the OpenCV recogniser finds nothing, counted as misses and disproved it.
/// Now they count, but weigh what the recogniser's measured rate in such images says: next to
/// nothing, while a sharp image that misses a one-off detection disproves it.
#[test]
fn images_smeared_by_a_fast_turn_that_find_nothing_disprove_nothing() {
    let (g, mut map, pose) = one_chair_seen();
    let improvement = crate::decision::improve::ImprovementParams::default();
    let chair = || vec![detection("chair", 0.0, 2.0)];
    let mut t_s = 0.0;
    // Established, and the rate of sharp images measured: thirty more find it.
    for _ in 0..30 {
        t_s += 0.5;
        map.integrate(&frame(t_s, pose, chair()), &g, &camera());
    }
    assert_eq!(map.tracks()[0].hits, 31);
    // Every 0.2 s, the head 0.3 rad further along (1.5 rad/s), the chair always in view and
    // never found.
    for k in 1..=30 {
        t_s += 0.2;
        let mut f = frame(t_s, pose, vec![]);
        f.pan_rad = if k % 2 == 0 { 0.15 } else { -0.15 };
        let out = map.integrate(&f, &g, &camera());
        assert_eq!(out.missed, vec![map.tracks()[0].id], "frame {k}");
    }
    let track = map.tracks()[0].clone();
    assert_eq!(track.misses(), 30);
    let against = map.evidence_against_nats(&track);
    assert!(against < 3.0, "{against} nats from 30 smeared images");
    assert!(!improvement.is_disproved(map.existence_probability(&track)));
    // Sharp images find the chair again (and teach the rate of sharp images); a one-off
    // detection of a plant beside it is found in none of them.
    t_s += 0.5;
    let mut with_plant = chair();
    with_plant.push(detection("plant", 0.3, 2.0));
    map.integrate(&frame(t_s, pose, with_plant), &g, &camera());
    let plant = map
        .tracks()
        .iter()
        .find(|t| t.label == "plant")
        .map(|t| t.id);
    let plant = plant.expect("a plant track");
    for _ in 0..4 {
        t_s += 0.5;
        let out = map.integrate(&frame(t_s, pose, chair()), &g, &camera());
        assert_eq!(out.missed, vec![plant]);
        assert_eq!(out.seen_as_expected, vec![map.tracks()[0].id]);
    }
    let plant = map.get(plant).expect("still tracked").clone();
    let against = map.evidence_against_nats(&plant);
    let p = map.existence_probability(&plant);
    assert!(improvement.is_disproved(p), "{against} nats, p {p}");
    let chair = &map.tracks()[0];
    assert!(!improvement.is_disproved(map.existence_probability(chair)));
    // Counted from the image after the fifth detection on: 26 + 1 + 4 found, 30 not.
    let rates = map.stats().detection_rates;
    assert_eq!(rates.detected.iter().flatten().sum::<u64>(), 31);
    assert_eq!(rates.expected.iter().flatten().sum::<u64>(), 31 + 30);
}

#[test]
fn nan_detections_are_rejected_counted_and_never_touch_a_filter() {
    let (g, mut map, pose) = one_chair_seen();
    let before = map.tracks()[0].clone();
    let mut bad = vec![
        detection("chair", f64::NAN, 2.0),
        detection("chair", 0.0, f64::NAN),
        detection("chair", 0.0, f64::INFINITY),
        detection("chair", 0.0, -1.0),
        detection("", 0.0, 2.0),
    ];
    let mut nan_sigma = detection("chair", 0.0, 2.0);
    nan_sigma.range_sigma_m = f64::NAN;
    bad.push(nan_sigma);
    let mut zero_sigma = detection("chair", 0.0, 2.0);
    zero_sigma.bearing_sigma_rad = 0.0;
    bad.push(zero_sigma);
    let mut bad_confidence = detection("chair", 0.0, 2.0);
    bad_confidence.confidence = f64::NAN;
    bad.push(bad_confidence);
    let n = bad.len() as u64;
    map.integrate(&frame(1.0, pose, bad), &g, &camera());
    assert_eq!(map.stats().rejected_invalid, n);
    assert_eq!(map.tracks().len(), 1);
    let after = &map.tracks()[0];
    assert_eq!(after.filter, before.filter);
    assert_eq!(after.hits, before.hits);
}

#[test]
fn detections_behind_a_mapped_wall_are_dropped() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    // From (1, 1) looking east, the wall at x = 3 m is in the way of a point at 4 m.
    let pose = Pose2::new(1.0, 1.0, 0.0);
    map.integrate(
        &frame(0.0, pose, vec![detection("chair", 0.0, 3.0)]),
        &g,
        &camera(),
    );
    assert!(map.tracks().is_empty());
    assert_eq!(map.stats().rejected_behind_wall, 1);
}

#[test]
fn two_tracks_that_converge_are_merged() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    let pose = Pose2::new(1.0, 3.0, 0.0);
    // Two detections of one object in the same image: the second cannot update the same
    // track, so it starts another; a later precise view shows they agree.
    map.integrate(
        &frame(
            0.0,
            pose,
            vec![
                detection("chair", 0.0, 2.0),
                detection("chair", 0.005, 2.02),
            ],
        ),
        &g,
        &camera(),
    );
    assert_eq!(map.tracks().len(), 1, "agreeing tracks merge at once");
    assert_eq!(map.tracks()[0].hits, 2);
    assert_eq!(map.stats().tracks_merged, 1);
}

#[test]
fn low_confidence_detections_are_ignored_when_asked() {
    let g = grid();
    let params = ObjectParams {
        min_confidence: 0.9,
        ..ObjectParams::default()
    };
    let mut map = ObjectMap::new(params);
    map.integrate(
        &frame(
            0.0,
            Pose2::new(1.0, 3.0, 0.0),
            vec![detection("chair", 0.0, 2.0)],
        ),
        &g,
        &camera(),
    );
    assert!(map.tracks().is_empty());
    assert_eq!(map.stats().rejected_low_confidence, 1);
    assert!(ObjectParams {
        min_confidence: 1.5,
        ..ObjectParams::default()
    }
    .validate()
    .unwrap_err()
    .contains("objects.min_confidence"));
}

#[test]
fn the_map_frames_uncertainty_is_kept_once_and_never_averaged_away() {
    let g = grid();
    let mut map = ObjectMap::new(ObjectParams::default());
    let pose = Pose2::new(1.0, 3.0, 0.0);
    let frame_sigma_m = 0.04;
    let frame_cov = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        frame_sigma_m * frame_sigma_m,
        frame_sigma_m * frame_sigma_m,
        0.0,
    ));
    let pose_cov = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-4, 1e-4, 1e-6));
    for k in 0..50 {
        map.integrate_with_pose_covariance(
            &frame(k as f64, pose, vec![detection("chair", 0.0, 2.0)]),
            &pose_cov,
            &frame_cov,
            &g,
            &camera(),
        );
    }
    let t = &map.tracks()[0];
    assert_eq!(t.hits, 50);
    // Fifty sightings shrink the map-relative part well below the map frame's ...
    assert!(t.map_ellipse().semi_major_m < 0.03, "{:?}", t.map_ellipse());
    // ... but the reported ellipse keeps the frame's 4 cm (95 %: 2.45 sigma) exactly once.
    let e = t.ellipse();
    assert!(e.semi_minor_m >= 0.0979 * 0.999, "{e:?}");
    assert!(e.semi_major_m < 0.0979 * 1.2, "{e:?}");
}

/// The recogniser gives a wrong label now and then: a one-off "plant" where an established
/// chair stands is the chair, and goes; one beside it stays.
#[test]
fn a_one_off_sighting_of_another_label_inside_an_established_object_is_that_object() {
    let (g, mut map, pose) = one_chair_seen();
    for k in 1..=4 {
        let f = frame(0.5 * f64::from(k), pose, vec![detection("chair", 0.0, 2.0)]);
        map.integrate(&f, &g, &camera());
    }
    let chair = map.tracks()[0].id;
    assert_eq!(map.tracks()[0].hits, 5);
    let confused = vec![detection("plant", 0.0, 2.03)];
    let out = map.integrate(&frame(3.0, pose, confused), &g, &camera());
    assert_eq!(out.created.len(), 1);
    assert_eq!(out.merged, vec![(chair, out.created[0])]);
    assert_eq!(map.tracks().len(), 1);
    // 0.5 m to the side: another object.
    let beside = vec![detection("plant", 0.25, 2.0)];
    let out = map.integrate(&frame(3.5, pose, beside), &g, &camera());
    assert!(out.merged.is_empty());
    assert_eq!(map.tracks().len(), 2);
}
