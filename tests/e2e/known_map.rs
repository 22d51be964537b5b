//! A new mission on a known map (docs/saved-state.md, "A new mission on a known map"): from
//! the command line, through the API and from the page. The robot is found on the saved map
//! by its first scan, or told where it stands; a scan that fits two places, or none, is said
//! so, and the served mission waits for the operator's pose (`PUT /api/mission/pose`,
//! the page's "Set pose"). Screenshots for docs/operator.md with `UPDATE_SCREENSHOTS=1`.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use serde_json::Value;
use server::serve::speed::Speed;

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_server_with, wait_for,
};
use crate::cdp::Cdp;
use crate::cli::{mission_control, stderr_of};
use crate::operator_browser::{click, mouse_drag, on_screen, status};
use crate::server::call;
use crate::support::{temp_dir, PATIENCE};

/// pacom.json's start pose: a simulated robot's map frame is the world's.
const PACOM_START: (f64, f64) = (2.0, 2.0);

/// `run --world pacom --max-sim-time 150 --save-state DIR/pacom-150`: the saved map.
/// `PUT /api/mission/pose` with `body`.
async fn put_pose(server: &server::serve::Server, body: &str) -> (StatusCode, Value) {
    let (c, answer, _) = call(server, "PUT", "/api/mission/pose", Some(body)).await;
    (c, answer)
}

