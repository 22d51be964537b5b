//! The engine's kernels at four map scales (`cargo bench -p engine --bench engine`):
//! pacom (62 m²), a generated office of 40 x 30 m, willow.json (58 x 47 m, from
//! ../shared/maps) and a generated floor of 60 x 50 m (3,000 m²). Each state is a real
//! mission's, stopped part-way: one whole decision (cells, costmap, Dijkstra, sampling and
//! scoring of 50 candidates), the costmap after one more scan rebuilt and updated, laser
//! integration of one scan, one view-map update, frontier extraction, one scan matched against
//! the map. A name filter builds only the states it names (`-- big-floor/decision`).

// A benchmark: a failed expectation in its setup is a failed run.
#![allow(clippy::expect_used)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
#[path = "../examples/support/sim_mission.rs"]
mod sim_mission;
use drivers::{CameraState, LaserScan, SensorFrame, World};
use engine::decision::frontier::find_frontiers;
use engine::localization::ScanMatcher;
use engine::planning::costmap::{Costmap, CostmapParams};
use engine::{Engine, Strategy, ViewMap};
use sim_mission::SimMission;

/// A 40 x 30 m office: a 2 m corridor across the middle, eight 5 x 14 m rooms on each side
/// through 1.2 m doors.
fn large_office() -> World {
    let mut walls = vec![vec![
        [0.0, 0.0],
        [40.0, 0.0],
        [40.0, 30.0],
        [0.0, 30.0],
        [0.0, 0.0],
    ]];
    for k in 0..8 {
        let x0 = 5.0 * k as f64;
        for y in [14.0, 16.0] {
            walls.push(vec![[x0, y], [x0 + 1.9, y]]);
            walls.push(vec![[x0 + 3.1, y], [x0 + 5.0, y]]);
        }
        if k > 0 {
            walls.push(vec![[x0, 0.0], [x0, 14.0]]);
            walls.push(vec![[x0, 16.0], [x0, 30.0]]);
        }
    }
    let json = serde_json::json!({
        "name": "large-office",
        "walls": walls,
        "start": {"x": 2.0, "y": 15.0, "theta": 0.0}
    });
    World::from_json_str(
        &json.to_string(),
        std::path::Path::new("."),
        "large-office",
        None,
    )
    .expect("the generated office is a valid world")
}

/// A 60 x 50 m floor (3,000 m²): two 2 m corridors across it (y 15-17 and 33-35) joined by a
/// 2 m corridor up the middle (x 29-31), rooms on both sides of each corridor through 1.2 m
/// doors: 6 m wide along the outer walls, 5 m wide (the last 4 m) in the middle band.
fn big_floor() -> World {
    let mut walls = vec![vec![
        [0.0, 0.0],
        [60.0, 0.0],
        [60.0, 50.0],
        [0.0, 50.0],
        [0.0, 0.0],
    ]];
    // Rooms along a door wall at `door_y`, reaching to `far_y`, between x `from` and `to`.
    let mut rooms = |from: f64, to: f64, width: f64, door_y: f64, far_y: f64| {
        let mut x0 = from;
        while x0 < to - 1e-9 {
            let x1 = (x0 + width).min(to);
            let mid = (x0 + x1) / 2.0;
            walls.push(vec![[x0, door_y], [mid - 0.6, door_y]]);
            walls.push(vec![[mid + 0.6, door_y], [x1, door_y]]);
            if x1 < to - 1e-9 {
                walls.push(vec![[x1, door_y], [x1, far_y]]);
            }
            x0 = x1;
        }
    };
    rooms(0.0, 60.0, 6.0, 15.0, 0.0);
    rooms(0.0, 60.0, 6.0, 35.0, 50.0);
    for (from, to) in [(0.0, 29.0), (31.0, 60.0)] {
        rooms(from, to, 5.0, 17.0, 25.0);
        rooms(from, to, 5.0, 33.0, 25.0);
    }
    walls.push(vec![[0.0, 25.0], [29.0, 25.0]]);
    walls.push(vec![[31.0, 25.0], [60.0, 25.0]]);
    walls.push(vec![[29.0, 17.0], [29.0, 33.0]]);
    walls.push(vec![[31.0, 17.0], [31.0, 33.0]]);
    let json = serde_json::json!({
        "name": "big-floor",
        "walls": walls,
        "start": {"x": 2.0, "y": 16.0, "theta": 0.0}
    });
    World::from_json_str(
        &json.to_string(),
        std::path::Path::new("."),
        "big-floor",
        None,
    )
    .expect("the generated floor is a valid world")
}

/// Whether the bench's name filter (its first argument that is not an option) can match a
/// bench of scenario `name`: building a scenario's state runs a mission, minutes on the big
/// ones, so a filtered run builds only what it measures.
fn wanted(name: &str) -> bool {
    let Some(filter) = std::env::args().skip(1).find(|a| !a.starts_with('-')) else {
        return true;
    };
    let named = |n: &str| filter.contains(n);
    !SCENARIOS.iter().any(|n| named(n)) || named(name)
}

const SCENARIOS: [&str; 4] = ["pacom", "large-office", "willow", "big-floor"];

struct State {
    name: &'static str,
    engine: Engine,
    scan: LaserScan,
    camera: CameraState,
}

