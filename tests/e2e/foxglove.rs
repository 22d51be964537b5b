//! The Foxglove live view, through a test client that speaks the Foxglove WebSocket protocol
//! (its JSON ops and binary frames over tokio-tungstenite) and decodes the schemas with prost:
//! the map, objects and pose channels against `/api/map`, the services against the REST
//! commands, and the command line's loopback rule.

use std::collections::HashMap;
use std::net::SocketAddr;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use base64::Engine as _;
use futures_util::{SinkExt, StreamExt};
use prost::Message as _;
use serde_json::{json, Value};
use server::foxglove::{FoxgloveOptions, TOPICS};
use server::serve::speed::Speed;
use server::serve::Server;
use tokio::net::TcpStream;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::Message as WsMessage;
use tokio_tungstenite::{MaybeTlsStream, WebSocketStream};

use ::foxglove::schemas::{Grid, PoseInFrame, SceneUpdate};

use crate::server::{call, config};
use crate::support::PATIENCE;

/// A Foxglove client: what the server advertised, by topic and by service name.
struct Client {
    ws: WebSocketStream<MaybeTlsStream<TcpStream>>,
    channels: HashMap<String, (u64, String)>,
    services: HashMap<String, u64>,
    /// Subscription id → topic.
    subscriptions: HashMap<u32, String>,
    /// Messages read while waiting for another topic's (topic, log time, payload), oldest
    /// first: a republished snapshot comes in the telemetry's order, not the test's.
    unread: std::collections::VecDeque<(String, u64, Vec<u8>)>,
    next_call: u32,
}

/// Messages kept for later at most; older ones go.
const MAX_UNREAD: usize = 10_000;

impl Client {
    /// Connects with the SDK's subprotocol and reads the advertisements (every channel of
    /// [`TOPICS`] and the services).
    async fn connect(addr: SocketAddr) -> Client {
        Self::connect_with(addr, None).await
    }

    /// With `recv_buffer_bytes`, the socket's receive buffer is that small, so that a client
    /// that stops reading pushes back on the server at once.
    async fn connect_with(addr: SocketAddr, recv_buffer_bytes: Option<u32>) -> Client {
        let mut request = format!("ws://{addr}/").into_client_request().unwrap();
        request
            .headers_mut()
            .insert("sec-websocket-protocol", "foxglove.sdk.v1".parse().unwrap());
        let socket = tokio::net::TcpSocket::new_v4().unwrap();
        if let Some(bytes) = recv_buffer_bytes {
            socket.set_recv_buffer_size(bytes).unwrap();
        }
        let stream = socket.connect(addr).await.unwrap();
        let (ws, response) =
            tokio_tungstenite::client_async(request, MaybeTlsStream::Plain(stream))
                .await
                .unwrap();
        assert_eq!(
            response.headers()["sec-websocket-protocol"],
            "foxglove.sdk.v1"
        );
        let mut client = Client {
            ws,
            channels: HashMap::new(),
            services: HashMap::new(),
            subscriptions: HashMap::new(),
            unread: std::collections::VecDeque::new(),
            next_call: 1,
        };
        let deadline = Instant::now() + PATIENCE;
        let mut seen_services = false;
        while client.channels.len() < TOPICS.len() || !seen_services {
            assert!(
                Instant::now() < deadline,
                "advertisements: {:?}",
                client.channels.keys()
            );
            let Some(text) = client.next_text().await else {
                continue;
            };
            let op: Value = serde_json::from_str(&text).unwrap();
            match op["op"].as_str() {
                Some("advertise") => {
                    for c in op["channels"].as_array().unwrap() {
                        client.channels.insert(
                            c["topic"].as_str().unwrap().to_string(),
                            (
                                c["id"].as_u64().unwrap(),
                                c["schemaName"].as_str().unwrap().to_string(),
                            ),
                        );
                    }
                }
                Some("advertiseServices") => {
                    seen_services = true;
                    for s in op["services"].as_array().unwrap() {
                        client.services.insert(
                            s["name"].as_str().unwrap().to_string(),
                            s["id"].as_u64().unwrap(),
                        );
                    }
                }
                _ => {}
            }
        }
        client
    }

    /// The next text message (None for a binary one).
    async fn next_text(&mut self) -> Option<String> {
        match self.next_frame().await {
            WsMessage::Text(t) => Some(t.to_string()),
            _ => None,
        }
    }

    async fn next_frame(&mut self) -> WsMessage {
        tokio::time::timeout(PATIENCE, self.ws.next())
            .await
            .expect("a message from the Foxglove server")
            .expect("the connection open")
            .expect("a frame")
    }

