//! The object detector's error model: what is seen, how often, how precisely, how often wrongly.

use std::path::Path;

use super::{drain, drive, room, run_for, scans, Wanderer};
use crate::{
    ActuatorCommand, Detection, Detections, DetectorModel, Pose2, RobotDriver, SensorFrame,
    SimConfig, Simulator, World,
};

fn detection_frames(frames: &[SensorFrame]) -> Vec<&Detections> {
    frames
        .iter()
        .filter_map(|f| match f {
            SensorFrame::Detections(d) => Some(d),
            _ => None,
        })
        .collect()
}

/// A detection frame every step (20 Hz), for statistics in little simulated time.
fn fast(mut config: SimConfig) -> SimConfig {
    config.detection_period_s = config.dt_s;
    config
}

/// Only true, correctly labelled detections, and exact odometry (the tests read the frames'
/// odometry pose as where the robot is).
fn exact() -> SimConfig {
    let mut c = fast(SimConfig::default());
    c.odometry = crate::OdometryNoise::EXACT;
    c.detector.p_false_per_image = 0.0;
    c.detector.p_confusion = 0.0;
    c
}

/// A world of a [0, 10] x [0, 6] room plus extra wall polylines and objects (JSON items).
fn world_with(extra_walls: &str, objects: &str, start: Pose2) -> World {
    let text = format!(
        r#"{{"name": "room", "walls": [[[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]{extra_walls}],
            "objects": [{objects}], "start": {{"x": {}, "y": {}, "theta": {}}}}}"#,
        start.x, start.y, start.theta
    );
    World::from_json_str(&text, Path::new("."), "room.json", None).unwrap()
}

/// The detection frames queued so far and those of `steps` more steps.
fn collect(sim: &mut Simulator, steps: usize) -> Vec<Detections> {
    let mut frames = drain(sim);
    for _ in 0..steps {
        sim.step();
        sim.poll(&mut frames).unwrap();
    }
    detection_frames(&frames).into_iter().cloned().collect()
}

fn with_label<'a>(frame: &'a Detections, label: &str) -> Vec<&'a Detection> {
    frame
        .detections
        .iter()
        .filter(|d| d.label == label)
        .collect()
}

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    (mean, var.sqrt())
}

/// Binomial tolerance: `k` standard deviations of a rate `p` estimated from `n` trials.
fn tolerance(p: f64, n: usize, k: f64) -> f64 {
    k * (p * (1.0 - p) / n as f64).sqrt()
}

#[test]
fn the_defaults_give_the_documented_figures() {
    let m = DetectorModel::default();
    let cam = SimConfig::default().robot.camera;
    // f = 320 / tan(25 deg) = 686 px.
    assert!((m.focal_length_px(cam.hfov_rad) - 686.2).abs() < 0.1);
    // Still, 2 m: 0.9 x (1 - 0.3 x 0.6^2) = 0.803.
    let p2 = m.detect_probability(&cam, 2.0, 0.0);
    assert!((p2 - 0.8028).abs() < 1e-3, "{p2}");
    assert!((m.detect_probability(&cam, 3.0, 0.0) - 0.63).abs() < 1e-9);
    // A 0.2 m radius object: ~1 % at 1 m, ~3 % at 3 m.
    let rel1 = m.range_sigma_m(&cam, 1.0, 0.2, 0.0) / 1.0;
    let rel3 = m.range_sigma_m(&cam, 3.0, 0.2, 0.0) / 3.0;
    assert!((0.008..0.014).contains(&rel1), "{rel1}");
    assert!((0.025..0.04).contains(&rel3), "{rel3}");
    // Turning at the base's 1 rad/s limit or sweeping the head at 60 deg/s: half blurred.
    assert!((m.blur(1.0, 0.0) - 0.5).abs() < 1e-12);
    assert!((m.blur(cam.pan_rate_rad_s, 0.0) - 0.52).abs() < 0.01);
    assert_eq!(m.blur(3.0, 0.4), 1.0);
    assert!((m.bearing_sigma_for(0.0) - 1.0_f64.to_radians()).abs() < 1e-12);
    assert!((m.false_probability(1.0) - 0.03).abs() < 1e-12);
}