/// Runs a combined mission for `sim_s` simulated seconds and keeps its engine and its last
/// scan and camera frame.
fn mission_state(name: &'static str, world: World, sim_s: f64) -> State {
    let mut mission = SimMission::new(world, Strategy::Combined, 1).expect("mission");
    let (mut scan, mut camera) = (None, None);
    while mission.sim.time_s() < sim_s && mission.engine.outcome().is_none() {
        mission
            .step(|f| match f {
                SensorFrame::Laser(s) => scan = Some(s.clone()),
                SensorFrame::Camera(c) => camera = Some(*c),
                _ => {}
            })
            .expect("step");
    }
    State {
        name,
        engine: mission.engine,
        scan: scan.expect("a scan"),
        camera: camera.expect("a camera frame"),
    }
}

/// Simulated seconds of the big floor's mission before its state is taken.
const BIG_FLOOR_SIM_S: f64 = 2500.0;

fn kernels(c: &mut Criterion) {
    let willow_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/maps/willow.json");
    let mut states = Vec::new();
    if wanted("pacom") {
        let pacom = World::builtin("pacom").expect("built in").expect("valid");
        states.push(mission_state("pacom", pacom, 120.0));
    }
    if wanted("large-office") {
        states.push(mission_state("large-office", large_office(), 1500.0));
    }
    if wanted("willow") {
        match World::load(std::path::Path::new(willow_path), None) {
            Ok(w) => states.push(mission_state("willow", w, 5000.0)),
            Err(e) => eprintln!("willow skipped: {e}"),
        }
    }
    if wanted("big-floor") {
        states.push(mission_state("big-floor", big_floor(), BIG_FLOOR_SIM_S));
    }
    for s in &states {
        let g = s.engine.grid().geometry();
        eprintln!("{}: {} x {} cells", s.name, g.width, g.height);
        // As a mission pays for a decision: its buffers warm from the decision before (a
        // clone's are not: its queues have no capacity, its fresh pages fault), and the
        // engine not torn down after it (criterion drops a routine's output untimed).
        c.bench_function(&format!("{}/decision", s.name), |b| {
            b.iter_batched(
                || {
                    let mut warm = s.engine.clone();
                    black_box(warm.decide_once());
                    warm
                },
                |mut e| {
                    black_box(e.decide_once());
                    e
                },
                BatchSize::PerIteration,
            )
        });
        // The costmap after one more scan, rebuilt and updated (only near what the scan
        // changed), in the same conditions: what `Costmap::update` saves a decision.
        let params = CostmapParams::for_robot(drivers::RobotSpec::default().radius_m);
        let synced = Costmap::build(s.engine.grid(), params);
        // At the corrected pose, as the engine integrates it (the odometry pose has drifted:
        // the scan would draw new walls across the map, and might grow the grid).
        let mut scanned = s.engine.grid().clone();
        let corrected = s.engine.localization().pose_in_map(&s.scan.pose_in_odom);
        scanned
            .integrate_scan(&s.scan, &corrected)
            .expect("the scan fits the grid");
        if scanned.geometry() != s.engine.grid().geometry() {
            eprintln!("{}: the scan grew the grid; the update rebuilds", s.name);
        }
        c.bench_function(&format!("{}/costmap_rebuild", s.name), |b| {
            b.iter_batched(
                || synced.clone(),
                |mut costmap| {
                    costmap.rebuild(&scanned);
                    black_box(costmap)
                },
                BatchSize::LargeInput,
            )
        });
        c.bench_function(&format!("{}/costmap_update", s.name), |b| {
            b.iter_batched(
                || synced.clone(),
                |mut costmap| {
                    costmap.update(&scanned);
                    black_box(costmap)
                },
                BatchSize::LargeInput,
            )
        });
        c.bench_function(&format!("{}/laser_scan", s.name), |b| {
            b.iter_batched(
                || s.engine.grid().clone(),
                |mut grid| {
                    grid.integrate_scan(&s.scan, &s.scan.pose_in_odom)
                        .expect("the office fits the grid");
                    black_box(grid)
                },
                BatchSize::LargeInput,
            )
        });
        let spec = drivers::RobotSpec::default();
        c.bench_function(&format!("{}/view_map_update", s.name), |b| {
            b.iter_batched(
                || s.engine.view_map().clone(),
                |mut view| {
                    let fan =
                        ViewMap::camera_fan(&spec.camera, &s.camera.pose_in_odom, s.camera.pan_rad);
                    black_box(view.observe(s.engine.grid(), &fan))
                },
                BatchSize::LargeInput,
            )
        });
        c.bench_function(&format!("{}/frontiers", s.name), |b| {
            b.iter(|| black_box(find_frontiers(s.engine.grid(), 12)))
        });
        // One scan matched against the map from a prior 6 cm and 0.02 rad off, as after a
        // stretch of drift (the matcher's buffers kept between iterations, as in the engine).
        let localizer = s.engine.localization();
        let p = localizer.pose_in_map(&s.scan.pose_in_odom);
        let prior = drivers::Pose2::new(p.x + 0.05, p.y - 0.03, p.theta + 0.02);
        let mut matcher = ScanMatcher::default();
        c.bench_function(&format!("{}/scan_match", s.name), |b| {
            b.iter(|| {
                black_box(matcher.match_scan(
                    localizer.params(),
                    s.engine.grid(),
                    &s.scan,
                    &prior,
                    [0.06, 0.02],
                ))
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = kernels
}
criterion_main!(benches);