    async fn subscribe(&mut self, topics: &[&str]) {
        let mut subscriptions = Vec::new();
        for (i, topic) in topics.iter().enumerate() {
            let id = u32::try_from(i + 1).unwrap();
            let (channel, _) = self.channels[*topic];
            subscriptions.push(json!({ "id": id, "channelId": channel }));
            self.subscriptions.insert(id, topic.to_string());
        }
        let op = json!({ "op": "subscribe", "subscriptions": subscriptions });
        self.ws
            .send(WsMessage::Text(op.to_string().into()))
            .await
            .unwrap();
    }

    /// The payload of the next message on `topic` logged after `after_ns` (log time).
    async fn message(&mut self, topic: &str, after_ns: u64) -> Vec<u8> {
        let wanted = |t: &str, log_time: u64| t == topic && log_time > after_ns;
        if let Some(i) = self.unread.iter().position(|(t, l, _)| wanted(t, *l)) {
            if let Some((_, _, payload)) = self.unread.remove(i) {
                return payload;
            }
        }
        let deadline = Instant::now() + PATIENCE;
        loop {
            assert!(Instant::now() < deadline, "no message on {topic}");
            if let WsMessage::Binary(frame) = self.next_frame().await {
                // Message data: opcode 1, subscription id (u32), log time (u64), payload.
                if frame.first() != Some(&1) {
                    continue;
                }
                let id = u32::from_le_bytes(frame[1..5].try_into().unwrap());
                let log_time = u64::from_le_bytes(frame[5..13].try_into().unwrap());
                let Some(t) = self.subscriptions.get(&id).cloned() else {
                    continue;
                };
                if wanted(&t, log_time) {
                    return frame[13..].to_vec();
                }
                if self.unread.len() >= MAX_UNREAD {
                    self.unread.pop_front();
                }
                self.unread.push_back((t, log_time, frame[13..].to_vec()));
            }
        }
    }

    /// Calls a service with a JSON request: its JSON response, or the failure's message.
    async fn call(&mut self, service: &str, request: &str) -> Result<Value, String> {
        let service_id = u32::try_from(self.services[service]).unwrap();
        let call_id = self.next_call;
        self.next_call += 1;
        let mut frame = vec![2u8];
        frame.extend_from_slice(&service_id.to_le_bytes());
        frame.extend_from_slice(&call_id.to_le_bytes());
        frame.extend_from_slice(&4u32.to_le_bytes());
        frame.extend_from_slice(b"json");
        frame.extend_from_slice(request.as_bytes());
        self.ws.send(WsMessage::Binary(frame.into())).await.unwrap();
        let deadline = Instant::now() + PATIENCE;
        loop {
            assert!(Instant::now() < deadline, "no answer from {service}");
            match self.next_frame().await {
                WsMessage::Binary(f) if f.first() == Some(&3) => {
                    let id = u32::from_le_bytes(f[5..9].try_into().unwrap());
                    let encoding_len = u32::from_le_bytes(f[9..13].try_into().unwrap()) as usize;
                    if id == call_id {
                        assert_eq!(&f[13..13 + encoding_len], b"json");
                        return Ok(serde_json::from_slice(&f[13 + encoding_len..]).unwrap());
                    }
                }
                WsMessage::Text(t) => {
                    let op: Value = serde_json::from_str(&t).unwrap();
                    if op["op"] == "serviceCallFailure" && op["callId"] == call_id {
                        return Err(op["message"].as_str().unwrap().to_string());
                    }
                }
                _ => {}
            }
        }
    }
}

fn loopback_any_port() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

async fn mission_state(server: &Server) -> Value {
    call(server, "GET", "/api/mission", None).await.1
}

/// The live view of `server` on a free loopback port, on a context of its own.
async fn start_view(server: &Server, moving_commands: bool) -> server::foxglove::FoxgloveView {
    let options = FoxgloveOptions {
        addr: loopback_any_port(),
        moving_commands,
    };
    server::foxglove::start(&server.state, options, ::foxglove::Context::new())
        .await
        .unwrap()
}

