//! Motion: limits, collisions, configuration errors, and whole missions on real maps.

use std::time::Instant;

use super::{drain, drive, room, run_for, shared, sim, Wanderer};
use crate::world::geometry::distance_to_segments;
use crate::{ActuatorCommand, Pose2, RobotDriver, SimConfig, SimError, Simulator, World};

#[test]
fn driving_into_a_wall_stops_short_and_counts_one_collision() {
    let mut s = sim(room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0)));
    drive(&mut s, 0.4, 0.0);
    run_for(&mut s, 20.0);
    // The wall's face: 0.1 m thick (the default), centred on x = 4.
    let face = 4.0 - 0.05;
    let x = s.true_pose().x;
    assert!(x <= face - 0.25 && x > face - 0.25 - 0.03, "stopped at {x}");
    assert_eq!(s.collisions(), 1);
    assert!(s.in_contact());
    // Back off, then hit the wall again: a second episode.
    drive(&mut s, -0.4, 0.0);
    run_for(&mut s, 2.0);
    assert!(!s.in_contact());
    drive(&mut s, 0.4, 0.0);
    run_for(&mut s, 5.0);
    assert_eq!(s.collisions(), 2);
}

#[test]
fn objects_stop_the_robot_too() {
    let obj = r#"{"label": "box", "x": 3.0, "y": 2.0, "radius": 0.3}"#;
    let mut s = sim(room(6.0, 4.0, obj, Pose2::new(1.0, 2.0, 0.0)));
    drive(&mut s, 0.4, 0.0);
    run_for(&mut s, 10.0);
    let x = s.true_pose().x;
    assert!(x <= 3.0 - 0.55 && x > 3.0 - 0.55 - 0.03, "stopped at {x}");
    assert_eq!(s.collisions(), 1);
}

#[test]
fn velocities_are_clamped_and_acceleration_limited() {
    let mut s = sim(room(20.0, 20.0, "", Pose2::new(10.0, 10.0, 0.0)));
    drive(&mut s, 10.0, 10.0);
    s.step();
    let v = s.velocity();
    assert!((v.linear_m_s - 0.05).abs() < 1e-12 && (v.angular_rad_s - 0.15).abs() < 1e-12);
    run_for(&mut s, 2.0);
    let v = s.velocity();
    assert_eq!((v.linear_m_s, v.angular_rad_s), (0.4, 1.0));
    drive(&mut s, f64::NAN, 0.0);
    assert_eq!(s.rejected_commands(), 1);
    run_for(&mut s, 1.0);
    assert_eq!(s.velocity().linear_m_s, 0.0);
    drive(&mut s, -10.0, -10.0);
    run_for(&mut s, 2.0);
    assert_eq!(
        (s.velocity().linear_m_s, s.velocity().angular_rad_s),
        (-0.4, -1.0)
    );
    s.send(&ActuatorCommand::Stop).unwrap();
    assert_eq!(s.velocity().linear_m_s, 0.0);
    let before = s.true_pose();
    s.step();
    assert_eq!(s.true_pose(), before);
}

#[test]
fn never_inside_walls_while_wandering() {
    let world = World::builtin("pacom").unwrap().unwrap();
    let walls = world.walls.clone();
    let half = world.wall_half_thickness_m();
    assert!(half > 0.0);
    let mut s = sim(world);
    let mut wander = Wanderer::default();
    for i in 0..6000 {
        wander.act(&mut s);
        s.step();
        let p = s.true_pose();
        assert!(
            distance_to_segments([p.x, p.y], &walls) - half >= 0.25 - 1e-9,
            "step {i}: {p:?}"
        );
        if i % 100 == 0 {
            drain(&mut s);
        }
    }
    assert!(s.collisions() > 0, "never hit anything");
    assert!(
        s.distance_travelled_m() > 30.0,
        "{} m",
        s.distance_travelled_m()
    );
}

#[test]
fn bad_configs_are_refused() {
    let world = || room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0));
    let err = |c: SimConfig| Simulator::new(world(), c).unwrap_err();
    let e = err(SimConfig {
        dt_s: 0.0,
        ..SimConfig::default()
    });
    assert_eq!(
        e.to_string(),
        "simulator config: dt_s must be positive and finite, got 0"
    );
    let e = err(SimConfig {
        laser_period_s: 0.01,
        ..SimConfig::default()
    });
    assert!(e.to_string().contains("laser_period_s"), "{e}");
    let mut c = SimConfig::default();
    c.robot.laser.range_noise_m = -1.0;
    assert!(err(c).to_string().contains("range_noise_m"));
    let mut c = SimConfig::default();
    c.robot.laser.angle_increment_rad = 1e-9;
    assert!(err(c).to_string().contains("angle_increment_rad"));
    let mut c = SimConfig::default();
    c.robot.max_linear_m_s = f64::NAN;
    assert!(err(c).to_string().contains("max_linear_m_s"));
    let mut c = SimConfig::default();
    c.robot.radius_m = 2.5;
    assert!(matches!(err(c), SimError::World { .. }));
    let mut w = world();
    w.objects.push(crate::WorldObject {
        label: "bad".into(),
        x: 1.0,
        y: 1.0,
        radius: f64::NAN,
    });
    assert!(Simulator::new(w, SimConfig::default()).is_err());
}

/// A ~300 s mission's worth of steps (6000 steps, 3000 scans) on willow.
#[test]
fn willow_mission() {
    let world = World::load(&shared("willow.json"), None).unwrap();
    let truth = world.truth_grid(0.05);
    let mut s = sim(world);
    let t = Instant::now();
    let mut frames = Vec::new();
    let mut returns = 0usize;
    let mut wander = Wanderer::default();
    for _ in 0..6000 {
        wander.act(&mut s);
        s.step();
        s.poll(&mut frames).unwrap();
        for l in super::scans(&frames) {
            returns += l.ranges_m.iter().filter(|r| r.is_finite()).count();
        }
        frames.clear();
    }
    let secs = t.elapsed().as_secs_f64();
    let p = s.true_pose();
    assert!(
        truth.is_free_cell(truth.cell_of([p.x, p.y])),
        "robot left the floor: {p:?}"
    );
    assert!(returns > 100_000);
    eprintln!(
        "willow: 6000 steps in {secs:.2} s, {} collisions, {:.1} m driven",
        s.collisions(),
        s.distance_travelled_m()
    );
}

#[test]
fn a_fast_robot_cannot_jump_through_walls() {
    let mut c = SimConfig::default();
    c.robot.max_linear_m_s = 60.0;
    c.max_linear_accel_m_s2 = 1e4;
    let world = room(4.0, 4.0, "", Pose2::new(2.0, 2.0, 0.0));
    let mut s = Simulator::new(world, c).unwrap();
    drive(&mut s, 60.0, 0.0);
    run_for(&mut s, 1.0);
    let p = s.true_pose();
    assert!(p.x > 0.25 && p.x < 3.75, "escaped to {p:?}");
    assert_eq!(s.collisions(), 1);
}