#[test]
fn an_object_in_view_at_2_m_is_seen_at_the_model_rate() {
    let obj = r#"{"label": "chair", "x": 4.0, "y": 3.0, "radius": 0.2}"#;
    let mut s = Simulator::new(world_with("", obj, Pose2::new(2.0, 3.0, 0.0)), exact()).unwrap();
    let frames = collect(&mut s, 599);
    assert_eq!(frames.len(), 600);
    let seen = frames.iter().filter(|f| !f.detections.is_empty()).count();
    let rate = seen as f64 / frames.len() as f64;
    let p = s
        .config()
        .detector
        .detect_probability(&s.spec().camera, 2.0, 0.0);
    assert!(
        (rate - p).abs() < tolerance(p, frames.len(), 4.0),
        "rate {rate} vs p {p}"
    );
    assert!(rate < 0.95, "detection is never certain: {rate}");
    for d in frames.iter().flat_map(|f| &f.detections) {
        assert_eq!(d.label, "chair");
        assert!(d.is_valid(), "{d:?}");
        assert!(d.image.is_none());
        assert!((0.6..=0.95).contains(&d.confidence), "{}", d.confidence);
    }
}

#[test]
fn objects_behind_a_wall_or_another_object_are_never_seen() {
    // A short wall at x = 3 hides `hidden` at (4.5, 3); `visible` passes below the wall's end.
    let objects = r#"{"label": "hidden", "x": 4.5, "y": 3.0, "radius": 0.2},
        {"label": "visible", "x": 4.0, "y": 2.3, "radius": 0.2}"#;
    let world = world_with(", [[3, 2.8], [3, 3.4]]", objects, Pose2::new(2.0, 3.0, 0.0));
    let mut s = Simulator::new(world, exact()).unwrap();
    let frames = collect(&mut s, 399);
    let count = |label: &str| {
        frames
            .iter()
            .filter(|f| !with_label(f, label).is_empty())
            .count()
    };
    assert_eq!(count("hidden"), 0);
    assert!(count("visible") > 250, "{}", count("visible"));

    // `crate` stands right in front of `hidden`.
    let objects = r#"{"label": "hidden", "x": 4.5, "y": 3.0, "radius": 0.2},
        {"label": "crate", "x": 3.1, "y": 3.0, "radius": 0.3}"#;
    let world = world_with("", objects, Pose2::new(2.0, 3.0, 0.0));
    let mut s = Simulator::new(world, exact()).unwrap();
    let frames = collect(&mut s, 399);
    let count = |label: &str| {
        frames
            .iter()
            .filter(|f| !with_label(f, label).is_empty())
            .count()
    };
    assert_eq!(count("hidden"), 0);
    assert!(count("crate") > 250, "{}", count("crate"));
}

#[test]
fn nothing_outside_the_field_of_view_or_the_perception_band_is_seen() {
    // From (5, 3) facing +x: `side` at 90 degrees left (2 m), `far` in view but 3.98 m away,
    // `near` straight ahead but 0.45 m away (closer than perception_min_m = 0.5 m).
    let objects = r#"{"label": "side", "x": 5.0, "y": 5.0, "radius": 0.2},
        {"label": "far", "x": 8.8, "y": 4.2, "radius": 0.2},
        {"label": "near", "x": 5.45, "y": 3.0, "radius": 0.1}"#;
    let world = world_with("", objects, Pose2::new(5.0, 3.0, 0.0));
    let mut s = Simulator::new(world, exact()).unwrap();
    let frames = collect(&mut s, 399);
    assert_eq!(frames.len(), 400);
    assert!(frames.iter().all(|f| f.detections.is_empty()));
    // Pan the head to +90 degrees: `side` comes into view.
    s.send(&ActuatorCommand::Pan {
        pan_rad: std::f64::consts::FRAC_PI_2,
    })
    .unwrap();
    run_for(&mut s, 2.0);
    drain(&mut s);
    let frames = collect(&mut s, 200);
    assert!(frames
        .iter()
        .all(|f| f.pan_rad == std::f64::consts::FRAC_PI_2));
    let side = frames
        .iter()
        .filter(|f| !with_label(f, "side").is_empty())
        .count();
    assert!(side > 100, "{side}");
    assert!(frames
        .iter()
        .flat_map(|f| &f.detections)
        .all(|d| d.label == "side" && d.bearing_rad.abs() < 0.1));
}