pub(crate) fn saved_pacom(dir: &Path) -> PathBuf {
    let saved = dir.join("pacom-150");
    let o = mission_control(&[
        "run",
        "--world",
        "pacom",
        "--max-sim-time",
        "150",
        "--save-state",
        saved.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    saved
}

/// A copy of the saved mission `from` whose world is `world`: the map of one building for a
/// robot in another, which its first scan cannot be found on.
fn copied_for(from: &Path, name: &str, world: &str) -> PathBuf {
    let to = from.with_file_name(name);
    std::fs::create_dir_all(&to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
    }
    let state = to.join("state.json");
    let mut v: Value = serde_json::from_slice(&std::fs::read(&state).unwrap()).unwrap();
    v["mission"]["world"] = Value::from(world);
    std::fs::write(&state, serde_json::to_vec(&v).unwrap()).unwrap();
    to
}

fn distance(pose: &Value, (x, y): (f64, f64)) -> f64 {
    let px = pose["x"].as_f64().unwrap_or(f64::NAN);
    let py = pose["y"].as_f64().unwrap_or(f64::NAN);
    (px - x).hypot(py - y)
}

#[test]
fn run_known_map_finds_the_robot_by_its_first_scan_or_says_why_not() {
    let saved = saved_pacom(&temp_dir("known-map-run"));
    let d = saved.to_str().unwrap();
    let out = saved.with_extension("json");
    let o = mission_control(&["run", "--known-map", d, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    assert!(
        stderr_of(&o).contains("found on the known map at (2.00, 2.00, "),
        "{}",
        stderr_of(&o)
    );
    let result: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(result["outcome"], "complete", "{result}");
    // Started 3 m along the corridor: it looks the same one door further on, turned round.
    let o = mission_control(&["run", "--known-map", d, "--start", "5,2,0"]);
    assert!(!o.status.success());
    let err = stderr_of(&o);
    assert!(
        err.contains("fits two places") && err.contains("--start-pose x,y,theta"),
        "{err}"
    );
    // Told where it stands, it goes.
    let o = mission_control(&[
        "run",
        "--known-map",
        d,
        "--start",
        "5,2,0",
        "--start-pose",
        "5,2,0",
        "--max-sim-time",
        "60",
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    assert!(!stderr_of(&o).contains("found on the known map"));
}

async fn until(server: &server::serve::Server, what: &str, done: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let (_, status, _) = call(server, "GET", "/api/mission", None).await;
        if done(&status) {
            return status;
        }
        assert!(Instant::now() < deadline, "{what}: timed out: {status}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_api_starts_a_mission_on_a_known_map_and_takes_the_operators_pose() {
    let dir = temp_dir("known-map-api");
    let saved = saved_pacom(&dir);
    copied_for(&saved, "pacom-map-in-house", "house");
    let mut cfg = crate::server::config(Speed::Max);
    cfg.state_dir = Some(dir.clone());
    let mut server = server::serve::Server::start(cfg, None).unwrap();

    // Refusals name what is wrong, and start nothing.
    for (body, code, says) in [
        (
            r#"{"known_map": {"name": "nowhere"}}"#,
            404,
            "no saved mission \"nowhere\"",
        ),
        (
            r#"{"known_map": {"name": "../etc"}}"#,
            404,
            "no saved mission",
        ),
        (
            r#"{"world": "office", "known_map": {"name": "pacom-150"}}"#,
            400,
            "is of \"pacom\", not \"office\"",
        ),
        (
            r#"{"known_map": {"name": "pacom-150", "pose": {"x": 1e300, "y": 0}}}"#,
            400,
            "known_map.pose",
        ),
        (
            r#"{"known_map": {"name": "pacom-150", "floor": 2}}"#,
            400,
            "unknown field `floor`",
        ),
    ] {
        let (c, answer, _) = call(&server, "POST", "/api/mission/start", Some(body)).await;
        assert_eq!(c, code, "{body}: {answer}");
        assert!(
            answer["error"].as_str().unwrap_or("").contains(says),
            "{body}: {answer}"
        );
    }
    let (c, answer) = put_pose(&server, r#"{"x": 1, "y": 1}"#).await;
    assert_eq!(c, 409, "no mission: {answer}");

    // Found by its first scan, where pacom's robot starts, on a map it already knows part of.
    let (c, started, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"known_map": {"name": "pacom-150"}, "seed": 2}"#),
    )
    .await;
    assert_eq!(c, 200, "{started}");
    let going = until(&server, "a pose", |s| s["pose"].is_object()).await;
    assert!(distance(&going["pose"], PACOM_START) < 0.1, "{going}");
    assert_eq!(going["awaiting_pose"], false, "{going}");
    assert!(
        going["figures"]["camera_coverage_of_known"]
            .as_f64()
            .unwrap()
            > 0.3,
        "{going}"
    );
    let (c, answer) = put_pose(&server, r#"{"x": 1, "y": 1}"#).await;
    assert_eq!(c, 409, "the pose is known: {answer}");
    let end = until(&server, "the end", |s| {
        s["state"] == "complete" || s["state"] == "stalled"
    })
    .await;
    assert_eq!(end["state"], "complete", "{end}");

    // pacom's map for a robot in house: no place fits its first scan, so it waits for the
    // operator, standing still, and sets off once told.
    let (c, started, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"known_map": {"name": "pacom-map-in-house"}}"#),
    )
    .await;
    assert_eq!(c, 200, "{started}");
    assert_eq!(started["world"], "house", "{started}");
    let waiting = until(&server, "awaiting its pose", |s| s["awaiting_pose"] == true).await;
    assert!(waiting["pose"].is_null(), "{waiting}");
    tokio::time::sleep(Duration::from_millis(300)).await;
    let still = until(&server, "a status", |_| true).await;
    assert_eq!(still["figures"]["decisions"], 0, "{still}");
    assert_eq!(still["figures"]["path_length_m"], 0.0, "{still}");
    let (c, answer, _) = call(&server, "PUT", "/api/mission/pose", Some(r#"{"x": "one"}"#)).await;
    assert_eq!(c, 400, "{answer}");
    let (c, told, _) = call(
        &server,
        "PUT",
        "/api/mission/pose",
        Some(r#"{"x": 2.0, "y": 2.0, "theta": 0.0}"#),
    )
    .await;
    assert_eq!(c, 200, "{told}");
    let moving = until(&server, "decisions", |s| {
        s["figures"]["decisions"].as_u64().unwrap_or(0) > 0
    })
    .await;
    assert_eq!(moving["awaiting_pose"], false, "{moving}");
    // Home is where the mission started: the operator's pose.
    assert!(distance(&moving["home"], (2.0, 2.0)) < 0.01, "{moving}");
    assert!(moving["pose"].is_object(), "{moving}");
    server.stop();
}

#[tokio::test]
async fn the_page_starts_a_mission_on_a_saved_map_and_sets_the_robots_pose() {
    if !has_chromium("the_page_starts_a_mission_on_a_saved_map_and_sets_the_robots_pose") {
        return;
    }
    let dir = temp_dir("known-map-page");
    let saved = saved_pacom(&dir);
    copied_for(&saved, "pacom-map-in-house", "house");
    let (server, base) = start_server_with(&["--state-dir", dir.to_str().unwrap()]);
    let profile = temp_dir("chromium-known-map");
    let (_chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), Some((1400, 900))).await;
    let s = session.as_str();
    let choose = |name: &str| {
        format!(
            r##"(() => {{ const m = document.getElementById("known-map");
                 if (!m || m.closest("label").hidden || document.body.dataset.connection !== "live") return false;
                 if (![...m.options].some((o) => o.value === "{name}")) return false;
                 m.value = "{name}"; m.dispatchEvent(new Event("change")); return document.getElementById("world").disabled; }})()"##
        )
    };
    wait_for(
        &mut cdp,
        s,
        "the saved map offered",
        &choose("pacom-150"),
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    click(&mut cdp, s, &server, "start").await;
    let events = r##"[...document.querySelectorAll("#events-list li")].map((li) => li.textContent).join("\n")"##;
    wait_for(
        &mut cdp,
        s,
        "found on the known map",
        events,
        PATIENCE,
        |v| {
            v.as_str()
                .is_some_and(|t| t.contains("found on the known map at (2.00, 2.00)"))
        },
        &server,
    )
    .await;
    screenshot(&mut cdp, s, "known-map.png", "docs/operator").await;
    click(&mut cdp, s, &server, "stop").await;
    wait_for(
        &mut cdp,
        s,
        "stopped",
        r##"document.getElementById("state").dataset.state"##,
        PATIENCE,
        |v| v == "stopped",
        &server,
    )
    .await;

    // A map the robot is not on: the page asks for its pose, and a click gives it.
    wait_for(
        &mut cdp,
        s,
        "the other map offered",
        &choose("pacom-map-in-house"),
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    click(&mut cdp, s, &server, "start").await;
    wait_for(&mut cdp, s, "Set pose offered", r##"(() => { const b = document.getElementById("pose-mode"); return !!b && !b.hidden && !b.disabled; })()"##, PATIENCE, |v| v == &Value::Bool(true), &server).await;
    screenshot(&mut cdp, s, "set-pose.png", "docs/operator").await;
    let (px, py) = on_screen(&mut cdp, s, (2.0, 2.0))
        .await
        .expect("(2, 2) on the map canvas");
    click(&mut cdp, s, &server, "pose-mode").await;
    mouse_drag(&mut cdp, s, (px, py), (px + 40.0, py)).await;
    let deadline = Instant::now() + PATIENCE;
    let going = loop {
        let m = status(&mut cdp, s).await;
        if m["figures"]["decisions"].as_u64().unwrap_or(0) > 0 {
            break m;
        }
        assert!(Instant::now() < deadline, "no decision after the pose: {m}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert_eq!(going["awaiting_pose"], false, "{going}");
    wait_for(
        &mut cdp,
        s,
        "the operator's pose logged",
        events,
        PATIENCE,
        |v| {
            v.as_str().is_some_and(|t| {
                t.contains("operator: the robot stands at (2.0")
                    && t.contains("not found on the known map")
            })
        },
        &server,
    )
    .await;
}
