//! The server under attack and load (docs/security.md): DNS rebinding, floods of polling
//! GETs, half-sent requests, idle connections and clients that never read, against a real
//! socket. Each flood checks that the mission keeps stepping (simulated time against a quiet
//! window of the same test, a ratio a loaded machine cannot break) and that the emergency
//! stop still gets through and reaches the simulated robot. The figures for the README come
//! from `cargo run --release -p server --example bench_floods`.

use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Duration;

use serde_json::Value;
use server::serve::listener::ConnectionLimits;
use server::serve::speed::Speed;
use server::serve::{ServeConfig, Server};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

use crate::server::config;

/// A server on a real socket, with the real accept loop and its limits.
pub(crate) async fn serve(cfg: ServeConfig) -> (Server, SocketAddr) {
    let server = Server::start(cfg, None).unwrap();
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
    let addr = listener.local_addr().unwrap();
    let state = server.state.clone();
    tokio::spawn(server::serve::run::serve_until(
        listener,
        state,
        std::future::pending(),
    ));
    (server, addr)
}

/// One request on its own connection; the status and the body (JSON when it is JSON).
pub(crate) async fn request(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
    body: &str,
) -> (u16, Value) {
    let mut s = TcpStream::connect(addr).await.unwrap();
    let mut text = format!(
        "{method} {path} HTTP/1.1\r\nConnection: close\r\nContent-Length: {}\r\n",
        body.len()
    );
    if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
        text.push_str(&format!("Host: {addr}\r\n"));
    }
    for (k, v) in headers {
        text.push_str(&format!("{k}: {v}\r\n"));
    }
    text.push_str("\r\n");
    text.push_str(body);
    s.write_all(text.as_bytes()).await.unwrap();
    let mut reply = Vec::new();
    tokio::time::timeout(Duration::from_secs(60), s.read_to_end(&mut reply))
        .await
        .expect("an answer within 60 s")
        .unwrap();
    parse_reply(&reply)
}

fn parse_reply(reply: &[u8]) -> (u16, Value) {
    let text = String::from_utf8_lossy(reply);
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("not an HTTP reply: {text:?}"));
    let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    (status, serde_json::from_str(body).unwrap_or(Value::Null))
}

async fn status(addr: SocketAddr) -> Value {
    let (code, v) = request(addr, "GET", "/api/mission", &[], "").await;
    assert_eq!(code, 200, "{v}");
    v
}

async fn sim_time(addr: SocketAddr) -> f64 {
    status(addr).await["figures"]["sim_time_s"]
        .as_f64()
        .unwrap()
}

/// Simulated seconds the mission advances over `wall`.
async fn progress_over(addr: SocketAddr, wall: Duration) -> f64 {
    let t0 = sim_time(addr).await;
    tokio::time::sleep(wall).await;
    sim_time(addr).await - t0
}

/// A mission on a large built-in world at 100 times real time, or as fast as the machine
/// allows where that is less: at `max` a fast machine finished the office (about 1,200 s
/// simulated) in under 4 s, before the test's e-stop, and its resume found no mission; at
/// 100x it lasts at least 10 s anywhere.
async fn running(cfg: ServeConfig) -> (Server, SocketAddr) {
    let (server, addr) = serve(cfg).await;
    let (code, v) = request(
        addr,
        "POST",
        "/api/mission/start",
        &[("Content-Type", "application/json")],
        r#"{"world": "office", "speed": "100x"}"#,
    )
    .await;
    assert_eq!(code, 200, "{v}");
    (server, addr)
}