/// Range and bearing errors of two objects, at 1 m straight ahead and 3 m at 20 degrees left.
fn errors_at_1_and_3_m() -> [(Vec<f64>, Vec<f64>, f64, f64); 2] {
    let b = 20.0_f64.to_radians();
    let objects = format!(
        r#"{{"label": "a", "x": 3.0, "y": 3.0, "radius": 0.2}},
           {{"label": "b", "x": {}, "y": {}, "radius": 0.2}}"#,
        2.0 + 3.0 * b.cos(),
        3.0 + 3.0 * b.sin()
    );
    let mut config = exact();
    // Keep 3 m inside the perception band.
    config.robot.camera.perception_max_m = 3.5;
    let mut s =
        Simulator::new(world_with("", &objects, Pose2::new(2.0, 3.0, 0.0)), config).unwrap();
    let frames = collect(&mut s, 1499);
    [("a", 1.0, 0.0), ("b", 3.0, b)].map(|(label, range, bearing)| {
        let found: Vec<&Detection> = frames.iter().flat_map(|f| with_label(f, label)).collect();
        let range_errors = found.iter().map(|d| d.range_m - range).collect();
        let bearing_errors = found.iter().map(|d| d.bearing_rad - bearing).collect();
        let range_sigma = found.first().map_or(f64::NAN, |d| d.range_sigma_m);
        assert!(found.iter().all(|d| d.range_sigma_m == range_sigma));
        let bearing_sigma = found.first().map_or(f64::NAN, |d| d.bearing_sigma_rad);
        (range_errors, bearing_errors, range_sigma, bearing_sigma)
    })
}

#[test]
fn range_error_matches_the_reported_sigma_and_grows_with_distance() {
    let [(near, _, sigma_1, _), (far, _, sigma_3, _)] = errors_at_1_and_3_m();
    assert!(
        near.len() > 1000 && far.len() > 800,
        "{} {}",
        near.len(),
        far.len()
    );
    for (errors, sigma) in [(&near, sigma_1), (&far, sigma_3)] {
        let (mean, std) = mean_std(errors);
        eprintln!(
            "{} samples: range error mean {mean:.4} m, std {std:.4} m, reported {sigma:.4} m",
            errors.len()
        );
        assert!(
            mean.abs() < 4.0 * sigma / (errors.len() as f64).sqrt(),
            "bias {mean}"
        );
        assert!(
            (std / sigma - 1.0).abs() < 0.1,
            "std {std} vs reported {sigma}"
        );
    }
    // sigma / d = sigma_px / (f 2 r / d): ~1.1 % at 1 m, ~3.3 % at 3 m, so sigma grows as d^2.
    assert!((0.008..0.014).contains(&sigma_1), "{sigma_1}");
    assert!((0.025..0.04).contains(&(sigma_3 / 3.0)), "{sigma_3}");
    assert!((sigma_3 / sigma_1 - 9.0).abs() < 1e-6);
}

#[test]
fn bearing_error_is_about_a_degree() {
    for (_, errors, _, sigma) in errors_at_1_and_3_m() {
        assert!((sigma - 1.0_f64.to_radians()).abs() < 1e-12);
        let (mean, std) = mean_std(&errors);
        assert!(
            mean.abs() < 4.0 * sigma / (errors.len() as f64).sqrt(),
            "bias {mean}"
        );
        assert!((std / sigma - 1.0).abs() < 0.1, "std {std} vs {sigma}");
    }
}

/// Detection rate, mean reported sigmas and the model's p over frames where `chair` (at 2 m
/// from the start) was in the field of view, while the robot spins at `turn_rad_s`.
fn in_view_stats(turn_rad_s: f64) -> (f64, f64, f64, f64, usize) {
    let obj = r#"{"label": "chair", "x": 4.0, "y": 3.0, "radius": 0.2}"#;
    let mut s = Simulator::new(world_with("", obj, Pose2::new(2.0, 3.0, 0.0)), exact()).unwrap();
    drive(&mut s, 0.0, turn_rad_s);
    // Past the acceleration ramp.
    run_for(&mut s, 1.0);
    drain(&mut s);
    let frames = collect(&mut s, 4000);
    let half_fov = s.spec().camera.hfov_rad / 2.0;
    let in_view: Vec<&Detections> = frames
        .iter()
        .filter(|f| {
            let axis = f.pose_in_odom.theta + f.pan_rad;
            crate::wrap_angle(0.0 - axis).abs() < half_fov
        })
        .collect();
    let seen: Vec<&Detection> = in_view.iter().flat_map(|f| &f.detections).collect();
    let rate = seen.len() as f64 / in_view.len() as f64;
    let range_sigma = seen.iter().map(|d| d.range_sigma_m).sum::<f64>() / seen.len() as f64;
    let bearing_sigma = seen.iter().map(|d| d.bearing_sigma_rad).sum::<f64>() / seen.len() as f64;
    let m = &s.config().detector;
    let p = m.detect_probability(&s.spec().camera, 2.0, m.blur(turn_rad_s, 0.0));
    (rate, range_sigma, bearing_sigma, p, in_view.len())
}

