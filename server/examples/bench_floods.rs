//! The server under floods: the mission's speed as a share of its quiet speed, and the
//! emergency stop's delay, for the README's "Under attack" table.
//! `cargo run --release -p server --example bench_floods [-- SECONDS [SPEED]]`
//!
//! An in-process server (its own 2-thread runtime, the real accept loop and its default
//! limits) runs an office mission at SPEED (default `10x`; `max` measures the share of the
//! CPU the mission keeps rather than whether it keeps its pace); the attacker (another
//! 2-thread runtime) runs each flood for SECONDS (default 5) while the mission's simulated
//! time is sampled, then presses the e-stop during the flood. `delivery` is the server's own
//! measure (press to `Stop` handed to the simulated driver); `answer` is the press's round
//! trip as the client sees it.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::Value;
use server::serve::setup::Defaults;
use server::serve::speed::Speed;
use server::serve::{AppState, ServeConfig, Server};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio::net::TcpStream;

async fn ask(addr: SocketAddr, method: &str, path: &str, body: &str) -> Option<(u16, Value)> {
    let mut s = TcpStream::connect(addr).await.ok()?;
    let text = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\nContent-Type: application/json\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    );
    s.write_all(text.as_bytes()).await.ok()?;
    let mut reply = Vec::new();
    tokio::time::timeout(Duration::from_secs(30), s.read_to_end(&mut reply))
        .await
        .ok()?
        .ok()?;
    let text = String::from_utf8_lossy(&reply);
    let code = text.split(' ').nth(1)?.parse().ok()?;
    let body = text.split_once("\r\n\r\n").map_or("", |(_, b)| b);
    Some((code, serde_json::from_str(body).unwrap_or(Value::Null)))
}

/// Simulated time, read in process (at the connection limit the API refuses GETs).
fn sim_time(state: &AppState) -> f64 {
    state.live.borrow().status.figures.sim_time_s
}

#[derive(Debug, Clone, Copy)]
enum Flood {
    Quiet,
    GetMap(usize),
    SlowHeaders(usize),
    Idle(usize),
    NeverRead(usize),
}

impl Flood {
    fn name(self) -> String {
        match self {
            Flood::Quiet => "quiet".into(),
            Flood::GetMap(n) => format!("{n} clients polling /api/map and /api/map.pgm"),
            Flood::SlowHeaders(n) => format!("{n} half-sent requests"),
            Flood::Idle(n) => format!("{n} idle connections"),
            Flood::NeverRead(n) => format!("{n} clients that never read (map, stream)"),
        }
    }
}