/// Presses the e-stop, checks the robot is held (simulated time stands still), and returns
/// the delay from the press to the stop reaching the simulated driver, ms. Then releases.
async fn estop_gets_through(addr: SocketAddr) -> f64 {
    let (code, v) = request(addr, "POST", "/api/mission/estop", &[], "").await;
    assert_eq!(code, 200, "{v}");
    assert_eq!(v["estop"], true, "{v}");
    let mut delivered = None;
    for _ in 0..600 {
        let s = status(addr).await;
        if let Some(ms) = s["estop_delivery_ms"].as_f64() {
            delivered = Some(ms);
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let delivered = delivered.expect("the stop reached the driver");
    let held = sim_time(addr).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert_eq!(
        sim_time(addr).await,
        held,
        "the robot moved while e-stopped"
    );
    let (code, v) = request(addr, "POST", "/api/mission/release", &[], "").await;
    assert_eq!(code, 200, "{v}");
    let (code, v) = request(addr, "POST", "/api/mission/resume", &[], "").await;
    assert_eq!(code, 200, "{v}");
    delivered
}

/// Regression: a web page whose name resolves to 127.0.0.1 (DNS rebinding) sent commands
/// to a tokenless server: Origin matched Host, and Host was never checked.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn dns_rebinding_pages_cannot_command_or_read() {
    let mut cfg = config(Speed::Factor(1.0));
    cfg.allowed_hosts = vec!["robot.lab.example".into()];
    let (mut server, addr) = serve(cfg).await;
    let port = addr.port();
    let evil_host = format!("rebind.evil.example:{port}");
    let evil_origin = format!("http://rebind.evil.example:{port}");
    let evil = [
        ("Host", evil_host.as_str()),
        ("Origin", evil_origin.as_str()),
        ("Content-Type", "text/plain"),
    ];
    for (method, path) in [
        ("POST", "/api/mission/stop"),
        ("POST", "/api/mission/start"),
        ("POST", "/api/mission/estop"),
        ("PATCH", "/api/mission"),
        ("GET", "/api/mission"),
        ("GET", "/api/map"),
        ("GET", "/"),
        ("GET", "/ws"),
    ] {
        let (code, v) = request(addr, method, path, &evil, "").await;
        assert_eq!(code, 421, "{method} {path}: {v}");
        assert!(
            v["error"].as_str().unwrap().contains("rebind.evil.example"),
            "{v}"
        );
    }
    // The WebSocket upgrade too.
    let url = format!("ws://127.0.0.1:{port}/ws");
    let mut ws_request =
        tokio_tungstenite::tungstenite::client::IntoClientRequest::into_client_request(url)
            .unwrap();
    ws_request
        .headers_mut()
        .insert("Host", evil_host.parse().unwrap());
    assert!(tokio_tungstenite::connect_async(ws_request).await.is_err());
    // Its own names, addresses and --allow-host names are served.
    for host in [
        format!("127.0.0.1:{port}"),
        format!("localhost:{port}"),
        format!("robot.lab.example:{port}"),
    ] {
        let (code, v) = request(addr, "GET", "/api/mission", &[("Host", &host)], "").await;
        assert_eq!(code, 200, "{host}: {v}");
    }
    assert_eq!(status(addr).await["state"], "idle", "nothing was started");
    server.stop();
}

/// Regression: `GET /api/map` computed the rooms on the mission thread, which served the
/// queue without stepping: six polling clients stopped a 10x mission, and under a hundred
/// the e-stop reached the robot only when the flood ended.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn polling_the_map_neither_stalls_the_mission_nor_delays_the_estop() {
    let (mut server, addr) = running(config(Speed::Max)).await;
    let window = Duration::from_secs(2);
    let quiet_estop_ms = estop_gets_through(addr).await;
    let quiet = progress_over(addr, window).await;
    assert!(quiet > 0.0, "the mission runs");
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut pollers = Vec::new();
    for _ in 0..8 {
        let stop = stop.clone();
        pollers.push(tokio::spawn(async move {
            let mut served = 0u32;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                for path in ["/api/map", "/api/map.pgm", "/api/map.png?width=256"] {
                    let (code, _) = request(addr, "GET", path, &[], "").await;
                    assert!(code == 200 || code == 503, "{path}: {code}");
                    served += u32::from(code == 200);
                }
            }
            served
        }));
    }
    let flooded = progress_over(addr, window).await;
    let flood_estop_ms = estop_gets_through(addr).await;
    // Commands are not refused as busy under the flood either.
    let (code, v) = request(addr, "POST", "/api/mission/pause", &[], "").await;
    assert_eq!(code, 200, "{v}");
    let (code, v) = request(addr, "POST", "/api/mission/resume", &[], "").await;
    assert_eq!(code, 200, "{v}");
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let mut served = 0;
    for p in pollers {
        served += p.await.unwrap();
    }
    assert!(served > 0, "the map was served");
    // Before the fix: 0 (six pollers froze the mission).
    assert!(
        flooded >= 0.2 * quiet,
        "mission speed under the GET flood: {flooded:.1} s against {quiet:.1} s quiet"
    );
    assert!(
        flood_estop_ms <= 250.0 + 10.0 * quiet_estop_ms,
        "e-stop delivery under the flood {flood_estop_ms:.1} ms, quiet {quiet_estop_ms:.1} ms"
    );
    server.stop();
}