#[test]
fn turning_blurs_fewer_detections_and_larger_sigmas() {
    let (still_rate, still_range, still_bearing, still_p, n_still) = in_view_stats(0.0);
    let (turn_rate, turn_range, turn_bearing, turn_p, n_turn) = in_view_stats(1.0);
    assert_eq!(n_still, 4000);
    assert!(n_turn > 400, "{n_turn} frames in view");
    assert!((still_rate - still_p).abs() < tolerance(still_p, n_still, 4.0));
    assert!(
        (turn_rate - turn_p).abs() < tolerance(turn_p, n_turn, 4.0),
        "turning: rate {turn_rate} vs p {turn_p}"
    );
    eprintln!(
        "still: rate {still_rate:.3} (p {still_p:.3}, {n_still} frames); turning 1 rad/s: rate {turn_rate:.3} (p {turn_p:.3}, {n_turn} frames in view)"
    );
    assert!(turn_rate < still_rate - 0.15, "{turn_rate} vs {still_rate}");
    // Blur 0.5 at 1 rad/s: sigmas x 1.5.
    assert!((turn_range / still_range - 1.5).abs() < 1e-9);
    assert!((turn_bearing / still_bearing - 1.5).abs() < 1e-9);
}

#[test]
fn false_detections_appear_at_the_configured_rate() {
    // Objects behind the robot: anything reported is false.
    let objects = r#"{"label": "chair", "x": 1.0, "y": 2.0, "radius": 0.2},
        {"label": "table", "x": 1.0, "y": 4.0, "radius": 0.3}"#;
    let world = world_with("", objects, Pose2::new(3.0, 3.0, 0.0));
    let mut s = Simulator::new(world, fast(SimConfig::default())).unwrap();
    let frames = collect(&mut s, 7999);
    assert_eq!(frames.len(), 8000);
    let found: Vec<&Detection> = frames.iter().flat_map(|f| &f.detections).collect();
    assert!(frames.iter().all(|f| f.detections.len() <= 1));
    let p = s.config().detector.p_false_per_image;
    let rate = found.len() as f64 / frames.len() as f64;
    assert!(
        (rate - p).abs() < tolerance(p, frames.len(), 4.0),
        "rate {rate}"
    );
    let cam = &s.spec().camera;
    for d in &found {
        assert!(d.label == "chair" || d.label == "table", "{}", d.label);
        assert!(d.is_valid());
        assert!((0.3..=0.7).contains(&d.confidence));
        // Sigmas as for a real object of the mean radius (0.25 m) at the reported place.
        assert!(d.bearing_sigma_rad == 1.0_f64.to_radians());
        assert!(d.range_sigma_m > 0.0 && d.range_sigma_m < 0.15);
        assert!(d.range_m > cam.perception_min_m * 0.8 && d.range_m < cam.perception_max_m * 1.2);
        assert!(d.bearing_rad.abs() < cam.hfov_rad / 2.0 + 0.1);
    }
    for label in ["chair", "table"] {
        assert!(found.iter().any(|d| d.label == label), "never {label}");
    }
}

