//! Send the robot somewhere and bring it home, through the REST API and the command line:
//! a goal in a wall is refused with the reason, a goal is reached and exploration waits,
//! resumed it completes and drives home; a headless `run` ends within 0.2 m of home and
//! reports the return leg, `--no-return-home` does not return and the exploration figures
//! are the same either way.

use std::process::Command;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use serde_json::Value;
use server::serve::speed::Speed;
use server::serve::Server;

use crate::server::{assert_error, call, config};
use crate::support::{temp_dir, PATIENCE};

/// pacom.json: the start room is 0.5-3.5 m square with the robot at (2, 2); its top wall
/// runs along y = 3.5; the corridor beyond its door is 2 m wide, centred on y = 1.5, with a
/// bin at (5.5, 1.35) and a box at (8.0, 1.6).
const HOME: (f64, f64) = (2.0, 2.0);
const WALL: (f64, f64) = (2.0, 3.5);
const CORRIDOR: (f64, f64) = (6.8, 1.5);

async fn mission(server: &Server) -> Value {
    call(server, "GET", "/api/mission", None).await.1
}

/// Polls the status until `done` holds; panics naming `what` after [`PATIENCE`].
async fn wait_status(server: &Server, what: &str, mut done: impl FnMut(&Value) -> bool) -> Value {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let m = mission(server).await;
        if done(&m) {
            return m;
        }
        assert!(
            Instant::now() < deadline,
            "{what}: not within {PATIENCE:?}; last {m}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

fn distance(pose: &Value, (x, y): (f64, f64)) -> f64 {
    let px = pose["x"].as_f64().unwrap_or(f64::NAN);
    let py = pose["y"].as_f64().unwrap_or(f64::NAN);
    (px - x).hypot(py - y)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_robot_sent_through_the_api_waits_there_then_completes_and_returns_home() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    let goto = |x: f64, y: f64, theta: Option<f64>| {
        let theta = theta.map_or(String::new(), |t| format!(r#", "theta": {t}"#));
        format!(r#"{{"x": {x}, "y": {y}{theta}}}"#)
    };
    // No mission: refused, and so is a body without a position.
    assert_error(
        &call(
            &server,
            "POST",
            "/api/mission/goto",
            Some(&goto(1.0, 1.0, None)),
        )
        .await,
        StatusCode::CONFLICT,
        "no mission",
    );
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "pacom", "seed": 1}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    assert_error(
        &call(&server, "POST", "/api/mission/goto", Some(r#"{"y": 1}"#)).await,
        StatusCode::BAD_REQUEST,
        "x is required",
    );
    // Past the first look around, the wall beside the robot is mapped.
    let started = wait_status(&server, "the first decision", |m| {
        m["figures"]["decisions"].as_u64().unwrap_or(0) >= 1
    })
    .await;
    assert!(distance(&started["home"], HOME) < 0.05, "{started}");
    let in_wall = call(
        &server,
        "POST",
        "/api/mission/goto",
        Some(&goto(WALL.0, WALL.1, None)),
    )
    .await;
    assert_error(&in_wall, StatusCode::UNPROCESSABLE_ENTITY, "is in a wall");
    // The corridor is mapped once the robot has looked through the door.
    let deadline = Instant::now() + PATIENCE;
    loop {
        let sent = call(
            &server,
            "POST",
            "/api/mission/goto",
            Some(&goto(CORRIDOR.0, CORRIDOR.1, Some(0.0))),
        )
        .await;
        if sent.0 == StatusCode::OK {
            assert_eq!(sent.1["state"], "operator_goal", "{}", sent.1);
            assert_eq!(sent.1["operator_goal"]["status"], "driving");
            break;
        }
        assert_eq!(sent.0, StatusCode::UNPROCESSABLE_ENTITY, "{}", sent.1);
        assert!(
            Instant::now() < deadline,
            "the corridor never became a goal: {}",
            sent.1
        );
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let reached = wait_status(&server, "the goal reached", |m| {
        m["operator_goal"]["status"] != "driving"
    })
    .await;
    assert_eq!(reached["operator_goal"]["status"], "reached", "{reached}");
    let off_m = distance(&reached["pose"], CORRIDOR);
    assert!(off_m < 0.2, "stopped {off_m} m from the goal: {reached}");
    let heading = reached["pose"]["theta"].as_f64().unwrap_or(f64::NAN);
    assert!(drivers::wrap_angle(heading).abs() < 0.25, "{reached}");
    // Exploration waits: no decision, the robot stays, for 40 s of mission time.
    let decisions = reached["figures"]["decisions"].as_u64();
    let t = reached["figures"]["sim_time_s"].as_f64().unwrap_or(0.0);
    crate::server::wait_for_sim_time(&server, t + 40.0, "the robot standing").await;
    let waited = mission(&server).await;
    assert_eq!(waited["state"], "operator_goal");
    assert_eq!(waited["figures"]["decisions"].as_u64(), decisions);
    assert!(distance(&waited["pose"], CORRIDOR) < 0.2, "{waited}");
    // Resumed, the mission explores on (at full speed), completes and drives home.
    let (s, resumed, _) = call(&server, "POST", "/api/mission/explore", None).await;
    assert_eq!(s, StatusCode::OK, "{resumed}");
    assert!(resumed["operator_goal"].is_null(), "{resumed}");
    assert_error(
        &call(&server, "POST", "/api/mission/explore", None).await,
        StatusCode::CONFLICT,
        "no operator goal",
    );
    let (s, _, _) = call(
        &server,
        "PATCH",
        "/api/mission",
        Some(r#"{"speed": "max"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let done = wait_status(&server, "the mission complete", |m| {
        !matches!(
            m["state"].as_str(),
            Some("exploring" | "improving" | "returning_home" | "operator_goal")
        )
    })
    .await;
    assert_eq!(done["state"], "complete", "{done}");
    assert!(done["figures"]["decisions"].as_u64() > decisions);
    assert_eq!(done["operator_goal"]["kind"], "home_at_end", "{done}");
    assert_eq!(done["operator_goal"]["status"], "reached", "{done}");
    let home_m = distance(&done["pose"], HOME);
    assert!(home_m < 0.2, "ended {home_m} m from home: {done}");
    assert_eq!(done["figures"]["collisions"], 0);
    // The return leg, measured: driven, taken, and ended at home.
    let leg = &done["return_home"];
    assert_eq!(
        (leg["ended"].as_bool(), leg["reached"].as_bool()),
        (Some(true), Some(true)),
        "{leg}"
    );
    assert!(leg["distance_m"].as_f64().is_some_and(|d| d > 0.5), "{leg}");
    assert!(leg["time_s"].as_f64().is_some_and(|t| t > 1.0), "{leg}");
    assert!(
        leg["from_home_m"].as_f64().is_some_and(|e| e < 0.2),
        "{leg}"
    );
    let (s, _, report) = call(&server, "GET", "/api/mission/report", None).await;
    assert_eq!(s, StatusCode::OK);
    let report = String::from_utf8_lossy(&report);
    assert!(
        report.contains("return_distance_m"),
        "the report measures the return"
    );
    assert_error(
        &call(&server, "POST", "/api/mission/home", None).await,
        StatusCode::CONFLICT,
        "no mission",
    );
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_operator_sets_a_dock_and_sends_the_robot_there() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "pacom", "seed": 2, "return_home": false}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    wait_status(&server, "the first decision", |m| {
        m["figures"]["decisions"].as_u64().unwrap_or(0) >= 1
    })
    .await;
    assert_error(
        &call(&server, "PUT", "/api/home", Some(r#"{"x": "one", "y": 1}"#)).await,
        StatusCode::BAD_REQUEST,
        "request body: x",
    );
    let dock = (1.5, 1.5);
    let (s, set, _) = call(
        &server,
        "PUT",
        "/api/home",
        Some(r#"{"x": 1.5, "y": 1.5, "theta": 1.57}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{set}");
    assert!(distance(&set["home"], dock) < 1e-9, "{set}");
    let (s, sent, _) = call(&server, "POST", "/api/mission/home", None).await;
    assert_eq!(s, StatusCode::OK, "{sent}");
    assert_eq!(sent["operator_goal"]["kind"], "home");
    let home = wait_status(&server, "home reached", |m| {
        m["operator_goal"]["status"] == "reached"
    })
    .await;
    assert!(distance(&home["pose"], dock) < 0.2, "{home}");
    // Stopped short: cancel a second trip right away.
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/goto",
        Some(r#"{"x": 2.5, "y": 2.5}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let (s, cancelled, _) = call(&server, "DELETE", "/api/mission/goto", None).await;
    assert_eq!(s, StatusCode::OK, "{cancelled}");
    assert!(
        ["cancelled", "reached"]
            .contains(&cancelled["operator_goal"]["status"].as_str().unwrap_or("")),
        "{cancelled}"
    );
    server.stop();
}

fn run_pacom(extra: &[&str], out: &std::path::Path) -> Value {
    let status = Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .args(["run", "--world", "pacom", "--seed", "3", "--out"])
        .arg(out)
        .args(extra)
        .status()
        .expect("run mission-control");
    assert!(status.success());
    serde_json::from_str(&std::fs::read_to_string(out).expect("result JSON")).expect("parses")
}

#[test]
fn a_headless_run_ends_at_home_and_reports_the_return_leg() {
    let dir = temp_dir("return-home");
    let home = run_pacom(&[], &dir.join("home.json"));
    let leg = &home["return_home"];
    assert_eq!(leg["reached"], true, "{leg}");
    let error_m = leg["final_error_m"].as_f64().unwrap_or(f64::NAN);
    assert!(error_m < 0.2, "ended {error_m} m from home");
    assert!(leg["distance_m"].as_f64().is_some_and(|d| d > 0.0), "{leg}");
    assert!(leg["time_s"].as_f64().is_some_and(|t| t > 0.0), "{leg}");
    let stay = run_pacom(&["--no-return-home"], &dir.join("stay.json"));
    assert!(stay["return_home"].is_null(), "{}", stay["return_home"]);
    // The exploration's figures are the mission's as its work ended: the same either way.
    for field in [
        "outcome",
        "sim_time_s",
        "path_length_m",
        "decisions",
        "camera_coverage",
    ] {
        assert_eq!(home[field], stay[field], "{field}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_cut_off_by_its_time_limit_still_returns_home() {
    // Regression: a mission that timed out ended where its time ran out, far from home.
    let dir = temp_dir("return-home-timeout");
    let cut = run_pacom(&["--max-sim-time", "100"], &dir.join("cut.json"));
    assert_eq!(cut["outcome"], "timeout", "{}", cut["outcome"]);
    let leg = &cut["return_home"];
    assert_eq!(leg["reached"], true, "{leg}");
    let error_m = leg["final_error_m"].as_f64().unwrap_or(f64::NAN);
    assert!(error_m < 0.2, "ended {error_m} m from home");
    assert!(leg["distance_m"].as_f64().is_some_and(|d| d > 1.0), "{leg}");
    // The figures are the mission's when its time ran out, the return after them.
    assert!(
        cut["sim_time_s"].as_f64().unwrap() <= 100.1,
        "{}",
        cut["sim_time_s"]
    );
    let stay = run_pacom(
        &["--max-sim-time", "100", "--no-return-home"],
        &dir.join("stay.json"),
    );
    assert!(stay["return_home"].is_null(), "{}", stay["return_home"]);
    let _ = std::fs::remove_dir_all(&dir);
}