/// A mission run until it has objects, then paused: the map, objects and pose a Foxglove
/// client reads are `/api/map`'s, cell for cell and ellipse for ellipse.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foxglove_channels_match_the_rest_map() {
    let mut server = Server::start(config(Speed::Factor(40.0)), None).unwrap();
    let view = start_view(&server, false).await;
    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"seed": 3}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let deadline = Instant::now() + PATIENCE;
    while mission_state(&server).await["figures"]["objects"].as_u64() < Some(2) {
        assert!(Instant::now() < deadline, "no objects found");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let (s, _, _) = call(&server, "POST", "/api/mission/pause", None).await;
    assert_eq!(s, StatusCode::OK);
    // The last publication before the pause settles; /api/map is built from it.
    tokio::time::sleep(Duration::from_millis(400)).await;
    let (s, map, _) = call(&server, "GET", "/api/map", None).await;
    assert_eq!(s, StatusCode::OK);

    let mut client = Client::connect(view.local_addr).await;
    for (topic, schema) in TOPICS {
        assert_eq!(client.channels[*topic].1, *schema, "{topic}");
    }
    client
        .subscribe(&["/map", "/objects", "/robot/pose", "/operator"])
        .await;
    // Home (the start pose) on /operator, where the page draws it.
    let marks = SceneUpdate::decode(client.message("/operator", 0).await.as_slice()).unwrap();
    let entity = &marks.entities[0];
    assert_eq!(entity.arrows.len(), 1, "{entity:?}");
    assert!(entity.texts.iter().any(|t| t.text == "home"), "{entity:?}");
    let grid = Grid::decode(client.message("/map", 0).await.as_slice()).unwrap();
    let g = &map["grid"];
    let cells = base64::engine::general_purpose::STANDARD
        .decode(g["occupancy"].as_str().unwrap())
        .unwrap();
    assert_eq!(grid.column_count as u64, g["width"].as_u64().unwrap());
    assert_eq!(
        grid.cell_size.unwrap().x,
        g["resolution_m"].as_f64().unwrap()
    );
    let origin = grid.pose.unwrap().position.unwrap();
    assert_eq!(
        [origin.x, origin.y],
        [
            g["origin_m"][0].as_f64().unwrap(),
            g["origin_m"][1].as_f64().unwrap()
        ]
    );
    assert_eq!(grid.fields[0].name, "occupancy");
    assert_eq!(
        server::foxglove::grid::layer_values(&grid),
        cells,
        "the same cells in the same order"
    );

    let objects = SceneUpdate::decode(client.message("/objects", 0).await.as_slice()).unwrap();
    let expected = map["objects"].as_array().unwrap();
    assert!(expected.len() >= 2);
    assert_eq!(objects.entities.len(), expected.len());
    for o in expected {
        let id = format!("object/{}", o["id"]);
        let entity = objects
            .entities
            .iter()
            .find(|e| e.id == id)
            .unwrap_or_else(|| panic!("no entity {id}"));
        let disc = &entity.cylinders[0];
        let size = disc.size.unwrap();
        let e = &o["ellipse"];
        let close = |a: f64, b: &Value| (a - b.as_f64().unwrap()).abs() < 1e-9;
        assert!(close(
            size.x,
            &json!(2.0 * e["semi_major_m"].as_f64().unwrap())
        ));
        assert!(close(
            size.y,
            &json!(2.0 * e["semi_minor_m"].as_f64().unwrap())
        ));
        let pose = disc.pose.unwrap();
        let p = pose.position.unwrap();
        assert!(close(p.x, &e["center"][0]) && close(p.y, &e["center"][1]));
        let q = pose.orientation.unwrap();
        let yaw = 2.0 * q.z.atan2(q.w);
        assert!((yaw - e["angle_rad"].as_f64().unwrap()).abs() < 1e-9);
        assert!(entity.texts[0].text.contains(o["label"].as_str().unwrap()));
    }

    let pose = PoseInFrame::decode(client.message("/robot/pose", 0).await.as_slice()).unwrap();
    assert_eq!(pose.frame_id, "map");
    let p = pose.pose.unwrap().position.unwrap();
    let last = map["trajectory"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    let d = (p.x - last["x"].as_f64().unwrap()).hypot(p.y - last["y"].as_f64().unwrap());
    assert!(
        d < 0.5,
        "the pose {p:?} is {d} m from the trajectory's end {last}"
    );

    view.stop().await;
    server.stop();
}

/// Pause, a refused stop, the e-stop through Foxglove: the mission's status changes as the
/// REST commands change it, with the same checks; the moving commands only when asked for.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foxglove_services_command_the_mission_like_rest() {
    let mut server = Server::start(config(Speed::Factor(5.0)), None).unwrap();
    let stopping = start_view(&server, false).await;
    let moving = start_view(&server, true).await;
    let mut client = Client::connect(stopping.local_addr).await;
    let mut names: Vec<_> = client.services.keys().cloned().collect();
    names.sort();
    assert_eq!(names, ["/mission/estop", "/mission/pause", "/mission/stop"]);
    let mut operator = Client::connect(moving.local_addr).await;
    assert_eq!(operator.services.len(), 6);

    // No mission yet: refused as REST refuses it.
    let refused = client.call("/mission/pause", "{}").await.unwrap_err();
    assert!(refused.starts_with("409"), "{refused}");
    let bad = operator
        .call("/mission/start", r#"{"world": "atlantis"}"#)
        .await
        .unwrap_err();
    assert!(bad.contains("unknown world \"atlantis\""), "{bad}");
    let started = operator
        .call("/mission/start", r#"{"seed": 2}"#)
        .await
        .unwrap();
    assert_eq!(started["state"], "exploring");
    assert_eq!(
        started["mission_id"],
        mission_state(&server).await["mission_id"]
    );

    crate::server::wait_for_sim_time(&server, 1.0, "the mission started through Foxglove").await;
    let paused = client.call("/mission/pause", "").await.unwrap();
    assert_eq!(paused["state"], "paused");
    assert_eq!(mission_state(&server).await["state"], "paused");
    let estop = client.call("/mission/estop", "").await.unwrap();
    assert_eq!(estop["estop"], true);
    assert!(server.state.estop.is_engaged());
    assert_eq!(mission_state(&server).await["estop"], true);
    // Engaged: resuming is refused, over Foxglove as over REST.
    let refused = operator.call("/mission/resume", "").await.unwrap_err();
    assert!(refused.starts_with("409"), "{refused}");

    stopping.stop().await;
    moving.stop().await;
    server.stop();
}

/// `serve` prints the Foxglove address second and serves every channel there; off loopback
/// it refuses to serve Foxglove without `--foxglove-remote`, token or not.
#[test]
fn serve_runs_foxglove_on_loopback_and_refuses_it_off_loopback() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let bin = env!("CARGO_BIN_EXE_mission-control");
    let token = "f00dcafe1234beef5678";
    let refused = Command::new(bin)
        .args(["serve", "--idle", "--addr", "0.0.0.0:0", "--token", token])
        .args(["--foxglove-addr", "0.0.0.0:0"])
        .output()
        .unwrap();
    assert_eq!(refused.status.code(), Some(2));
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("--foxglove-remote"), "{err}");

    let mut child = Command::new(bin)
        .args(["serve", "--idle", "--addr", "127.0.0.1:0"])
        .args(["--foxglove-addr", "127.0.0.1:0"])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let first = lines.next().unwrap().unwrap();
    assert!(first.starts_with("listening on http://"), "{first}");
    let second = lines.next().unwrap().unwrap();
    let addr: SocketAddr = second
        .strip_prefix("foxglove on ws://")
        .unwrap_or_else(|| panic!("{second}"))
        .parse()
        .unwrap();
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let client = runtime.block_on(Client::connect(addr));
    assert_eq!(client.services.len(), 3);
    let _ = child.kill();
    let _ = child.wait();
}

