//! The mission report (docs/report.md) end to end: `run --report DIR` on pacom writes a page
//! whose figures, rooms and objects are the result JSON's and the map export's, with the
//! picture embedded and beside it; `GET /api/mission/report` serves the mission so far and
//! the last one, agreeing with `GET /api/map`.

use std::time::Instant;

use axum::http::StatusCode;
use base64::Engine as _;
use serde_json::Value;
use server::serve::speed::Speed;
use server::serve::Server;

use crate::cli::{mission_control, stderr_of};
use crate::server::{assert_error, call, config, wait_for_sim_time};
use crate::support::{temp_dir, PATIENCE};

/// The raw value of the report's first `data-figure="NAME"` (docs/report.md).
pub(crate) fn figure(html: &str, name: &str) -> Option<f64> {
    let key = format!("data-figure=\"{name}\" data-value=\"");
    let start = html.find(&key)? + key.len();
    let end = start + html[start..].find('"')?;
    html[start..end].parse().ok()
}

const SECTIONS: [&str; 8] = [
    "summary",
    "map",
    "coverage",
    "path",
    "return-home",
    "rooms",
    "objects",
    "events",
];

/// The embedded picture's bytes.
fn embedded_png(html: &str) -> Vec<u8> {
    let key = "src=\"data:image/png;base64,";
    let start = html.find(key).expect("an embedded picture") + key.len();
    let end = start + html[start..].find('"').expect("the data URI's end");
    base64::engine::general_purpose::STANDARD
        .decode(&html[start..end])
        .expect("base64")
}

/// Every room of the map export is a row with its area, every object a row under it.
fn assert_rooms_and_objects(html: &str, map: &Value) {
    let rooms = map["rooms"]["rooms"].as_array().expect("rooms");
    assert!(!rooms.is_empty(), "pacom has rooms");
    for room in rooms {
        let row = format!("<tr data-room=\"{}\">", room["id"]);
        let at = html.find(&row).unwrap_or_else(|| panic!("no row {row}"));
        let area = format!("data-area-m2=\"{}\"", room["area_m2"].as_f64().unwrap());
        assert!(
            html[at..].split("</tr>").next().unwrap().contains(&area),
            "{row}: {area}"
        );
    }
    let objects = map["objects"].as_array().expect("objects");
    assert!(objects.len() >= 8, "{} objects", objects.len());
    assert_eq!(html.matches("<tr data-object=").count(), objects.len());
    for o in objects {
        let row = format!(
            "<tr data-object=\"{}\"><td class=\"n\">{}</td><td>{}</td>",
            o["id"],
            o["id"],
            o["label"].as_str().unwrap()
        );
        assert!(html.contains(&row), "no row {row}");
    }
}

