//! The server: every REST endpoint and its errors, the token and Origin rules, the WebSocket
//! stream with a real client, and a client that stops reading.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Request, StatusCode};
use futures_util::{SinkExt, StreamExt};
use http_body_util::BodyExt;
use serde_json::Value;
use server::serve::setup::Defaults;
use server::serve::speed::Speed;
use server::serve::{app, ServeConfig, Server};
use server::snapshot::scene::{FRONTIER_GOAL, VISION};
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message as WsMessage;
use tower::ServiceExt;

use crate::support::PATIENCE;

pub(crate) fn config(speed: Speed) -> ServeConfig {
    ServeConfig {
        defaults: Defaults {
            world: "pacom".into(),
            speed,
            planner: engine::EngineConfig::default().planner,
            return_home: true,
        },
        ..ServeConfig::default()
    }
}

/// One request through the router, no socket.
pub(crate) async fn call(
    server: &Server,
    method: &str,
    uri: &str,
    body: Option<&str>,
) -> (StatusCode, Value, Vec<u8>) {
    call_with(server, method, uri, body, &[]).await
}

pub(crate) async fn call_with(
    server: &Server,
    method: &str,
    uri: &str,
    body: Option<&str>,
    headers: &[(&str, &str)],
) -> (StatusCode, Value, Vec<u8>) {
    let mut request = Request::builder().method(method).uri(uri);
    for (k, v) in headers {
        request = request.header(*k, *v);
    }
    let request = request
        .body(body.map_or_else(Body::empty, |b| Body::from(b.to_string())))
        .unwrap();
    let response = app(server.state.clone()).oneshot(request).await.unwrap();
    let status = response.status();
    let bytes = response
        .into_body()
        .collect()
        .await
        .unwrap()
        .to_bytes()
        .to_vec();
    let json = serde_json::from_slice(&bytes).unwrap_or(Value::Null);
    (status, json, bytes)
}