/// Foxglove clients that subscribe to every channel and never read hold neither the mission
/// nor the emergency stop: the mission keeps its pace, and an e-stop (over REST, then over
/// Foxglove from another client) reaches the simulated robot at once.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foxglove_clients_that_never_read_hold_nothing() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    let view = start_view(&server, false).await;
    let (s, _, _) = call(&server, "POST", "/api/mission/start", None).await;
    assert_eq!(s, StatusCode::OK);
    let all: Vec<&str> = TOPICS.iter().map(|(t, _)| *t).collect();
    let mut stalled = Vec::new();
    for _ in 0..8 {
        let mut client = Client::connect_with(view.local_addr, Some(4096)).await;
        client.subscribe(&all).await;
        stalled.push(client);
    }
    let t0 = crate::server::sim_time_s(&server).await;
    tokio::time::sleep(Duration::from_secs(3)).await;
    let t1 = crate::server::sim_time_s(&server).await;
    // 20x for 3 s is 60 s of mission; a tenth of it is slack for a loaded machine.
    assert!(t1 - t0 > 6.0, "the mission crawled: {t0} s → {t1} s");

    let (s, status, _) = call(&server, "POST", "/api/mission/estop", None).await;
    assert_eq!((s, &status["estop"]), (StatusCode::OK, &json!(true)));
    let deadline = Instant::now() + PATIENCE;
    let delivered_ms = loop {
        if let Some(ms) = mission_state(&server).await["estop_delivery_ms"].as_f64() {
            break ms;
        }
        assert!(
            Instant::now() < deadline,
            "the e-stop never reached the robot"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    assert!(
        delivered_ms < 500.0,
        "{delivered_ms} ms from press to robot"
    );
    let (s, _, _) = call(&server, "POST", "/api/mission/release", None).await;
    assert_eq!(s, StatusCode::OK);
    let mut operator = Client::connect(view.local_addr).await;
    let estop = operator.call("/mission/estop", "{}").await.unwrap();
    assert_eq!(estop["estop"], true);
    assert!(server.state.estop.is_engaged());
    drop(stalled);
    view.stop().await;
    server.stop();
}