#[test]
fn run_report_writes_a_page_with_the_results_figures_rooms_and_objects() {
    let dir = temp_dir("report-run");
    let out = dir.join("report");
    let (result, map) = (dir.join("result.json"), dir.join("map.json"));
    let o = mission_control(&[
        "run",
        "--world",
        "pacom",
        // Odometry alone: the figures are the same kind, the run a second instead of twenty.
        "--localization",
        "odometry",
        "--odometry-noise",
        "none",
        "--report",
        out.to_str().unwrap(),
        "--out",
        result.to_str().unwrap(),
        "--map-out",
        map.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("report {}", out.join("report.html").display())),
        "{stdout}"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    let result: Value = serde_json::from_slice(&std::fs::read(&result).unwrap()).unwrap();
    let map: Value = serde_json::from_slice(&std::fs::read(&map).unwrap()).unwrap();
    for id in SECTIONS {
        assert!(html.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    for (name, key) in [
        ("laser_coverage", "/laser_coverage"),
        ("camera_coverage", "/camera_coverage"),
        ("camera_coverage_of_known", "/camera_coverage_of_known"),
        ("laser_coverage_reachable", "/laser_coverage_reachable"),
        ("camera_coverage_reachable", "/camera_coverage_reachable"),
        ("reachable_area_m2", "/reachable_area_m2"),
        ("free_area_m2", "/free_area_m2"),
        ("mission_time_s", "/sim_time_s"),
        ("path_length_m", "/path_length_m"),
        ("decisions", "/decisions"),
        ("return_distance_m", "/return_home/distance_m"),
        ("return_final_error_m", "/return_home/final_error_m"),
    ] {
        let want = result.pointer(key).and_then(Value::as_f64);
        assert!(want.is_some(), "{key} in the result");
        assert_eq!(
            figure(&html, name),
            want,
            "{name} against the result's {key}"
        );
    }
    assert_eq!(figure(&html, "rooms"), result["rooms"]["detected"].as_f64());
    assert!(html.contains("<span id=\"state\" class=\"state\">Complete</span>"));
    assert_rooms_and_objects(&html, &map);
    // The events: each object the map kept was found once.
    let found = html.matches("<td class=\"kind\">object found</td>").count();
    assert!(
        found >= map["objects"].as_array().unwrap().len(),
        "{found} found"
    );
    // The picture in the page is the PNG beside it, a real one of the report's width.
    let png = std::fs::read(out.join("map.png")).unwrap();
    assert_eq!(embedded_png(&html), png);
    let image = renderer::Image::decode_png(&png).unwrap();
    assert_eq!(image.width, server::report::picture::WIDTH_PX);
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_api_serves_the_report_of_the_mission_so_far_and_of_the_last_one() {
    let mut server = Server::start(config(Speed::Factor(50.0)), None).unwrap();
    assert_error(
        &call(&server, "GET", "/api/mission/report", None).await,
        StatusCode::CONFLICT,
        "no mission yet",
    );
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "pacom"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    wait_for_sim_time(&server, 120.0, "the mission to explore a while").await;
    let (s, _, body) = call(&server, "GET", "/api/mission/report", None).await;
    assert_eq!(s, StatusCode::OK);
    let html = String::from_utf8(body).unwrap();
    assert!(
        html.starts_with("<!doctype html>"),
        "{}",
        &html[..100.min(html.len())]
    );
    assert!(html.contains("served mission 1, so far"));
    for id in SECTIONS {
        assert!(html.contains(&format!("<section id=\"{id}\">")), "{id}");
    }
    assert!(embedded_png(&html).starts_with(b"\x89PNG\r\n\x1a\n"));
    assert!(figure(&html, "laser_coverage").is_some_and(|c| c > 0.0 && c <= 1.0));

    // Stopped: the last mission's report, the same rooms and objects as the map export of
    // the same publication (the room worker may publish once more after the stop: retry).
    let (s, _, _) = call(&server, "POST", "/api/mission/stop", None).await;
    assert_eq!(s, StatusCode::OK);
    let deadline = Instant::now() + PATIENCE;
    loop {
        let (_, _, body) = call(&server, "GET", "/api/mission/report", None).await;
        let html = String::from_utf8(body).unwrap();
        let (_, map, _) = call(&server, "GET", "/api/map", None).await;
        let (_, _, again) = call(&server, "GET", "/api/mission/report", None).await;
        if String::from_utf8(again).unwrap() == html || Instant::now() > deadline {
            assert!(html.contains("<span id=\"state\" class=\"state\">Stopped</span>"));
            assert!(html.contains("served mission 1 ·"), "not `so far` any more");
            assert_rooms_and_objects(&html, &map);
            let (_, status, _) = call(&server, "GET", "/api/mission", None).await;
            let want = status["figures"]["camera_coverage"].as_f64();
            assert_eq!(figure(&html, "camera_coverage"), want);
            break;
        }
    }
    server.stop();
}

/// Without a graphics adapter (`WGPU_BACKEND=dx12` asks for one Linux has not) the mission
/// still runs and the report says why it has no picture.
#[test]
fn run_report_without_a_graphics_adapter_says_the_picture_is_unavailable() {
    let dir = temp_dir("report-no-adapter");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .env("WGPU_BACKEND", "dx12")
        .args(["run", "--world", "pacom", "--localization", "odometry"])
        .args(["--odometry-noise", "none", "--report"])
        .arg(&dir)
        .output()
        .expect("run mission-control");
    assert!(o.status.success(), "{}", stderr_of(&o));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("The map picture is unavailable: no renderer: no graphics adapter"));
    assert!(!html.contains("data:image/png") && !dir.join("map.png").exists());
    assert!(html.contains("<section id=\"objects\">") && html.contains("<tr data-object="));
    let _ = std::fs::remove_dir_all(&dir);
}