#[test]
fn labels_are_confused_at_the_configured_rate() {
    let objects = r#"{"label": "chair", "x": 4.0, "y": 3.0, "radius": 0.2},
        {"label": "table", "x": 1.0, "y": 4.0, "radius": 0.3},
        {"label": "table", "x": 1.0, "y": 1.5, "radius": 0.3}"#;
    let world = world_with("", objects, Pose2::new(2.5, 3.0, 0.0));
    let mut config = fast(SimConfig::default());
    config.detector.p_false_per_image = 0.0;
    let mut s = Simulator::new(world, config).unwrap();
    let found: Vec<Detection> = collect(&mut s, 3999)
        .into_iter()
        .flat_map(|f| f.detections)
        .collect();
    let wrong = found.iter().filter(|d| d.label == "table").count();
    assert_eq!(
        found.iter().filter(|d| d.label == "chair").count() + wrong,
        found.len()
    );
    let p = s.config().detector.p_confusion;
    let rate = wrong as f64 / found.len() as f64;
    assert!(
        (rate - p).abs() < tolerance(p, found.len(), 4.0),
        "rate {rate}"
    );
}

fn run_pacom(config: SimConfig) -> Vec<SensorFrame> {
    // The walls of no thickness this test was written for: the bump-and-turn path, and so the
    // count of detections checked below, depends on where the walls' faces are.
    let mut world = World::builtin("pacom").unwrap().unwrap();
    world.wall_thickness_m = 0.0;
    let mut s = Simulator::new(world, config).unwrap();
    let mut frames = drain(&mut s);
    let mut wander = Wanderer::default();
    for i in 0..2000 {
        wander.act(&mut s);
        if i % 100 == 0 {
            let pan_rad = if i % 200 == 0 { 1.2 } else { -1.2 };
            s.send(&ActuatorCommand::Pan { pan_rad }).unwrap();
        }
        s.step();
        s.poll(&mut frames).unwrap();
    }
    frames
}

#[test]
fn same_seed_same_frames_and_the_laser_noise_is_untouched() {
    let config = |seed: u64, enabled: bool| {
        let mut c = fast(SimConfig {
            seed,
            ..SimConfig::default()
        });
        c.detector.enabled = enabled;
        c
    };
    let a = run_pacom(config(3, true));
    assert_eq!(a, run_pacom(config(3, true)));
    let dets = detection_frames(&a);
    assert_eq!(dets.len(), 2001);
    let found = dets.iter().map(|f| f.detections.len()).sum::<usize>();
    assert!(found > 100, "only {found} detections wandering pacom");
    assert!(dets
        .iter()
        .flat_map(|f| &f.detections)
        .all(Detection::is_valid));

    let b = run_pacom(config(4, true));
    assert_ne!(dets, detection_frames(&b));
    // The detector has its own stream: without it, the scans are bit-identical.
    let off = run_pacom(config(3, false));
    assert!(detection_frames(&off).is_empty());
    assert_eq!(scans(&a), scans(&off));
    assert_eq!(a.len(), off.len() + dets.len());
}

#[test]
fn a_frame_every_period_including_empty_ones() {
    let mut s = Simulator::new(
        room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0)),
        SimConfig::default(),
    )
    .unwrap();
    s.send(&ActuatorCommand::Pan { pan_rad: 0.5 }).unwrap();
    drive(&mut s, 0.0, 0.3);
    run_for(&mut s, 2.0);
    let frames = drain(&mut s);
    let dets = detection_frames(&frames);
    let stamps: Vec<f64> = dets.iter().map(|d| d.stamp_s).collect();
    assert_eq!(stamps.len(), 5, "{stamps:?}");
    for (i, t) in stamps.iter().enumerate() {
        assert!((t - 0.5 * i as f64).abs() < 1e-9, "{stamps:?}");
    }
    // An empty room: every frame empty, none missing. Each carries the pose and pan of the
    // camera frame with the same stamp.
    for d in &dets {
        assert!(d.detections.is_empty());
        let camera = frames.iter().find_map(|f| match f {
            SensorFrame::Camera(c) if c.stamp_s == d.stamp_s => Some(*c),
            _ => None,
        });
        let camera = camera.unwrap();
        assert_eq!(
            (camera.pose_in_odom, camera.pan_rad),
            (d.pose_in_odom, d.pan_rad)
        );
    }
    assert!(frames.windows(2).all(|w| w[0].stamp_s() <= w[1].stamp_s()));

    let mut config = SimConfig::default();
    config.detector.enabled = false;
    let mut s = Simulator::new(room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0)), config).unwrap();
    run_for(&mut s, 2.0);
    assert!(detection_frames(&drain(&mut s)).is_empty());
}

/// A change to the default config.
type Edit = fn(&mut SimConfig);

