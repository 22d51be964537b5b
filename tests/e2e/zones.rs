//! The operator's zones end to end (docs/operator.md): keep-outs never entered by the true
//! footprint on the built-in worlds, a boundary that leaves the outside unexplored while the
//! mission completes, and the zones API of a served mission.
//!
//! The criterion for "never entered": at every simulator step, the simulator's true centre is
//! at least the robot's radius from the keep-out polygon (outside it), i.e. the circular
//! footprint never overlaps the polygon. The planner keeps the centre a margin farther
//! (lethal radius plus half a cell diagonal), for localisation and tracking error.

use axum::http::StatusCode;
use drivers::{Pose2, World};
use engine::map::zones::{Zone, ZoneKind};
use engine::Strategy;
use nalgebra::Point2;
use server::runner::{self, MissionOutcome, MissionSpec};
use server::serve::speed::Speed;
use server::serve::Server;

use crate::server::{assert_error, call, call_with, config};
use crate::support::PATIENCE;

fn rect(id: u32, kind: ZoneKind, [x0, y0, x1, y1]: [f64; 4]) -> Zone {
    Zone {
        id,
        kind,
        vertices_in_map: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
    }
}

fn distance_m(zone: &Zone, p: Point2<f64>) -> f64 {
    if zone.contains(p) {
        0.0
    } else {
        zone.distance_to_edge_m(p)
    }
}

/// Keep-outs across stretches the robot drives through without them (the most visited
/// metre cells of each world's seed-1 mission without zones): pacom's right-hand corridor
/// (x 12-13, y 3-6: it cuts the building, so the far part is left, `exhausted`), office's
/// corridor at x = 7 (its south half) and house's hallway at x = 9.
const KEEP_OUTS: &[(&str, [f64; 4])] = &[
    ("pacom", [11.6, 3.5, 13.0, 5.0]),
    ("office", [6.5, 4.0, 7.5, 5.0]),
    ("house", [8.5, 4.0, 9.5, 5.0]),
];

fn mission(world: &str, seed: u64, zones: Vec<Zone>) -> MissionSpec {
    let world = World::builtin(world).expect("built-in").expect("valid");
    let mut spec = MissionSpec::new(world, Strategy::Combined, seed);
    spec.zones = zones;
    spec
}

/// Seeds 1-5 on pacom, seed 1 on office and house: the true footprint never overlaps the
/// keep-out at any step, checked here from the simulator and by the runner's own count.
#[test]
fn keep_outs_are_never_entered_on_the_built_in_worlds() {
    let runs = (1..=5)
        .map(|seed| (KEEP_OUTS[0], seed))
        .chain(KEEP_OUTS[1..].iter().map(|&k| (k, 1)));
    check_keep_outs(runs);
}

/// Every built-in world over seeds 1-5 (15 missions, about 30 s on 2 cores: out of the
/// default run; `cargo test --release -p server --test e2e -- --ignored keep_outs_over`).
#[test]
#[ignore = "15 whole missions: run by hand"]
fn keep_outs_over_seeds_1_to_5_on_every_built_in_world() {
    check_keep_outs(
        KEEP_OUTS
            .iter()
            .flat_map(|&k| (1..=5).map(move |seed| (k, seed))),
    );
}