pub(crate) fn assert_error(got: &(StatusCode, Value, Vec<u8>), status: StatusCode, needle: &str) {
    assert_eq!(got.0, status, "{:?}", got.1);
    let message = got.1["error"]
        .as_str()
        .unwrap_or_else(|| panic!("JSON error body, got {:?}", got.1));
    assert!(
        message.contains(needle),
        "{message:?} should mention {needle:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_endpoint_and_its_errors() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    let (s, v, _) = call(&server, "GET", "/api/health", None).await;
    assert_eq!((s, v["status"].as_str()), (StatusCode::OK, Some("ok")));
    let (_, worlds, _) = call(&server, "GET", "/api/worlds", None).await;
    let names: Vec<&str> = worlds
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["pacom", "office", "house"]);
    let (_, idle, _) = call(&server, "GET", "/api/mission", None).await;
    assert_eq!(idle["state"], "idle");
    assert_error(
        &call(&server, "POST", "/api/mission/stop", None).await,
        StatusCode::CONFLICT,
        "no mission",
    );
    assert_error(
        &call(&server, "POST", "/api/mission/resume", None).await,
        StatusCode::CONFLICT,
        "no mission is paused",
    );
    assert_error(
        &call(&server, "GET", "/api/map", None).await,
        StatusCode::CONFLICT,
        "no map yet",
    );

    // Bad starts: each field checked, named, nothing started.
    for (body, needle) in [
        (
            r#"{"world": "atlantis"}"#,
            "world: unknown world \"atlantis\"",
        ),
        (r#"{"world": "/etc/passwd"}"#, "unknown world"),
        (r#"{"strategy": "random"}"#, "strategy: unknown strategy"),
        (r#"{"lambda_obj": -1}"#, "lambda_obj"),
        (r#"{"lambda_dist": 1e9}"#, "lambda_dist"),
        (
            r#"{"lambda_obj": 0, "lambda_map": 0}"#,
            "nothing to explore",
        ),
        (r#"{"speed": "warp"}"#, "speed"),
        (r#"{"speed": 0}"#, "speed"),
        (r#"{"seed": -3}"#, "seed"),
        (r#"{"colour": "red"}"#, "unknown field `colour`"),
        (r#"{"lambda_obj": "high"}"#, "lambda_obj"),
        ("{not json", "request body"),
    ] {
        assert_error(
            &call(&server, "POST", "/api/mission/start", Some(body)).await,
            StatusCode::BAD_REQUEST,
            needle,
        );
    }
    let huge = format!(r#"{{"world": "{}"}}"#, "x".repeat(100_000));
    let (s, _, _) = call(&server, "POST", "/api/mission/start", Some(&huge)).await;
    assert_eq!(s, StatusCode::PAYLOAD_TOO_LARGE);
    assert_eq!(
        call(&server, "GET", "/api/mission", None).await.1["state"],
        "idle"
    );

    // A mission: start, conflict, pause, resume, patch, map, stop.
    let (s, started, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "pacom", "seed": 3, "speed": "10x"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{started}");
    assert_eq!(started["state"], "exploring");
    assert_eq!(
        (started["seed"].as_u64(), started["speed"].as_f64()),
        (Some(3), Some(10.0))
    );
    assert_error(
        &call(&server, "POST", "/api/mission/start", None).await,
        StatusCode::CONFLICT,
        "already running",
    );
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (_, paused, _) = call(&server, "POST", "/api/mission/pause", None).await;
    assert_eq!(paused["state"], "paused");
    assert_error(
        &call(&server, "POST", "/api/mission/pause", None).await,
        StatusCode::CONFLICT,
        "already paused",
    );
    let t_paused = call(&server, "GET", "/api/mission", None).await.1["figures"]["sim_time_s"]
        .as_f64()
        .unwrap();
    tokio::time::sleep(Duration::from_millis(400)).await;
    let t_still = call(&server, "GET", "/api/mission", None).await.1["figures"]["sim_time_s"]
        .as_f64()
        .unwrap();
    assert_eq!(t_paused, t_still, "paused time does not run");
    let (_, resumed, _) = call(&server, "POST", "/api/mission/resume", None).await;
    assert_eq!(resumed["state"], "exploring");
    assert_error(
        &call(&server, "POST", "/api/mission/resume", None).await,
        StatusCode::CONFLICT,
        "no mission is paused",
    );
    let (s, patched, _) = call(
        &server,
        "PATCH",
        "/api/mission",
        Some(r#"{"lambda_dist": 0.3, "speed": "max"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{patched}");
    assert_eq!(patched["weights"]["lambda_dist"], 0.3);
    assert_eq!(patched["speed"], Value::Null);
    assert_error(
        &call(&server, "PATCH", "/api/mission", Some("{}")).await,
        StatusCode::BAD_REQUEST,
        "nothing to change",
    );
    assert_error(
        &call(
            &server,
            "PATCH",
            "/api/mission",
            Some(r#"{"lambda_map": "NaN"}"#),
        )
        .await,
        StatusCode::BAD_REQUEST,
        "lambda_map",
    );
    assert_error(
        &call(&server, "PATCH", "/api/mission", Some(r#"{"speed": -2}"#)).await,
        StatusCode::BAD_REQUEST,
        "speed",
    );
    // The map fills in as the mission runs: wait for it, however slow the machine.
    let deadline = Instant::now() + PATIENCE;
    let map = loop {
        let (s, map, _) = call(&server, "GET", "/api/map", None).await;
        assert_eq!(s, StatusCode::OK, "{map}");
        assert_eq!(map["format"], "mission-control/semantic-map");
        if map["grid"]["width"].as_u64().unwrap() > 100 {
            break map;
        }
        assert!(
            Instant::now() < deadline,
            "the map never grew past 100 cells wide in {PATIENCE:?}: {}",
            map["grid"]
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert!(map["grid"]["height"].as_u64().unwrap() > 0);
    let (s, _, pgm) = call(&server, "GET", "/api/map.pgm", None).await;
    assert_eq!(s, StatusCode::OK);
    assert!(pgm.starts_with(b"P5\n"));
    let (_, _, yaml) = call(&server, "GET", "/api/map.yaml", None).await;
    assert!(String::from_utf8(yaml).unwrap().contains("image: map.pgm"));
    let (_, stopped, _) = call(&server, "POST", "/api/mission/stop", None).await;
    assert_eq!(stopped["state"], "stopped");
    assert_error(
        &call(&server, "POST", "/api/mission/stop", None).await,
        StatusCode::CONFLICT,
        "no mission",
    );
    assert_error(
        &call(&server, "POST", "/api/mission/resume", None).await,
        StatusCode::CONFLICT,
        "no mission is paused",
    );
    assert_error(
        &call(&server, "PATCH", "/api/mission", Some(r#"{"speed": 2}"#)).await,
        StatusCode::CONFLICT,
        "no mission",
    );
    // The map is kept after a stop; a new mission may start.
    assert_eq!(
        call(&server, "GET", "/api/map", None).await.0,
        StatusCode::OK
    );
    let (s, again, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "house", "strategy": "frontier"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(
        (again["world"].as_str(), again["mission_id"].as_u64()),
        (Some("house"), Some(2))
    );

    let (s, doc, _) = call(&server, "GET", "/api/openapi.json", None).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(doc["openapi"], "3.0.3");
    assert_error(
        &call(&server, "GET", "/api/nothing", None).await,
        StatusCode::NOT_FOUND,
        "no such endpoint",
    );
    let (s, _, page) = call(&server, "GET", "/", None).await;
    assert_eq!(s, StatusCode::OK);
    assert!(String::from_utf8_lossy(&page).contains("<html"));
    assert_eq!(
        call(&server, "GET", "/nope.js", None).await.0,
        StatusCode::NOT_FOUND
    );
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn token_and_origin_are_enforced() {
    let mut cfg = config(Speed::Factor(1.0));
    cfg.token = Some("s3cret".into());
    let mut server = Server::start(cfg, None).unwrap();
    assert_error(
        &call(&server, "GET", "/api/mission", None).await,
        StatusCode::UNAUTHORIZED,
        "token",
    );
    // The page's files hold no data: served without the token (the page then sends it).
    assert_eq!(call(&server, "GET", "/", None).await.0, StatusCode::OK);
    assert_eq!(
        call(&server, "GET", "/app.js", None).await.0,
        StatusCode::OK
    );
    assert_error(
        &call(&server, "GET", "/api/map", None).await,
        StatusCode::UNAUTHORIZED,
        "token",
    );
    assert_error(
        &call(&server, "GET", "/api/mission?token=wrong", None).await,
        StatusCode::UNAUTHORIZED,
        "token",
    );
    assert_eq!(
        call(&server, "GET", "/api/mission?token=s3cret", None)
            .await
            .0,
        StatusCode::OK
    );
    let bearer = [("authorization", "Bearer s3cret")];
    assert_eq!(
        call_with(&server, "GET", "/api/mission", None, &bearer)
            .await
            .0,
        StatusCode::OK
    );
    // A page from another site in the operator's browser cannot command the robot.
    let evil = [
        ("authorization", "Bearer s3cret"),
        ("origin", "http://evil.example"),
        ("host", "127.0.0.1:8080"),
    ];
    assert_error(
        &call_with(&server, "POST", "/api/mission/start", None, &evil).await,
        StatusCode::FORBIDDEN,
        "cross-origin",
    );
    let own = [
        ("authorization", "Bearer s3cret"),
        ("origin", "http://127.0.0.1:8080"),
        ("host", "127.0.0.1:8080"),
    ];
    assert_eq!(
        call_with(&server, "POST", "/api/mission/start", None, &own)
            .await
            .0,
        StatusCode::OK
    );

    // The WebSocket over a real socket: no token 401, foreign Origin 403, right token 101.
    let addr = spawn_socket(&server).await;
    let url = format!("ws://{addr}/ws");
    let err = tokio_tungstenite::connect_async(&url)
        .await
        .expect_err("no token");
    assert!(err.to_string().contains("401"), "{err}");
    let mut request = format!("{url}?token=s3cret").into_client_request().unwrap();
    request
        .headers_mut()
        .insert("origin", "http://evil.example".parse().unwrap());
    let err = tokio_tungstenite::connect_async(request)
        .await
        .expect_err("foreign origin");
    assert!(err.to_string().contains("403"), "{err}");
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("{url}?token=s3cret"))
        .await
        .expect("connects");
    let first = next_json(&mut ws).await;
    assert_eq!(first["type"], "hello");
    server.stop();
}

/// Serves the server's router on a loopback socket; returns its address.
/// The server on a real socket, through its own accept loop and limits.
pub(crate) async fn spawn_socket(server: &Server) -> SocketAddr {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    tokio::spawn(server::serve::run::serve_until(
        listener,
        server.state.clone(),
        std::future::pending(),
    ));
    addr
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// The mission thread publishes every 100 ms: a socket silent for this long is a hang.
const SILENCE_PATIENCE: Duration = Duration::from_secs(30);

/// The next message, or a panic if the stream stays silent for [`SILENCE_PATIENCE`].
async fn next_message(ws: &mut Ws) -> WsMessage {
    tokio::time::timeout(SILENCE_PATIENCE, ws.next())
        .await
        .unwrap_or_else(|_| panic!("no message on the stream for {SILENCE_PATIENCE:?}"))
        .expect("stream open")
        .expect("valid frame")
}

pub(crate) async fn next_json(ws: &mut Ws) -> Value {
    loop {
        if let WsMessage::Text(t) = next_message(ws).await {
            return serde_json::from_str(t.as_str()).expect("JSON message");
        }
    }
}

/// The `hello` a client gets on connecting to `server`: its `config`.
pub(crate) async fn hello_config(server: &Server) -> Value {
    let addr = spawn_socket(server).await;
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .unwrap();
    let hello = next_json(&mut ws).await;
    assert_eq!(hello["type"], "hello", "{hello}");
    hello["config"].clone()
}

/// `config.robot` as the page reads it, for a robot of `spec`.
pub(crate) fn robot_shape(spec: &drivers::RobotSpec) -> Value {
    serde_json::json!({
        "radius_m": spec.radius_m,
        "camera_hfov_rad": spec.camera.hfov_rad,
        "camera_range_m": spec.camera.perception_max_m,
    })
}

/// The page copies nothing: the presets are the engine's, the robot the simulator's, and
/// the candidates' colours the PNG snapshots' goal colours.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_hello_gives_the_page_the_engine_presets_the_robot_and_the_png_palette() {
    let mut server = Server::start(config(Speed::Factor(1.0)), None).unwrap();
    let config = hello_config(&server).await;
    let presets: Vec<Value> = engine::Strategy::PRESETS
        .iter()
        .map(|s| serde_json::json!({"name": s.name(), "weights": s.weights()}))
        .collect();
    assert_eq!(config["presets"], Value::from(presets), "{config}");
    assert_eq!(config["default_strategy"], "combined");
    let sim_robot = drivers::SimConfig::default().robot;
    assert_eq!(config["robot"], robot_shape(&sim_robot), "{config}");
    assert_eq!(
        config["palette"]["dominant"],
        serde_json::json!({"vision": VISION.to_hex(), "frontier": FRONTIER_GOAL.to_hex()}),
    );
    // Every state in words, for the page's state line.
    let labels = config["state_labels"].as_object().expect("state_labels");
    assert_eq!(labels.len(), server::serve::status::MissionState::ALL.len());
    assert_eq!(labels["operator_goal"], "Going to the operator's goal");
    assert_eq!(labels["returning_home"], "Returning home");
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_stream_sends_a_snapshot_then_deltas_candidates_and_state_changes() {
    let mut server = Server::start(config(Speed::Factor(30.0)), None).unwrap();
    let addr = spawn_socket(&server).await;
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .unwrap();
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    let snap = next_json(&mut ws).await;
    assert_eq!(snap["type"], "snapshot");
    assert_eq!(snap["mission"]["state"], "idle");
    assert_eq!(next_json(&mut ws).await["type"], "snapshot_done");
    // Start over REST; the stream follows.
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"speed": 30}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let (mut snapshot_after_start, mut tiles, mut poses, mut decision, mut exploring) =
        (false, 0, 0, None, false);
    let (mut occupancy_cells, mut started_event) = (0usize, false);
    // Read until everything has come (a few seconds of wall time unloaded); the deadline only
    // stops a hang, and the asserts below say what never came.
    let deadline = Instant::now() + PATIENCE;
    while Instant::now() < deadline
        && !(snapshot_after_start
            && tiles > 4
            && occupancy_cells > 1000
            && poses > 5
            && decision.is_some()
            && exploring
            && started_event)
    {
        let m = next_message(&mut ws).await;
        match m {
            WsMessage::Binary(b) => {
                assert!(b.len() >= 12);
                let (w, h) = (
                    u16::from_le_bytes([b[6], b[7]]) as usize,
                    u16::from_le_bytes([b[8], b[9]]) as usize,
                );
                assert_eq!(b.len(), 12 + w * h, "tile size");
                if b[0] == 0 {
                    occupancy_cells += b[12..].iter().filter(|&&v| v == 0).count();
                }
                tiles += 1;
            }
            WsMessage::Text(t) => {
                let v: Value = serde_json::from_str(t.as_str()).unwrap();
                match v["type"].as_str().unwrap() {
                    "snapshot" => snapshot_after_start = v["mission"]["mission_id"] == 1,
                    "pose" => poses += 1,
                    "decision" => decision = Some(v),
                    "mission" => exploring |= v["state"] == "exploring",
                    "event" => started_event |= v["kind"] == "mission_started",
                    _ => {}
                }
            }
            _ => {}
        }
    }
    assert!(snapshot_after_start, "a new mission starts with a snapshot");
    assert!(
        tiles > 4 && occupancy_cells > 1000,
        "{tiles} tiles, {occupancy_cells} free cells"
    );
    assert!(poses > 5 && exploring && started_event);
    let d = decision.expect("a decision");
    let candidates = d["candidates"].as_array().unwrap();
    assert!(candidates.len() >= 10, "{} candidates", candidates.len());
    for c in candidates {
        for k in ["s_obj", "s_map", "s_dist", "score"] {
            assert!(c[k].is_number(), "{c}");
        }
    }
    assert!(d["chosen"]
        .as_u64()
        .is_some_and(|i| (i as usize) < candidates.len()));
    // Pause: an event and a state change.
    call(&server, "POST", "/api/mission/pause", None).await;
    let (mut paused_event, mut paused_state) = (false, false);
    while !(paused_event && paused_state) {
        let v = next_json(&mut ws).await;
        paused_event |= v["type"] == "event" && v["kind"] == "mission_paused";
        paused_state |= v["type"] == "mission" && v["state"] == "paused";
    }
    // A page that connects now gets the mission's history with its snapshot (regression: a
    // page opened mid-mission had an empty events panel), oldest first.
    let (mut late, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws"))
        .await
        .unwrap();
    assert_eq!(next_json(&mut late).await["type"], "hello");
    let snap = next_json(&mut late).await;
    assert_eq!(snap["type"], "snapshot");
    let kinds: Vec<&str> = snap["events"]
        .as_array()
        .expect("the snapshot's events")
        .iter()
        .filter_map(|e| e["kind"].as_str())
        .collect();
    assert_eq!(kinds.first(), Some(&"mission_started"), "{kinds:?}");
    assert!(kinds.contains(&"mission_paused"), "{kinds:?}");
    drop(late);
    ws.send(WsMessage::Text(r#"{"type":"ping"}"#.into()))
        .await
        .unwrap();
    while next_json(&mut ws).await["type"] != "pong" {}
    // Shutdown closes the stream.
    server.stop();
    let closed = tokio::time::timeout(SILENCE_PATIENCE, async {
        while let Some(Ok(m)) = ws.next().await {
            if matches!(m, WsMessage::Close(_)) {
                break;
            }
        }
    })
    .await;
    assert!(closed.is_ok(), "the stream closes on shutdown");
}

/// A client that stops reading neither stalls the mission nor is queued without bound: when
/// it reads again it is told it fell behind and gets a fresh snapshot.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stalled_client_does_not_stall_the_mission_and_resyncs() {
    let mut cfg = config(Speed::Max);
    cfg.client_queue = 16;
    let mut server = Server::start(cfg, None).unwrap();
    let addr = spawn_socket(&server).await;
    // A tiny receive window, so that the server's sends back up quickly.
    let socket = tokio::net::TcpSocket::new_v4().unwrap();
    socket.set_recv_buffer_size(4096).unwrap();
    let stream = socket.connect(addr).await.unwrap();
    let (mut ws, _) = tokio_tungstenite::client_async(
        format!("ws://{addr}/ws"),
        tokio_tungstenite::MaybeTlsStream::Plain(stream),
    )
    .await
    .unwrap();
    assert_eq!(next_json(&mut ws).await["type"], "hello");
    call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "office", "speed": "max"}"#),
    )
    .await;
    // Stop reading while the mission runs as fast as it can: for at least 3 s (dozens of
    // publications against a queue of 16), and until the mission has run 100 simulated
    // seconds past the stalled client. How fast it gets there is the machine's business; a
    // mission that waited on the client would not get there at all.
    let t0 = sim_time_s(&server).await;
    let stalled_at = Instant::now();
    tokio::time::sleep(Duration::from_secs(3)).await;
    let t1 = wait_for_sim_time(
        &server,
        t0 + 100.0,
        "the mission to run on past a stalled client",
    )
    .await;
    eprintln!(
        "stalled client: the mission ran {t0:.1} -> {t1:.1} s in {:.1} s of wall time",
        stalled_at.elapsed().as_secs_f64()
    );
    // Read again: within a bounded number of messages, a resync and a fresh snapshot.
    let (mut resync, mut snapshot_after) = (false, false);
    for _ in 0..5000 {
        if let WsMessage::Text(t) = next_message(&mut ws).await {
            let v: Value = serde_json::from_str(t.as_str()).unwrap();
            resync |= v["type"] == "event" && v["kind"] == "resync";
            if resync && v["type"] == "snapshot" {
                snapshot_after = true;
                break;
            }
        }
    }
    assert!(
        resync && snapshot_after,
        "resync {resync}, snapshot {snapshot_after}"
    );
    server.stop();
}

/// The emergency stop on the simulator: engaged with or without a mission, it holds the robot
/// (mission time stops), refuses starts and resumes, and only an explicit release lifts it;
/// the mission is then paused, not driving.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_emergency_stop_holds_until_released() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    let (s, v, _) = call(&server, "POST", "/api/mission/estop", None).await;
    assert_eq!(
        (s, v["estop"].as_bool(), v["state"].as_str()),
        (StatusCode::OK, Some(true), Some("idle"))
    );
    assert_error(
        &call(&server, "POST", "/api/mission/start", None).await,
        StatusCode::CONFLICT,
        "emergency stop is engaged",
    );
    let (s, v, _) = call(&server, "POST", "/api/mission/release", None).await;
    assert_eq!((s, v["estop"].as_bool()), (StatusCode::OK, Some(false)));
    assert_eq!(v["state"], "idle");
    assert_error(
        &call(&server, "POST", "/api/mission/release", None).await,
        StatusCode::CONFLICT,
        "not engaged",
    );

    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "office"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let (_, v, _) = call(&server, "POST", "/api/mission/estop", None).await;
    assert_eq!(v["state"], "estopped", "{v}");
    // A second press is harmless.
    let (s, _, _) = call(&server, "POST", "/api/mission/estop", None).await;
    assert_eq!(s, StatusCode::OK);
    let t0 = v["figures"]["sim_time_s"].as_f64().unwrap();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let (_, v, _) = call(&server, "GET", "/api/mission", None).await;
    assert_eq!(
        v["figures"]["sim_time_s"].as_f64().unwrap(),
        t0,
        "the simulator stepped while e-stopped"
    );
    for path in ["/api/mission/resume", "/api/mission/start"] {
        let (s, _, _) = call(&server, "POST", path, None).await;
        assert_eq!(s, StatusCode::CONFLICT, "{path}");
    }
    // Pause and stop still work while held; pause first, then release keeps it paused.
    let (_, v, _) = call(&server, "POST", "/api/mission/release", None).await;
    assert_eq!(
        (v["state"].as_str(), v["estop"].as_bool()),
        (Some("paused"), Some(false))
    );
    let (_, v, _) = call(&server, "POST", "/api/mission/resume", None).await;
    assert_eq!(v["state"], "exploring", "{v}");
    wait_for_sim_time(&server, t0, "mission time to run again after the resume").await;
    server.stop();
}

/// The mission's simulated time, from its last publication.
pub(crate) async fn sim_time_s(server: &Server) -> f64 {
    let (_, v, _) = call(server, "GET", "/api/mission", None).await;
    v["figures"]["sim_time_s"]
        .as_f64()
        .unwrap_or_else(|| panic!("no sim_time_s in {v}"))
}

/// Polls until the mission's simulated time is past `above_s`; returns it. Panics, naming
/// `what`, if it is not after [`PATIENCE`] of wall time: the mission has stopped running.
pub(crate) async fn wait_for_sim_time(server: &Server, above_s: f64, what: &str) -> f64 {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let t = sim_time_s(server).await;
        if t > above_s {
            return t;
        }
        assert!(
            Instant::now() < deadline,
            "timed out after {PATIENCE:?} waiting for {what}: mission time {t} s, not past {above_s} s"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}