/// Starts the flood; it runs until `stop`; the sockets it holds are returned on the handle.
fn start(
    flood: Flood,
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
) -> Vec<tokio::task::JoinHandle<()>> {
    let mut tasks = Vec::new();
    let hold = |stop: Arc<AtomicBool>, s: TcpStream| async move {
        while !stop.load(Ordering::Relaxed) {
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
        drop(s);
    };
    match flood {
        Flood::Quiet => {}
        Flood::GetMap(n) => {
            for _ in 0..n {
                let stop = stop.clone();
                tasks.push(tokio::spawn(async move {
                    while !stop.load(Ordering::Relaxed) {
                        let _ = ask(addr, "GET", "/api/map", "").await;
                        let _ = ask(addr, "GET", "/api/map.pgm", "").await;
                    }
                }));
            }
        }
        Flood::SlowHeaders(n) => {
            for _ in 0..n {
                let stop = stop.clone();
                tasks.push(tokio::spawn(async move {
                    // Reopens when the deadline closes it, as an attacker would.
                    while !stop.load(Ordering::Relaxed) {
                        let Ok(mut s) = TcpStream::connect(addr).await else {
                            tokio::time::sleep(Duration::from_millis(50)).await;
                            continue;
                        };
                        let _ = s.write_all(b"GET /api/mission HTTP/1.1\r\nX-Slow: ").await;
                        let mut buf = [0u8; 64];
                        let _ = tokio::time::timeout(Duration::from_secs(1), async {
                            while !stop.load(Ordering::Relaxed) {
                                if let Ok(Ok(0) | Err(_)) = tokio::time::timeout(
                                    Duration::from_millis(100),
                                    s.read(&mut buf),
                                )
                                .await
                                {
                                    return;
                                }
                            }
                        })
                        .await;
                    }
                }));
            }
        }
        Flood::Idle(n) => {
            tasks.push(tokio::spawn(async move {
                let mut held = Vec::new();
                for _ in 0..n {
                    match TcpStream::connect(addr).await {
                        Ok(s) => held.push(s),
                        Err(_) => break,
                    }
                }
                while !stop.load(Ordering::Relaxed) {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                }
            }));
        }
        Flood::NeverRead(n) => {
            for i in 0..n {
                let stop = stop.clone();
                tasks.push(tokio::spawn(async move {
                    let Ok(socket) = tokio::net::TcpSocket::new_v4() else { return };
                    let _ = socket.set_recv_buffer_size(4096);
                    let Ok(mut s) = socket.connect(addr).await else { return };
                    let ask = if i % 2 == 0 {
                        format!("GET /api/map HTTP/1.1\r\nHost: {addr}\r\n\r\n").repeat(64)
                    } else {
                        format!("GET /ws HTTP/1.1\r\nHost: {addr}\r\nConnection: Upgrade\r\nUpgrade: websocket\r\nSec-WebSocket-Version: 13\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n\r\n")
                    };
                    let _ = s.write_all(ask.as_bytes()).await;
                    hold(stop, s).await;
                }));
            }
        }
    }
    tasks
}

/// Presses the e-stop; returns (answer ms, delivery ms; `None`: refused or not delivered).
async fn press(addr: SocketAddr, state: &AppState) -> (Option<f64>, Option<f64>) {
    let t0 = Instant::now();
    let answer = ask(addr, "POST", "/api/mission/estop", "").await;
    let answer_ms = answer
        .filter(|(c, _)| *c == 200)
        .map(|_| t0.elapsed().as_secs_f64() * 1e3);
    for _ in 0..500 {
        if let Some(d) = state
            .estop
            .delivery_delay()
            .filter(|_| state.estop.is_engaged())
        {
            return (answer_ms, Some(d.as_secs_f64() * 1e3));
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    (answer_ms, None)
}

async fn release(addr: SocketAddr) {
    for _ in 0..600 {
        let released = ask(addr, "POST", "/api/mission/release", "").await;
        if released.is_some_and(|(c, _)| c == 200 || c == 409) {
            let _ = ask(addr, "POST", "/api/mission/resume", "").await;
            return;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

fn main() -> anyhow::Result<()> {
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5.0);
    let speed_arg = std::env::args().nth(2).unwrap_or_else(|| "10x".into());
    let speed = Speed::parse(&speed_arg).map_err(|e| anyhow::anyhow!("speed: {e}"))?;
    let start_body = format!(r#"{{"world": "office", "speed": "{speed_arg}"}}"#);
    let config = ServeConfig {
        defaults: Defaults {
            world: "office".into(),
            speed,
            planner: engine::EngineConfig::default().planner,
            return_home: true,
        },
        ..ServeConfig::default()
    };
    let limits = config.limits;
    let server_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    let server = Server::start(config, None)?;
    let listener = server_rt.block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))?;
    let addr = listener.local_addr()?;
    server_rt.spawn(server::serve::run::serve_until(
        listener,
        server.state.clone(),
        std::future::pending(),
    ));
    let client_rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    println!(
        "office at {speed_arg}; limits: {} connections, {} reserved, header deadline {:?}, write stall {:?}; {seconds} s per flood",
        limits.max_connections, limits.reserved, limits.header_timeout, limits.write_stall_timeout
    );
    println!("| flood | mission speed (share of quiet) | e-stop delivery ms | e-stop answer ms |");
    println!("|---|---|---|---|");
    let state = server.state.clone();
    client_rt.block_on(async move {
        let _ = ask(addr, "POST", "/api/mission/start", &start_body).await;
        let mut quiet_rate = None;
        for flood in [
            Flood::Quiet,
            Flood::GetMap(6),
            Flood::GetMap(100),
            Flood::SlowHeaders(2000),
            Flood::Idle(10_000),
            Flood::NeverRead(100),
        ] {
            // A fresh mission when the last one finished.
            let phase = ask(addr, "GET", "/api/mission", "")
                .await
                .map(|(_, v)| v["state"].clone());
            if phase.is_some_and(|s| s == "complete" || s == "stalled") {
                let _ = ask(addr, "POST", "/api/mission/start", &start_body).await;
            }
            let stop = Arc::new(AtomicBool::new(false));
            let tasks = start(flood, addr, stop.clone());
            tokio::time::sleep(Duration::from_millis(500)).await;
            // Sampled through the reserved path when GETs are refused: the press's status.
            let t0 = sim_time(&state);
            let w0 = Instant::now();
            tokio::time::sleep(Duration::from_secs_f64(seconds)).await;
            let rate = Some((sim_time(&state) - t0) / w0.elapsed().as_secs_f64());
            let (answer_ms, delivery_ms) = press(addr, &state).await;
            stop.store(true, Ordering::Relaxed);
            for t in tasks {
                let _ = t.await;
            }
            release(addr).await;
            if matches!(flood, Flood::Quiet) {
                quiet_rate = rate;
            }
            let share = match (rate, quiet_rate) {
                (Some(r), Some(q)) if q > 0.0 => format!("{:.2} ({r:.1} s/s)", r / q),
                _ => "n/a".into(),
            };
            let delivery = delivery_ms.map_or("not delivered".into(), |d| format!("{d:.1}"));
            let answer = answer_ms.map_or("refused".into(), |a| format!("{a:.1}"));
            println!("| {} | {share} | {delivery} | {answer} |", flood.name());
        }
    });
    drop(server);
    Ok(())
}