/// Opens `n` connections that send half a request head and then nothing.
async fn half_sent(addr: SocketAddr, n: usize) -> Vec<TcpStream> {
    let mut held = Vec::new();
    for _ in 0..n {
        let mut s = TcpStream::connect(addr).await.unwrap();
        s.write_all(b"GET /api/mission HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ")
            .await
            .unwrap();
        held.push(s);
    }
    held
}

/// Regression: 2,000 half-sent requests were held open for 40 s and 20,000 idle
/// connections exhausted the descriptors, after which the e-stop itself timed out. With a
/// connection limit and deadlines, idle and half-sent connections take at most the pool,
/// the reserved slots serve the e-stop, and the deadlines close them.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_and_idle_connections_cannot_lock_out_the_estop() {
    let mut cfg = config(Speed::Max);
    cfg.limits = ConnectionLimits {
        max_connections: 32,
        reserved: 4,
        header_timeout: Duration::from_secs(3),
        reserved_header_timeout: Duration::from_secs(1),
        write_stall_timeout: Duration::from_secs(3),
    };
    let (mut server, addr) = running(cfg).await;
    let quiet_estop_ms = estop_gets_through(addr).await;
    // Ten times the pool: half-sent heads and connections that send nothing at all.
    let mut slow = half_sent(addr, 160).await;
    let mut idle = Vec::new();
    for _ in 0..160 {
        idle.push(TcpStream::connect(addr).await.unwrap());
    }
    // A normal request now is refused with a JSON 503 (or served, if a slot freed up).
    let (code, v) = request(addr, "GET", "/api/mission", &[], "").await;
    assert!(code == 503 || code == 200, "{code} {v}");
    if code == 503 {
        assert!(
            v["error"].as_str().unwrap().contains("connection limit"),
            "{v}"
        );
    }
    let flood_estop_ms = estop_gets_through_at_the_limit(addr).await;
    assert!(
        flood_estop_ms <= 250.0 + 10.0 * quiet_estop_ms,
        "e-stop delivery at the connection limit {flood_estop_ms:.1} ms, quiet {quiet_estop_ms:.1} ms"
    );
    // The header deadline closes the half-sent requests (generous patience: only a
    // connection never closed fails).
    let mut first = slow.remove(0);
    let mut buf = [0u8; 512];
    let closed = tokio::time::timeout(Duration::from_secs(60), async {
        loop {
            match first.read(&mut buf).await {
                Ok(0) | Err(_) => break,
                Ok(_) => {}
            }
        }
    })
    .await;
    assert!(closed.is_ok(), "a half-sent request was never closed");
    drop((slow, idle));
    // Once the flood is gone, the full API is back.
    let mut back = false;
    for _ in 0..600 {
        if request(addr, "GET", "/api/mission", &[], "").await.0 == 200 {
            back = true;
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert!(back, "the API came back after the flood");
    server.stop();
}

/// At the connection limit the e-stop is served on a reserved slot: press it and check
/// it reached the robot (the status is read on reserved-slot answers: the press's own).
async fn estop_gets_through_at_the_limit(addr: SocketAddr) -> f64 {
    let (code, v) = request(addr, "POST", "/api/mission/estop", &[], "").await;
    assert_eq!(code, 200, "{v}");
    assert_eq!(v["estop"], true, "{v}");
    // Further presses are harmless and answer the status, with the delivery delay once the
    // mission thread has stopped the simulated robot.
    for _ in 0..600 {
        let (code, v) = request(addr, "POST", "/api/mission/estop", &[], "").await;
        assert_eq!(code, 200, "{v}");
        if let Some(ms) = v["estop_delivery_ms"].as_f64() {
            return ms;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!("the e-stop never reached the driver");
}

/// Clients that never read what they asked for (the map, the stream) hold neither the
/// mission nor the e-stop: their writes time out and their slots come back.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn clients_that_never_read_hold_nothing() {
    let mut cfg = config(Speed::Max);
    cfg.limits.write_stall_timeout = Duration::from_secs(2);
    cfg.client_queue = 16;
    let (mut server, addr) = running(cfg).await;
    let window = Duration::from_secs(2);
    let quiet = progress_over(addr, window).await;
    let mut stalled = Vec::new();
    for i in 0..24 {
        let socket = tokio::net::TcpSocket::new_v4().unwrap();
        socket.set_recv_buffer_size(4096).unwrap();
        let mut s = socket.connect(addr).await.unwrap();
        let ask = if i % 2 == 0 {
            format!("GET /api/map HTTP/1.1\r\nHost: {addr}\r\n\r\n").repeat(64)
        } else {
            format!(
                "GET /ws HTTP/1.1\r\nHost: {addr}\r\nConnection: Upgrade\r\nUpgrade: websocket\r\n\
                 Sec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n"
            )
        };
        s.write_all(ask.as_bytes()).await.unwrap();
        stalled.push(s);
    }
    let flooded = progress_over(addr, window).await;
    assert!(
        flooded >= 0.2 * quiet,
        "mission speed with stalled readers: {flooded:.1} s against {quiet:.1} s quiet"
    );
    estop_gets_through(addr).await;
    // The write-stall limit closes them: reading now ends in EOF or a reset, well before
    // the 64 maps (megabytes) would have come.
    let mut s = stalled.remove(0);
    tokio::time::sleep(Duration::from_secs(4)).await;
    let mut got = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(60), s.read_to_end(&mut got)).await;
    let one_map = request(addr, "GET", "/api/map", &[], "").await;
    assert_eq!(one_map.0, 200);
    let map_bytes = serde_json::to_vec(&one_map.1).unwrap().len();
    assert!(
        got.len() < 64 * map_bytes,
        "the stalled client got all it asked for: {} bytes",
        got.len()
    );
    drop(stalled);
    server.stop();
}

/// Regression: `?token=` values were compared without URL-decoding while the page encodes
/// them, so tokens with `+ / =` locked the page out.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tokens_with_plus_slash_and_equals_work_in_the_query() {
    let mut cfg = config(Speed::Factor(1.0));
    let token = "Zm9v+YmFy/YmF6=Q2x1";
    cfg.token = Some(token.into());
    let (mut server, addr) = serve(cfg).await;
    // What the page sends: encodeURIComponent(token).
    let encoded = "Zm9v%2BYmFy%2FYmF6%3DQ2x1";
    let (code, v) = request(
        addr,
        "GET",
        &format!("/api/mission?token={encoded}"),
        &[],
        "",
    )
    .await;
    assert_eq!(code, 200, "{v}");
    let (code, _) = request(addr, "GET", "/api/mission?token=Zm9v", &[], "").await;
    assert_eq!(code, 401);
    let bearer = format!("Bearer {token}");
    let (code, _) = request(
        addr,
        "GET",
        "/api/mission",
        &[("Authorization", &bearer)],
        "",
    )
    .await;
    assert_eq!(code, 200);
    server.stop();
}

/// Regression: the 413 reply was text/plain, not the JSON error the OpenAPI document
/// promises.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_oversized_body_gets_the_json_error() {
    let (mut server, addr) = serve(config(Speed::Factor(1.0))).await;
    let big = format!(r#"{{"world": "{}"}}"#, "x".repeat(64 * 1024));
    let (code, v) = request(
        addr,
        "POST",
        "/api/mission/start",
        &[("Content-Type", "application/json")],
        &big,
    )
    .await;
    assert_eq!(code, 413, "{v}");
    assert!(v["error"].as_str().is_some_and(|e| !e.is_empty()), "{v}");
    server.stop();
}

/// Regression: `--token " "` was accepted.
#[test]
fn weak_tokens_are_refused_at_the_command_line() {
    for weak in [" ", "", "short", "aaaaaaaaaaaaaaaaaaaa"] {
        let out = crate::cli::mission_control(&[
            "serve",
            "--idle",
            "--addr",
            "127.0.0.1:0",
            "--token",
            weak,
        ]);
        assert_eq!(out.status.code(), Some(2), "{weak:?}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("--token"), "{weak:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "one line: {stderr}");
    }
}
