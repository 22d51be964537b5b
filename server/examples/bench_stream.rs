//! How many stream clients one server feeds at full rate, and the bytes each receives.
//! `cargo run --release -p server --example bench_stream [-- SECONDS [CLIENTS,...] [SPEED]]`
//! For each client count: an in-process server runs an office mission at SPEED (default 10x); that many
//! WebSocket clients connect over loopback and read everything for SECONDS. A client is fed
//! at full rate when it got no resync and about 10 pose messages per second.

use std::time::{Duration, Instant};

use futures_util::StreamExt;
use server::serve::setup::Defaults;
use server::serve::speed::Speed;
use server::serve::{app, ServeConfig, Server};
use tokio_tungstenite::tungstenite::Message;

#[derive(Debug, Default, Clone, Copy)]
struct Tally {
    bytes: u64,
    messages: u64,
    poses: u64,
    resyncs: u64,
}

async fn client(url: String, seconds: f64) -> Tally {
    let mut tally = Tally::default();
    let Ok((mut ws, _)) = tokio_tungstenite::connect_async(&url).await else {
        return tally;
    };
    let end = Instant::now() + Duration::from_secs_f64(seconds);
    while let Ok(Some(Ok(m))) = tokio::time::timeout_at(end.into(), ws.next()).await {
        tally.messages += 1;
        match m {
            Message::Binary(b) => tally.bytes += b.len() as u64,
            Message::Text(t) => {
                tally.bytes += t.len() as u64;
                let s = t.as_str();
                if s.starts_with(r#"{"type":"pose""#) {
                    tally.poses += 1;
                }
                if s.contains(r#""kind":"resync""#) {
                    tally.resyncs += 1;
                }
            }
            _ => {}
        }
    }
    tally
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let seconds: f64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let counts: Vec<usize> = args
        .get(2)
        .map(|s| s.split(',').filter_map(|c| c.parse().ok()).collect())
        .unwrap_or_else(|| vec![1, 10, 50, 100, 200]);
    let speed: f64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10.0);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    println!("| clients | KiB/s per client (mean) | messages/s per client | pose msgs/s per client (min) | clients resynced | fed at full rate |");
    println!("|---|---|---|---|---|---|");
    for n in counts {
        let row = runtime.block_on(async {
            let config = ServeConfig {
                defaults: Defaults {
                    world: "office".into(),
                    speed: Speed::Factor(speed),
                    planner: engine::EngineConfig::default().planner,
                    return_home: true,
                },
                ..ServeConfig::default()
            };
            let mut server = Server::start(config, None)?;
            let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await?;
            let addr = listener.local_addr()?;
            let router = app(server.state.clone());
            tokio::spawn(async move {
                let _ = axum::serve(listener, router).await;
            });
            let url = format!("ws://{addr}/ws");
            let clients: Vec<_> = (0..n).map(|_| tokio::spawn(client(url.clone(), seconds))).collect();
            tokio::time::sleep(Duration::from_millis(300)).await;
            let (tx, rx) = tokio::sync::oneshot::channel();
            let request = server::serve::setup::StartRequest {
                world: Some("office".into()),
                ..Default::default()
            };
            let setup = request.to_setup(&server.state.defaults, None).map_err(|e| anyhow::anyhow!("{e}"))?;
            server
                .state
                .controls
                .try_send(server::serve::mission_thread::Control::Start(Box::new(setup), tx))
                .map_err(|_| anyhow::anyhow!("mission thread busy"))?;
            let _ = rx.await;
            let mut tallies = Vec::new();
            for c in clients {
                tallies.push(c.await?);
            }
            let sim_s = server.state.live.borrow().status.figures.sim_time_s;
            server.stop();
            let secs = seconds;
            let mean_kib = tallies.iter().map(|t| t.bytes as f64).sum::<f64>() / n as f64 / 1024.0 / secs;
            let mean_msgs = tallies.iter().map(|t| t.messages as f64).sum::<f64>() / n as f64 / secs;
            let min_poses = tallies.iter().map(|t| t.poses as f64 / secs).fold(f64::INFINITY, f64::min);
            let resynced = tallies.iter().filter(|t| t.resyncs > 0).count();
            let full = min_poses >= 8.0 && resynced == 0;
            anyhow::Ok(format!(
                "| {n} | {mean_kib:.1} | {mean_msgs:.0} | {min_poses:.1} | {resynced} | {} (mission at {:.0} s simulated) |",
                if full { "yes" } else { "no" },
                sim_s
            ))
        })?;
        println!("{row}");
    }
    Ok(())
}
