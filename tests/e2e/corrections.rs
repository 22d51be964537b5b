//! The operator's corrections of the map through the REST API, on a simulated mission
//! (pacom, recorded, behind a token): objects deleted, confirmed and relabelled, rooms named,
//! merged and split; each in the map export, the corrections list, the stream's events as the
//! operator's and the mission log's `/events`; the errors (400 naming the field, 404, 409,
//! 422, 401).

use std::time::{Duration, Instant};

use axum::http::StatusCode;
use base64::Engine as _;
use serde_json::Value;
use server::serve::speed::Speed;

use crate::server::{assert_error, call, call_with};
use crate::support::{temp_dir, PATIENCE};

const TOKEN: &str = "a-long-enough-test-token";
const AUTH: [(&str, &str); 1] = [("authorization", "Bearer a-long-enough-test-token")];

/// pacom.json: the start room around (2, 2), its door at x = 3.5 onto the corridor along
/// y = 0.5-2.5.
const START_ROOM: [f64; 2] = [2.0, 2.0];
const CORRIDOR_WEST: [f64; 2] = [5.0, 1.5];
const CORRIDOR_EAST: [f64; 2] = [8.5, 1.5];
/// Across the corridor from wall to wall at x = 7 m.
const SPLIT: ([f64; 2], [f64; 2]) = ([7.0, 0.2], [7.0, 2.8]);

/// The room id at a point of the export (its base64 labels over the grid), 0 for none.
fn room_at(map: &Value, p: [f64; 2]) -> u16 {
    let g = &map["grid"];
    let (res, w, h) = (
        g["resolution_m"].as_f64().unwrap(),
        g["width"].as_u64().unwrap() as i64,
        g["height"].as_u64().unwrap() as i64,
    );
    let origin = [
        g["origin_m"][0].as_f64().unwrap(),
        g["origin_m"][1].as_f64().unwrap(),
    ];
    let labels = base64::engine::general_purpose::STANDARD
        .decode(map["rooms"]["labels"].as_str().unwrap())
        .unwrap();
    let (i, j) = (
        ((p[0] - origin[0]) / res).floor() as i64,
        ((p[1] - origin[1]) / res).floor() as i64,
    );
    if i < 0 || j < 0 || i >= w || j >= h {
        return 0;
    }
    let k = 2 * (j * w + i) as usize;
    u16::from_le_bytes([labels[k], labels[k + 1]])
}

fn room(map: &Value, id: u16) -> Option<&Value> {
    map["rooms"]["rooms"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["id"].as_u64() == Some(u64::from(id)))
}