fn check_keep_outs(runs: impl Iterator<Item = ((&'static str, [f64; 4]), u64)>) {
    for ((world, bounds), seed) in runs {
        let zone = rect(1, ZoneKind::KeepOut, bounds);
        let spec = mission(world, seed, vec![zone.clone()]);
        let mut closest = f64::INFINITY;
        let mut radius_m = 0.0;
        let mut worst: Option<Pose2> = None;
        let result = runner::run_observed(&spec, |sim, _| {
            radius_m = drivers::RobotDriver::spec(sim).radius_m;
            let p = sim.true_pose();
            let d = distance_m(&zone, p.position());
            if d < closest {
                closest = d;
                worst = Some(p);
            }
        })
        .expect("mission runs");
        assert!(
            closest >= radius_m,
            "{world} seed {seed}: the footprint overlapped the keep-out at {worst:?} ({closest:.3} m from it)"
        );
        let zones = result.zones.as_ref().expect("zones reported");
        assert_eq!(zones.keep_out_entries, 0, "{world} seed {seed}");
        assert_eq!(zones.coverage_region, "world");
        assert_eq!(result.collisions, 0, "{world} seed {seed}");
        assert!(
            matches!(
                result.outcome,
                MissionOutcome::Complete | MissionOutcome::Exhausted
            ),
            "{world} seed {seed}: {:?}",
            result.outcome
        );
        // It did explore: not a robot that stood still.
        assert!(
            result.laser_coverage > 0.5,
            "{world} seed {seed}: {}",
            result.laser_coverage
        );
    }
}

/// A boundary around pacom's left part (x < 8 m): the mission completes, coverage is of the
/// floor inside, and the camera leaves the floor well outside (x > 9.5 m) unseen.
#[test]
fn a_boundary_leaves_the_outside_unexplored_and_the_mission_completes() {
    let boundary = rect(1, ZoneKind::Boundary, [0.0, 0.0, 8.0, 10.0]);
    let spec = mission("pacom", 1, vec![boundary]);
    let mut outside = (0usize, 0usize);
    let result = runner::run_with_end(&spec, |_, engine, _| {
        let truth = spec.world.truth_grid(engine.grid().params().resolution_m);
        let view = engine.view_map().layer();
        let res = truth.resolution_m;
        for y in 0..truth.height {
            for x in 0..truth.width {
                if !truth.free[y * truth.width + x] {
                    continue;
                }
                let cell = [
                    truth.origin_cell[0] + x as i64,
                    truth.origin_cell[1] + y as i64,
                ];
                if (cell[0] as f64 + 0.5) * res > 9.5 {
                    outside.1 += 1;
                    if view.get(cell).unwrap_or(false) {
                        outside.0 += 1;
                    }
                }
            }
        }
    })
    .expect("mission runs");
    assert_eq!(result.outcome, MissionOutcome::Complete);
    let zones = result.zones.as_ref().expect("zones reported");
    assert_eq!(zones.coverage_region, "boundary");
    assert_eq!(zones.boundary_area_m2, Some(80.0));
    // Relative to the floor inside: most of it seen, and that floor is less than the world's.
    let whole = World::builtin("pacom").unwrap().unwrap().free_area_m2(0.05);
    assert!(
        result.free_area_m2 < 0.5 * whole,
        "{} of {whole}",
        result.free_area_m2
    );
    assert!(result.camera_coverage > 0.6, "{}", result.camera_coverage);
    let (seen, total) = outside;
    assert!(total > 500, "{total}");
    assert!(
        (seen as f64) < 0.1 * total as f64,
        "the camera saw {seen} of {total} floor cells beyond x = 9.5 m"
    );
}

/// The zones API on a served mission: start with a zone in the request, list, add, remove,
/// replace; bad input is a 400 naming the field; no mission is a 409; the token is required.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_zones_api_adds_lists_removes_and_names_bad_fields() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    assert_error(
        &call(
            &server,
            "POST",
            "/api/zones",
            Some(r#"{"kind": "keep_out", "polygon": [[0,0],[1,0],[1,1]]}"#),
        )
        .await,
        StatusCode::CONFLICT,
        "no mission",
    );
    // A bad zone in the start request: nothing starts.
    assert_error(
        &call(
            &server,
            "POST",
            "/api/mission/start",
            Some(r#"{"zones": [{"kind": "keep_out", "polygon": [[0,0],[1,0]]}]}"#),
        )
        .await,
        StatusCode::BAD_REQUEST,
        "zones[0].polygon: 2 vertices",
    );
    let start = r#"{"world": "pacom", "zones": [{"kind": "keep_out", "polygon": [[11.6,3.5],[13,3.5],[13,5],[11.6,5]]}]}"#;
    let (s, status, _) = call(&server, "POST", "/api/mission/start", Some(start)).await;
    assert_eq!(s, StatusCode::OK, "{status}");
    assert_eq!(status["zones"]["zones"][0]["id"], 1);
    assert_eq!(status["zones"]["coverage_region"], "world");
    let (_, listed, _) = call(&server, "GET", "/api/zones", None).await;
    assert_eq!(
        listed["zones"].as_array().map(Vec::len),
        Some(1),
        "{listed}"
    );
    let boundary = r#"{"kind": "boundary", "polygon": [[0,0],[14,0],[14,10],[0,10]]}"#;
    let (s, added, _) = call(&server, "POST", "/api/zones", Some(boundary)).await;
    assert_eq!(s, StatusCode::OK, "{added}");
    assert_eq!(added["zones"][1]["id"], 2);
    assert_eq!(added["zones"][1]["kind"], "boundary");
    // The status follows, and says what coverage is relative to.
    let (_, status, _) = call(&server, "GET", "/api/mission", None).await;
    assert_eq!(status["zones"]["coverage_region"], "boundary");
    for (method, uri, body, needle) in [
        (
            "POST",
            "/api/zones",
            r#"{"kind": "keep_out"}"#,
            "polygon: missing",
        ),
        (
            "POST",
            "/api/zones",
            r#"{"polygon": [[0,0],[1,0],[1,1]]}"#,
            "kind: missing",
        ),
        (
            "POST",
            "/api/zones",
            r#"{"kind": "moat", "polygon": [[0,0],[1,0],[1,1]]}"#,
            "kind",
        ),
        (
            "POST",
            "/api/zones",
            boundary,
            "zones[2].kind: a second boundary",
        ),
        (
            "POST",
            "/api/zones",
            r#"{"kind": "keep_out", "polygon": [[0,0],[1e9,0],[1,1]]}"#,
            "zones[2].polygon[1]",
        ),
        (
            "POST",
            "/api/zones",
            r#"{"kind": "keep_out", "polygon": [[0,0],[1,0],[2,0]]}"#,
            "degenerate",
        ),
        (
            "PUT",
            "/api/zones",
            r#"{"zones": [{"kind": "keep_out", "polygon": [[0,0],[1,0],[1,1]], "colour": 1}]}"#,
            "colour",
        ),
        (
            "PUT",
            "/api/zones",
            r#"{"zones": [{"id": 3, "kind": "keep_out", "polygon": [[0,0],[1,0],[1,1]]}, {"id": 3, "kind": "keep_out", "polygon": [[2,0],[3,0],[3,1]]}]}"#,
            "zones[1].id: 3 is used twice",
        ),
        ("DELETE", "/api/zones/abc", "", "id: \"abc\""),
    ] {
        assert_error(
            &call(&server, method, uri, (!body.is_empty()).then_some(body)).await,
            StatusCode::BAD_REQUEST,
            needle,
        );
    }
    assert_error(
        &call(&server, "DELETE", "/api/zones/99", None).await,
        StatusCode::NOT_FOUND,
        "no zone 99",
    );
    let (s, left, _) = call(&server, "DELETE", "/api/zones/1", None).await;
    assert_eq!(s, StatusCode::OK, "{left}");
    assert_eq!(left["zones"].as_array().map(Vec::len), Some(1));
    assert_eq!(left["zones"][0]["id"], 2);
    let (s, replaced, _) = call(&server, "PUT", "/api/zones", Some(r#"{"zones": []}"#)).await;
    assert_eq!(s, StatusCode::OK, "{replaced}");
    assert_eq!(replaced["zones"].as_array().map(Vec::len), Some(0));
    // The keep-out was in effect from the start: the simulator's footprint stayed out.
    let (_, status, _) = call(&server, "GET", "/api/mission", None).await;
    assert_eq!(status["zones"]["keep_out_entries"], 0, "{status}");
    server.stop();

    // Behind the token like every command.
    let mut cfg = config(Speed::Factor(1.0));
    cfg.token = Some("s3cret".into());
    let mut server = Server::start(cfg, None).unwrap();
    for (method, uri) in [
        ("GET", "/api/zones"),
        ("PUT", "/api/zones"),
        ("POST", "/api/zones"),
        ("DELETE", "/api/zones/1"),
    ] {
        assert_error(
            &call(&server, method, uri, None).await,
            StatusCode::UNAUTHORIZED,
            "token",
        );
    }
    let bearer = [("authorization", "Bearer s3cret")];
    let (s, _, _) = call_with(&server, "GET", "/api/zones", None, &bearer).await;
    assert_eq!(s, StatusCode::OK);
    server.stop();
}

/// A served mission at full speed with a keep-out drawn through the API mid-mission across
/// where the robot drives: from then on the simulator's footprint never overlaps it.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_keep_out_added_during_a_mission_is_never_entered_after() {
    let mut server = Server::start(config(Speed::Max), None).unwrap();
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "office"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let (x0, y0, x1, y1) = (6.5, 4.0, 7.5, 5.0);
    let zone = format!(
        r#"{{"kind": "keep_out", "polygon": [[{x0},{y0}],[{x1},{y0}],[{x1},{y1}],[{x0},{y1}]]}}"#
    );
    let (s, added, _) = call(&server, "POST", "/api/zones", Some(&zone)).await;
    assert_eq!(s, StatusCode::OK, "{added}");
    let started = std::time::Instant::now();
    loop {
        let (_, status, _) = call(&server, "GET", "/api/mission", None).await;
        let state = status["state"].as_str().unwrap_or_default().to_owned();
        // Added at t < 1 s of mission time, before the robot can reach x = 6.5 m from x = 1.
        if !matches!(state.as_str(), "exploring" | "improving" | "returning_home") {
            assert_eq!(status["zones"]["keep_out_entries"], 0, "{status}");
            assert!(matches!(state.as_str(), "complete" | "stalled"), "{status}");
            break;
        }
        assert!(
            started.elapsed() < 4 * PATIENCE,
            "the mission did not end: {status}"
        );
        tokio::time::sleep(std::time::Duration::from_millis(200)).await;
    }
    server.stop();
}

/// `run --zones FILE` and a world file's `zones`: bad ones are one line naming the file and
/// the field, exit 2; good ones reach the result JSON.
#[test]
fn zones_from_the_command_line_and_the_world_file() {
    use crate::cli::{assert_usage_error, mission_control, stderr_of};
    let dir = crate::support::temp_dir("cli-zones");
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("write");
        path.to_str().expect("utf-8").to_owned()
    };
    let two = write(
        "two.json",
        r#"{"zones": [{"kind": "keep_out", "polygon": [[0,0],[1,0]]}]}"#,
    );
    assert_usage_error(
        &["run", "--zones", &two],
        &["--zones", "two.json", "zones[0].polygon: 2 vertices"],
    );
    let kind = write(
        "kind.json",
        r#"{"zones": [{"kind": "moat", "polygon": [[0,0],[1,0],[1,1]]}]}"#,
    );
    assert_usage_error(&["run", "--zones", &kind], &["kind.json", "zones[0].kind"]);
    assert_usage_error(
        &[
            "run",
            "--zones",
            &dir.join("none.json").display().to_string(),
        ],
        &["none.json"],
    );
    let walls = r#"[[[0,0],[6,0],[6,4],[0,4],[0,0]]]"#;
    let bad_world = write(
        "bad_world.json",
        &format!(
            r#"{{"walls": {walls}, "start": {{"x": 1, "y": 2}}, "zones": [{{"kind": "keep_out", "polygon": [[4,1],[5,1],[5,1]]}}]}}"#
        ),
    );
    assert_usage_error(
        &["run", "--world", &bad_world],
        &["bad_world.json", "zones[0].polygon", "degenerate"],
    );
    let world = write(
        "zoned.json",
        &format!(
            r#"{{"walls": {walls}, "start": {{"x": 1, "y": 2}}, "zones": [{{"kind": "keep_out", "polygon": [[3.5,1.5],[4.5,1.5],[4.5,2.5],[3.5,2.5]]}}]}}"#
        ),
    );
    let out = dir.join("result.json");
    let o = mission_control(&[
        "run",
        "--world",
        &world,
        "--max-sim-time",
        "120",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("result")).expect("JSON");
    assert_eq!(result["zones"]["keep_out_zones"], 1, "{}", result["zones"]);
    assert_eq!(
        result["zones"]["keep_out_entries"], 0,
        "{}",
        result["zones"]
    );
    // The same world with --zones: the file's zones replace the world's.
    let boundary = write(
        "boundary.json",
        r#"{"zones": [{"kind": "boundary", "polygon": [[0,0],[3,0],[3,4],[0,4]]}]}"#,
    );
    let o = mission_control(&[
        "run",
        "--world",
        &world,
        "--zones",
        &boundary,
        "--max-sim-time",
        "120",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let result: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("result")).expect("JSON");
    assert_eq!(result["zones"]["coverage_region"], "boundary");
    assert_eq!(result["zones"]["keep_out_zones"], 0);
    assert_eq!(result["zones"]["boundary_area_m2"], 12.0);
    // The mission log keeps the zones it started with: its replay decides the same.
    let mcap = dir.join("zoned.mcap");
    let mcap = mcap.to_str().expect("utf-8");
    let o = mission_control(&[
        "run",
        "--world",
        &world,
        "--max-sim-time",
        "60",
        "--mcap",
        mcap,
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let o = mission_control(&["replay", mcap]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr_of(&o));
}
