//! Whole missions on the built-in worlds against ground truth (paper, section 5).

use drivers::World;
use engine::Strategy;
use server::runner::{self, MissionSpec};

use crate::support::run_builtin;

#[test]
fn combined_explores_pacom_completely_without_collision() {
    let r = run_builtin("pacom", Strategy::Combined, 1);
    println!("{}", r.summary_line());
    assert_eq!(r.outcome.name(), "complete");
    assert!(
        r.laser_coverage >= 0.99,
        "laser coverage {}",
        r.laser_coverage
    );
    assert!(
        r.camera_coverage >= 0.95,
        "camera coverage {}",
        r.camera_coverage
    );
    assert_eq!(r.collisions, 0);
    assert!(r.goals.len() as u64 <= r.decisions);
    // The series is a time series of non-decreasing laser coverage ending at the result.
    let last = r.series.last().expect("series");
    assert_eq!(last.laser_coverage, r.laser_coverage);
    assert!(r
        .series
        .windows(2)
        .all(|w| w[0].t < w[1].t && w[0].distance_m <= w[1].distance_m));
}

/// Section 5: vision alone misses what it never gets close to with the laser; frontier alone
/// sees less with the camera than the combined strategy; combined gets both. Coverage is a
/// statistic over seeds, so the camera comparison is on the mean of three seeds and vision's
/// shortfall holds in most of them; the other laser claims hold seed by seed.
#[test]
fn presets_behave_as_section_5_says_on_pacom() {
    let seeds = 1..=3;
    let mut frontier_camera = Vec::new();
    let mut combined_camera = Vec::new();
    let mut vision_laser = Vec::new();
    for seed in seeds {
        // Exact odometry, trusted: this compares the strategies of the paper, which localises
        // perfectly; drift and scan matching have their own tests (localization.rs). Any
        // change of route changes where vision alone wanders: with drift seed 3's vision run
        // mapped 99.7 % of the flat, with exact odometry but scan matching seed 2's 99.6 %.
        let run = |strategy| {
            let world = World::builtin("pacom").unwrap().unwrap();
            let mut spec = MissionSpec::new(world, strategy, seed);
            spec.sim.odometry = drivers::OdometryNoise::EXACT;
            spec.engine.localization.mode = engine::localization::LocalizationMode::Odometry;
            // The paper's claims are about the paper's method: its greedy choice and its
            // sweeps. The tour (which also scans while driving) maps 99 % of pacom with
            // vision alone on seed 2.
            spec.engine.planner = engine::Planner::Paper;
            runner::run(&spec).unwrap()
        };
        let vision = run(Strategy::Vision);
        let frontier = run(Strategy::Frontier);
        let combined = run(Strategy::Combined);
        for r in [&vision, &frontier, &combined] {
            println!("{}", r.summary_line());
            assert_eq!(r.collisions, 0, "{}", r.summary_line());
        }
        vision_laser.push(vision.laser_coverage);
        assert!(
            combined.laser_coverage >= 0.99,
            "seed {seed}: {}",
            combined.summary_line()
        );
        assert!(
            combined.camera_coverage >= 0.95,
            "seed {seed}: {}",
            combined.summary_line()
        );
        assert!(
            frontier.laser_coverage >= 0.99,
            "seed {seed}: {}",
            frontier.summary_line()
        );
        frontier_camera.push(frontier.camera_coverage);
        combined_camera.push(combined.camera_coverage);
    }
    // "In most seeds": with 0.1 m walls seed 2's vision run wanders into every corner
    // (99.5 % mapped).
    assert!(
        vision_laser.iter().filter(|&&c| c < 0.95).count() >= 2,
        "vision alone should leave part of the laser map unexplored in most seeds, got {vision_laser:?}"
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(
        mean(&frontier_camera) < mean(&combined_camera),
        "frontier camera coverage {frontier_camera:?} should be below combined's {combined_camera:?}"
    );
}

#[test]
fn same_seed_gives_the_same_mission() {
    let strip = |r: &server::runner::MissionResult| {
        let mut v = serde_json::to_value(r).expect("json");
        let o = v.as_object_mut().expect("object");
        o.remove("wall_time_s");
        o.remove("decision_ms");
        v
    };
    let a = run_builtin("pacom", Strategy::Combined, 7);
    let b = run_builtin("pacom", Strategy::Combined, 7);
    assert_eq!(strip(&a), strip(&b));
    let c = run_builtin("pacom", Strategy::Combined, 8);
    assert_ne!(
        strip(&a),
        strip(&c),
        "a different seed should give a different mission"
    );
}

/// The classical baselines complete the laser map of every built-in world without collision
/// (seed 1), with the same robot, sensors and sweeps as the paper's method.
#[test]
fn the_baselines_map_the_built_in_worlds() {
    for world in ["pacom", "office", "house"] {
        for strategy in [Strategy::NearestFrontier, Strategy::ExploreLite] {
            let r = run_builtin(world, strategy, 1);
            println!("{}", r.summary_line());
            assert_eq!(r.outcome.name(), "complete", "{}", r.summary_line());
            assert!(r.laser_coverage >= 0.98, "{}", r.summary_line());
            assert_eq!(r.collisions, 0, "{}", r.summary_line());
            assert!(r.engine.sweeps > 0);
        }
    }
}