fn objects(map: &Value) -> &Vec<Value> {
    map["objects"].as_array().unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_operator_corrects_objects_and_rooms_through_the_api() {
    let dir = temp_dir("corrections");
    let mut cfg = crate::server::config(Speed::Factor(30.0));
    cfg.record_dir = Some(dir.clone());
    cfg.token = Some(TOKEN.into());
    let mut server = server::serve::Server::start(cfg, None).unwrap();
    let send = |method: &'static str, uri: String, body: Option<String>| {
        let server = &server;
        async move { call_with(server, method, &uri, body.as_deref(), &AUTH).await }
    };
    let map = || async { send("GET", "/api/map".into(), None).await.1 };

    // No mission: 409, and nothing without the token.
    for (method, uri, body) in [
        ("DELETE", "/api/objects/1", None),
        ("PUT", "/api/rooms/1/name", Some(r#"{"name": "x"}"#)),
        ("POST", "/api/rooms/merge", Some(r#"{"a": 1, "b": 2}"#)),
    ] {
        let got = send(method, uri.into(), body.map(str::to_owned)).await;
        assert_error(&got, StatusCode::CONFLICT, "no mission");
    }
    let (s, _, _) = call(&server, "DELETE", "/api/objects/1", None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);

    let (s, _, _) = send(
        "POST",
        "/api/mission/start".into(),
        Some(r#"{"world": "pacom", "seed": 1}"#.into()),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    // Until the corridor is mapped past the split line, in rooms, and objects are found.
    let deadline = Instant::now() + PATIENCE;
    let mut before = loop {
        let m = map().await;
        let ids = [START_ROOM, CORRIDOR_WEST, CORRIDOR_EAST].map(|p| room_at(&m, p));
        if objects(&m).len() >= 2 && ids.iter().all(|&id| id != 0) && ids[0] != ids[1] {
            break m;
        }
        assert!(
            Instant::now() < deadline,
            "pacom's corridor not mapped in time"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    // Paused, the map holds still while the operator corrects it (corrections are taken
    // running, paused or ended alike).
    assert_eq!(
        send("POST", "/api/mission/pause".into(), None).await.0,
        StatusCode::OK
    );
    tokio::time::sleep(Duration::from_millis(300)).await;
    before = {
        let m = map().await;
        assert!(objects(&m).len() >= objects(&before).len());
        m
    };

    // ---- objects ----
    let (a, b) = (&objects(&before)[0], &objects(&before)[1]);
    let (a_id, b_id) = (a["id"].as_u64().unwrap(), b["id"].as_u64().unwrap());
    let (s, deleted, _) = send("DELETE", format!("/api/objects/{a_id}"), None).await;
    assert_eq!(s, StatusCode::OK, "{deleted}");
    assert_eq!(deleted["kind"], "object_deleted");
    assert_eq!(
        (deleted["id"].as_u64(), &deleted["label"]),
        (Some(a_id), &a["label"])
    );
    let (s, confirmed, _) = send("POST", format!("/api/objects/{b_id}/confirm"), None).await;
    assert_eq!(s, StatusCode::OK, "{confirmed}");
    assert_eq!(confirmed["kind"], "object_confirmed");
    let (s, relabelled, _) = send(
        "PUT",
        format!("/api/objects/{b_id}/label"),
        Some(r#"{"label": " armchair "}"#.into()),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{relabelled}");
    assert_eq!(
        (&relabelled["kind"], &relabelled["from"], &relabelled["to"]),
        (&"object_relabelled".into(), &b["label"], &"armchair".into())
    );
    let after = map().await;
    assert!(
        objects(&after)
            .iter()
            .all(|o| o["id"].as_u64() != Some(a_id)),
        "deleted"
    );
    let b_now = objects(&after)
        .iter()
        .find(|o| o["id"].as_u64() == Some(b_id))
        .expect("the relabelled object");
    assert_eq!(b_now["label"], "armchair");
    assert_eq!(b_now["confirmed"], true);
    assert_eq!(b_now["existence_probability"], 1.0);
    assert_eq!(
        (&b_now["mean"], &b_now["ellipse"]),
        (&b["mean"], &b["ellipse"]),
        "it keeps its ellipse"
    );
    // Errors name the field; unknown objects are 404.
    assert_error(
        &send("DELETE", format!("/api/objects/{a_id}"), None).await,
        StatusCode::NOT_FOUND,
        &format!("no object {a_id}"),
    );
    assert_error(
        &send("POST", "/api/objects/abc/confirm".into(), None).await,
        StatusCode::BAD_REQUEST,
        "id: \"abc\"",
    );
    for (body, needle) in [
        ("{}", "label is required"),
        (r#"{"label": "   "}"#, "label: must not be empty"),
        (r#"{"label": "a", "colour": 1}"#, "unknown field"),
    ] {
        let got = send(
            "PUT",
            format!("/api/objects/{b_id}/label"),
            Some(body.into()),
        )
        .await;
        assert_error(&got, StatusCode::BAD_REQUEST, needle);
    }
    let long = format!(r#"{{"label": "{}"}}"#, "x".repeat(65));
    assert_error(
        &send("PUT", format!("/api/objects/{b_id}/label"), Some(long)).await,
        StatusCode::BAD_REQUEST,
        "label: 65 characters, at most 64",
    );

    // ---- rooms ----
    let start = room_at(&before, START_ROOM);
    let (s, named, _) = send(
        "PUT",
        format!("/api/rooms/{start}/name"),
        Some(r#"{"name": "Dock"}"#.into()),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{named}");
    assert_eq!(
        (&named["kind"], &named["name"]),
        (&"room_renamed".into(), &"Dock".into())
    );
    // The rename has the paused map segmented again (regression: the count below was taken
    // from the rooms as they were before the pause, which a later segmentation of the paused
    // map could change, and the test failed under load).
    let deadline = Instant::now() + PATIENCE;
    let renamed_map = loop {
        let m = map().await;
        let named_now = room(&m, room_at(&m, START_ROOM)).is_some_and(|r| r["name"] == "Dock");
        if named_now {
            break m;
        }
        assert!(Instant::now() < deadline, "the name never showed");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    let (start, corridor) = (
        room_at(&renamed_map, START_ROOM),
        room_at(&renamed_map, CORRIDOR_WEST),
    );
    let (s, merged, _) = send(
        "POST",
        "/api/rooms/merge".into(),
        Some(format!(r#"{{"a": {start}, "b": {corridor}}}"#)),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{merged}");
    // The rooms are segmented again with the corrections: one room from the dock to the
    // corridor, named.
    let rooms_before = renamed_map["rooms"]["rooms"].as_array().unwrap().len();
    let deadline = Instant::now() + PATIENCE;
    let merged_map = loop {
        let m = map().await;
        let id = room_at(&m, START_ROOM);
        if id != 0 && id == room_at(&m, CORRIDOR_WEST) {
            break m;
        }
        assert!(Instant::now() < deadline, "the merge never showed");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    let dock = room(&merged_map, room_at(&merged_map, START_ROOM)).unwrap();
    assert_eq!(dock["name"], "Dock", "{dock}");
    assert_eq!(
        merged_map["rooms"]["rooms"].as_array().unwrap().len(),
        rooms_before - 1
    );

    // The corridor cut at x = 7 m: west of it the dock, east of it a room of its own.
    let (from, to) = SPLIT;
    let target = room_at(&merged_map, CORRIDOR_EAST);
    let body = format!(
        r#"{{"from": [{}, {}], "to": [{}, {}]}}"#,
        from[0], from[1], to[0], to[1]
    );
    let (s, split, _) = send("POST", format!("/api/rooms/{target}/split"), Some(body)).await;
    assert_eq!(s, StatusCode::OK, "{split}");
    assert_eq!(split["kind"], "room_split");
    let deadline = Instant::now() + PATIENCE;
    let split_map = loop {
        let m = map().await;
        let (w, e) = (room_at(&m, [6.5, 1.5]), room_at(&m, [7.5, 1.5]));
        if w != 0 && e != 0 && w != e {
            break m;
        }
        assert!(Instant::now() < deadline, "the split never showed");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    let west = room(&split_map, room_at(&split_map, START_ROOM)).unwrap();
    assert_eq!(west["name"], "Dock");
    assert_eq!(
        room_at(&split_map, START_ROOM),
        room_at(&split_map, [6.5, 1.5])
    );

    let id_now = room_at(&split_map, START_ROOM);
    for (method, uri, body, status, needle) in [
        (
            "PUT",
            "/api/rooms/999/name".to_string(),
            r#"{"name": "x"}"#.to_string(),
            StatusCode::NOT_FOUND,
            "no room 999",
        ),
        (
            "PUT",
            format!("/api/rooms/{id_now}/name"),
            r#"{"name": ""}"#.into(),
            StatusCode::BAD_REQUEST,
            "name: must not be empty",
        ),
        (
            "PUT",
            "/api/rooms/0/name".into(),
            r#"{"name": "x"}"#.into(),
            StatusCode::BAD_REQUEST,
            "id: \"0\"",
        ),
        (
            "POST",
            "/api/rooms/merge".into(),
            r#"{"a": 1}"#.into(),
            StatusCode::BAD_REQUEST,
            "b is required",
        ),
        (
            "POST",
            "/api/rooms/merge".into(),
            format!(r#"{{"a": {id_now}, "b": {id_now}}}"#),
            StatusCode::UNPROCESSABLE_ENTITY,
            "one room already",
        ),
        (
            "POST",
            format!("/api/rooms/{id_now}/split"),
            r#"{"from": [1e6, 0], "to": [1, 1]}"#.into(),
            StatusCode::BAD_REQUEST,
            "from: (1000000, 0)",
        ),
        (
            "POST",
            format!("/api/rooms/{id_now}/split"),
            r#"{"from": [1.5, 1.5], "to": [2.5, 1.5]}"#.into(),
            StatusCode::UNPROCESSABLE_ENTITY,
            "does not cut",
        ),
        (
            "POST",
            format!("/api/rooms/{id_now}/split"),
            r#"{"to": [2.5, 1.5]}"#.into(),
            StatusCode::BAD_REQUEST,
            "from is required",
        ),
    ] {
        let got = send(method, uri.clone(), Some(body)).await;
        assert_error(&got, status, needle);
    }

    // The record: the corrections list and the export, in order, all six.
    let kinds = [
        "object_deleted",
        "object_confirmed",
        "object_relabelled",
        "room_renamed",
        "rooms_merged",
        "room_split",
    ];
    let (s, list, _) = send("GET", "/api/corrections".into(), None).await;
    assert_eq!(s, StatusCode::OK);
    let listed: Vec<&str> = list["corrections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    assert_eq!(listed, kinds);
    let exported: Vec<&str> = split_map["corrections"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["kind"].as_str().unwrap())
        .collect();
    assert_eq!(exported, kinds);

    // The stream's events: the operator's, with their source.
    let addr = crate::server::spawn_socket(&server).await;
    let (mut ws, _) = tokio_tungstenite::connect_async(format!("ws://{addr}/ws?token={TOKEN}"))
        .await
        .unwrap();
    let snapshot = loop {
        let m = crate::server::next_json(&mut ws).await;
        if m["type"] == "snapshot" {
            break m;
        }
    };
    let operator: Vec<&str> = snapshot["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| kinds.contains(&e["kind"].as_str().unwrap_or("")))
        .map(|e| {
            assert_eq!(e["source"], "operator", "{e}");
            assert!(
                e["message"].as_str().unwrap().starts_with("operator: "),
                "{e}"
            );
            e["kind"].as_str().unwrap()
        })
        .collect();
    assert_eq!(operator, kinds);
    // The PNG shows the name (snapshot/scene.rs is unit-tested for the text): it renders.
    let (s, _, png) = send("GET", "/api/map.png?layers=occupancy,rooms".into(), None).await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");

    // The mission log's /events channel has each as the operator's line.
    assert_eq!(
        send("POST", "/api/mission/stop".into(), None).await.0,
        StatusCode::OK
    );
    let deadline = Instant::now() + PATIENCE;
    let name = loop {
        let (_, listing, _) = send("GET", "/api/recordings".into(), None).await;
        if listing["recordings"][0]["complete"] == true {
            break listing["recordings"][0]["name"]
                .as_str()
                .unwrap()
                .to_string();
        }
        assert!(Instant::now() < deadline, "{listing}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let bytes = std::fs::read(dir.join(&name)).unwrap();
    let logged: Vec<(String, String)> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/events")
        .map(|m| {
            let log =
                <foxglove::schemas::Log as foxglove::Decode>::decode(m.data.as_ref()).unwrap();
            (log.name, log.message)
        })
        .filter(|(_, message)| message.starts_with("operator: "))
        .collect();
    for kind in kinds {
        let name = format!("mission-control/{kind}");
        assert!(logged.iter().any(|(n, _)| *n == name), "{name}: {logged:?}");
    }
    server.stop();
    // Each correction is in the log as the operator's input, and the mission replays
    // identically with them made at their frames.
    let inputs = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/engine/operator")
        .count();
    assert_eq!(inputs, kinds.len());
    let o = crate::cli::mission_control(&["replay", dir.join(&name).to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        crate::cli::stderr_of(&o)
    );
}