#[test]
fn bad_detector_settings_name_the_field() {
    let world = || room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0));
    let message = |edit: Edit| {
        let mut c = SimConfig::default();
        edit(&mut c);
        Simulator::new(world(), c).unwrap_err().to_string()
    };
    assert_eq!(
        message(|c| c.detector.p_detect_still = 1.5),
        "simulator config: detector.p_detect_still must be in [0, 1], got 1.5"
    );
    assert_eq!(
        message(|c| c.detection_period_s = 0.01),
        "simulator config: detection_period_s must be finite and at least dt_s, got 0.01"
    );
    let cases: [(Edit, &str); 9] = [
        (
            |c| c.detector.bearing_sigma_rad = 0.0,
            "detector.bearing_sigma_rad",
        ),
        (
            |c| c.detector.pixel_sigma_px = -1.0,
            "detector.pixel_sigma_px",
        ),
        (
            |c| c.detector.blur_full_rad_s = f64::NAN,
            "detector.blur_full_rad_s",
        ),
        (
            |c| c.detector.p_false_per_image = f64::INFINITY,
            "detector.p_false_per_image",
        ),
        (|c| c.detector.image_width_px = 0, "detector.image_width_px"),
        (
            |c| c.detector.blur_noise_gain = -0.1,
            "detector.blur_noise_gain",
        ),
        (
            |c| {
                c.detector.confidence_false_min = 0.8;
                c.detector.confidence_false_max = 0.5;
            },
            "detector.confidence_false_max",
        ),
        (|c| c.robot.camera.hfov_rad = 3.5, "robot.camera.hfov_rad"),
        (
            |c| c.robot.camera.perception_min_m = 4.0,
            "robot.camera.perception_min_m",
        ),
    ];
    for (edit, field) in cases {
        let m = message(edit);
        assert!(m.contains(field), "{m} should name {field}");
    }
    // In a config file: defaults for what is left out, unknown fields refused.
    let c: SimConfig = serde_json::from_str(r#"{"detector": {"p_confusion": 0.1}}"#).unwrap();
    assert_eq!(c.detector.p_confusion, 0.1);
    assert_eq!(
        c.detector.p_detect_still,
        DetectorModel::default().p_detect_still
    );
    assert_eq!(c.detection_period_s, 0.5);
    let e = serde_json::from_str::<SimConfig>(r#"{"detector": {"p_detect": 0.5}}"#).unwrap_err();
    assert!(e.to_string().contains("p_detect"), "{e}");
}

/// A head mounted 0.3 m ahead of the centre: camera frames and detections carry the head's
/// pose, and objects are seen from there (1.7 m away, not 2.0).
#[test]
fn a_head_mounted_ahead_reports_its_own_pose_and_sees_from_there() {
    let obj = r#"{"label": "chair", "x": 4.0, "y": 3.0, "radius": 0.2}"#;
    let mut config = exact();
    config.robot.camera.head_in_robot = Pose2::new(0.3, 0.0, 0.0);
    let mut s = Simulator::new(world_with("", obj, Pose2::new(2.0, 3.0, 0.0)), config).unwrap();
    let frames = collect(&mut s, 400);
    let mut polled = Vec::new();
    s.step();
    s.poll(&mut polled).unwrap();
    let camera = polled
        .iter()
        .find_map(|f| match f {
            SensorFrame::Camera(c) => Some(*c),
            _ => None,
        })
        .unwrap();
    assert!(camera.pose_in_odom.distance_to(&Pose2::new(2.3, 3.0, 0.0)) < 1e-9);
    let ranges: Vec<f64> = frames
        .iter()
        .inspect(|f| assert!(f.pose_in_odom.distance_to(&Pose2::new(2.3, 3.0, 0.0)) < 1e-9))
        .flat_map(|f| f.detections.iter().map(|d| d.range_m))
        .collect();
    assert!(ranges.len() > 10, "{}", ranges.len());
    let mean = ranges.iter().sum::<f64>() / ranges.len() as f64;
    assert!((mean - 1.7).abs() < 0.05, "mean range {mean}");
    let mut bad = exact();
    bad.robot.camera.head_in_robot = Pose2::new(f64::NAN, 0.0, 0.0);
    let e = Simulator::new(world_with("", obj, Pose2::new(2.0, 3.0, 0.0)), bad).unwrap_err();
    assert!(e.to_string().contains("robot.camera.head_in_robot"), "{e}");
}
