//! The `/ws` stream (docs/websocket.md). Each client has a producer, which diffs the latest
//! publication against what this client was last sent, and a writer, which owns the socket;
//! between them a bounded queue. When the queue is full the client is behind: nothing more is
//! queued for it until it has drained half the queue, and then it gets a fresh snapshot.

use std::sync::Arc;

use axum::extract::ws::{Message as WsMessage, Utf8Bytes, WebSocket};
use futures_util::{SinkExt, StreamExt};
use tokio::sync::{broadcast, mpsc};

use super::live::Live;
use super::messages::{
    tile_frame, EventKind, EventMsg, Message, LAYER_OCCUPANCY, LAYER_VIEW, PROTOCOL,
};
use super::AppState;

/// What the producer knows it has sent this client.
#[derive(Debug, Default)]
struct Sent {
    mission_id: u64,
    status_seq: u64,
    geometry_seq: u64,
    versions: [Vec<u64>; 2],
    trail_len: usize,
    trail_seq: u64,
    decision_seq: u64,
    path_seq: u64,
    objects_seq: u64,
    rooms_seq: u64,
    series_len: usize,
    last_status_s: f64,
}

enum Push {
    Ok,
    /// The queue is full: this client is behind.
    Behind,
    /// The writer is gone: the client left.
    Closed,
}

struct Out {
    tx: mpsc::Sender<WsMessage>,
}

impl Out {
    fn text(&self, m: &Message<'_>) -> Push {
        self.push(WsMessage::Text(Utf8Bytes::from(m.to_json())))
    }

    fn push(&self, m: WsMessage) -> Push {
        match self.tx.try_send(m) {
            Ok(()) => Push::Ok,
            Err(mpsc::error::TrySendError::Full(_)) => Push::Behind,
            Err(mpsc::error::TrySendError::Closed(_)) => Push::Closed,
        }
    }
}

/// Serves one client until it leaves or the server shuts down.
pub async fn serve_client(socket: WebSocket, state: Arc<AppState>) {
    let (mut sink, mut stream) = socket.split();
    let (tx, mut rx) = mpsc::channel::<WsMessage>(state.config.client_queue);
    let out = Out { tx };
    let mut shutdown = state.shutdown.clone();
    let writer = tokio::spawn(async move {
        while let Some(m) = rx.recv().await {
            if sink.send(m).await.is_err() {
                return;
            }
        }
        let _ = sink.send(WsMessage::Close(None)).await;
    });
    let mut live_rx = state.live.clone();
    let mut events = state.events.subscribe();
    let _ = out.text(&Message::Hello {
        protocol: PROTOCOL,
        server: concat!("mission-control ", env!("CARGO_PKG_VERSION")),
        config: &state.page_config,
    });
    let mut sent = Sent::default();
    let mut behind = true; // the first "resync" is the initial snapshot
    loop {
        if behind && out.tx.capacity() * 2 >= state.config.client_queue {
            let live = live_rx.borrow_and_update().clone();
            match snapshot(&out, &live, &mut sent) {
                Push::Ok => behind = false,
                Push::Behind => {}
                Push::Closed => break,
            }
        }
        tokio::select! {
            changed = live_rx.changed() => {
                if changed.is_err() {
                    break; // the mission thread is gone: shutting down
                }
                if behind {
                    continue;
                }
                let live = live_rx.borrow_and_update().clone();
                match delta(&out, &live, &mut sent) {
                    Push::Ok => {}
                    Push::Behind => behind = true,
                    Push::Closed => break,
                }
            }
            event = events.recv() => {
                match event {
                    Ok(e) if !behind => match out.text(&Message::Event(&e)) {
                        Push::Ok => {}
                        Push::Behind => behind = true,
                        Push::Closed => break,
                    },
                    Ok(_) => {}
                    Err(broadcast::error::RecvError::Lagged(_)) => behind = true,
                    Err(broadcast::error::RecvError::Closed) => break,
                }
                if behind {
                    let resync = EventMsg { t: 0.0, kind: EventKind::Resync, message: "client fell behind: resending a snapshot".into() };
                    let _ = out.text(&Message::Event(&resync));
                }
            }
            incoming = stream.next() => {
                match incoming {
                    Some(Ok(WsMessage::Text(t))) => {
                        if is_ping(t.as_str()) {
                            let _ = out.text(&Message::Pong);
                        }
                    }
                    Some(Ok(WsMessage::Close(_))) | None | Some(Err(_)) => break,
                    Some(Ok(_)) => {}
                }
            }
            _ = shutdown.changed() => break,
            // While behind, look again soon: the writer may have drained the queue.
            _ = tokio::time::sleep(std::time::Duration::from_millis(50)), if behind => {}
        }
    }
    drop(out);
    // The writer ends once the queue is drained and closed; do not wait on a stalled client.
    let _ = tokio::time::timeout(std::time::Duration::from_secs(2), writer).await;
}

fn all_ok(pushes: impl IntoIterator<Item = Push>) -> Push {
    for p in pushes {
        if !matches!(p, Push::Ok) {
            return p;
        }
    }
    Push::Ok
}

fn snapshot(out: &Out, live: &Live, sent: &mut Sent) -> Push {
    let grid = &live.grid;
    let r = out.text(&Message::Snapshot {
        mission: &live.status,
        grid: grid.msg(),
        pose: live.pose,
        trail: &live.trail,
        decision: live.decision.as_deref(),
        path: &live.path,
        objects: &live.objects,
        rooms: &live.rooms,
        series: &live.series,
        events: &live.recent_events,
    });
    if !matches!(r, Push::Ok) {
        return r;
    }
    *sent = Sent {
        mission_id: live.mission_id,
        status_seq: live.status_seq,
        geometry_seq: grid.geometry_seq,
        versions: [Vec::new(), Vec::new()],
        trail_len: live.trail.len(),
        trail_seq: live.trail_seq,
        decision_seq: live.decision.as_ref().map_or(0, |d| d.seq),
        path_seq: live.path_seq,
        objects_seq: live.objects_seq,
        rooms_seq: live.rooms_seq,
        series_len: live.series.len(),
        last_status_s: live.status.figures.sim_time_s,
    };
    let r = tiles(out, live, sent, true);
    if !matches!(r, Push::Ok) {
        return r;
    }
    out.text(&Message::SnapshotDone)
}

/// Tiles whose version differs from what was sent (all non-empty ones when `all`).
fn tiles(out: &Out, live: &Live, sent: &mut Sent, all: bool) -> Push {
    let grid = &live.grid;
    let (tx, ty) = (grid.tiles_x(), grid.tiles_y());
    for (layer, cells, byte) in [
        (0, &grid.occupancy, LAYER_OCCUPANCY),
        (1, &grid.view, LAYER_VIEW),
    ] {
        let versions = &grid.versions[layer];
        for j in 0..ty {
            for i in 0..tx {
                let k = j * tx + i;
                let v = versions.get(k).copied().unwrap_or(0);
                let known = sent.versions[layer].get(k).copied();
                if !all && known == Some(v) {
                    continue;
                }
                let frame = tile_frame(
                    byte,
                    cells,
                    grid.geometry.width,
                    super::live::TILE_SIZE,
                    i,
                    j,
                );
                // An empty tile (all unknown, or nothing seen) need not be sent in a snapshot.
                let empty_byte = if layer == 0 { 255 } else { 0 };
                let empty = frame[super::messages::TILE_HEADER_BYTES..]
                    .iter()
                    .all(|&b| b == empty_byte);
                if !(all && empty) {
                    let r = out.push(WsMessage::Binary(frame.into()));
                    if !matches!(r, Push::Ok) {
                        return r;
                    }
                }
            }
        }
        sent.versions[layer] = versions.clone();
    }
    Push::Ok
}

fn delta(out: &Out, live: &Live, sent: &mut Sent) -> Push {
    if live.mission_id != sent.mission_id {
        return snapshot(out, live, sent);
    }
    let mut pushes = Vec::new();
    if let Some(p) = live.pose {
        pushes.push(out.text(&Message::Pose(p)));
    }
    if live.grid.geometry_seq != sent.geometry_seq {
        pushes.push(out.text(&Message::Grid(live.grid.msg())));
        sent.geometry_seq = live.grid.geometry_seq;
        sent.versions = [Vec::new(), Vec::new()];
    }
    pushes.push(tiles(out, live, sent, false));
    if live.trail_seq != sent.trail_seq {
        pushes.push(out.text(&Message::TrailMoved {
            points: &live.trail,
        }));
        sent.trail_seq = live.trail_seq;
    } else if live.trail.len() > sent.trail_len {
        pushes.push(out.text(&Message::Trail {
            points: &live.trail[sent.trail_len..],
        }));
    }
    sent.trail_len = live.trail.len();
    if let Some(d) = &live.decision {
        if d.seq != sent.decision_seq {
            pushes.push(out.text(&Message::Decision(d)));
            sent.decision_seq = d.seq;
        }
    }
    if live.path_seq != sent.path_seq {
        pushes.push(out.text(&Message::Path { points: &live.path }));
        sent.path_seq = live.path_seq;
    }
    if live.objects_seq != sent.objects_seq {
        pushes.push(out.text(&Message::Objects {
            objects: &live.objects,
        }));
        sent.objects_seq = live.objects_seq;
    }
    if live.rooms_seq != sent.rooms_seq {
        pushes.push(out.text(&Message::Rooms(&live.rooms)));
        sent.rooms_seq = live.rooms_seq;
    }
    let new_samples = live.series.len() > sent.series_len;
    let t = live.status.figures.sim_time_s;
    if live.status_seq != sent.status_seq || new_samples || (t - sent.last_status_s).abs() >= 1.0 {
        let mut status = (*live.status).clone();
        status.sample = live.series.last().copied().filter(|_| new_samples);
        pushes.push(out.text(&Message::Mission(&status)));
        sent.status_seq = live.status_seq;
        sent.series_len = live.series.len();
        sent.last_status_s = t;
    }
    all_ok(pushes)
}

/// Longest client text read as JSON: a ping is 15 bytes; longer text is ignored unread.
const MAX_CLIENT_TEXT: usize = 1024;

/// Whether a client's text is `{"type": "ping"}` (other fields ignored); all other text is
/// ignored (docs/websocket.md). Any text merely containing `"ping"` used to count.
fn is_ping(text: &str) -> bool {
    text.len() <= MAX_CLIENT_TEXT
        && serde_json::from_str::<serde_json::Value>(text)
            .is_ok_and(|v| v.get("type").and_then(|t| t.as_str()) == Some("ping"))
}

#[cfg(test)]
mod trail_tests {
    use super::*;

    /// The text messages `delta` queued, as JSON.
    fn sent_texts(live: &Live, sent: &mut Sent) -> Vec<serde_json::Value> {
        let (tx, mut rx) = mpsc::channel(64);
        let out = Out { tx };
        assert!(matches!(delta(&out, live, sent), Push::Ok));
        let mut texts = Vec::new();
        while let Ok(m) = rx.try_recv() {
            if let WsMessage::Text(t) = m {
                texts.push(serde_json::from_str(t.as_str()).expect("JSON"));
            }
        }
        texts
    }

    #[test]
    fn a_moved_trail_is_sent_whole_and_an_extended_one_as_its_new_points() {
        let mut live = Live {
            trail: Arc::new(vec![[0.0, 0.0], [1.0, 0.0]]),
            ..Live::default()
        };
        let mut sent = Sent {
            trail_len: 2,
            ..Sent::default()
        };
        live.trail = Arc::new(vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]);
        let texts = sent_texts(&live, &mut sent);
        let trail: Vec<_> = texts.iter().filter(|m| m["type"] == "trail").collect();
        assert_eq!(trail.len(), 1);
        assert_eq!(trail[0]["points"], serde_json::json!([[2.0, 0.0]]));
        // An optimisation moved the whole trail (same length).
        live.trail = Arc::new(vec![[0.0, 0.0], [1.0, 0.1], [2.0, 0.2]]);
        live.trail_seq = 1;
        let texts = sent_texts(&live, &mut sent);
        let moved: Vec<_> = texts
            .iter()
            .filter(|m| m["type"] == "trail_moved")
            .collect();
        assert_eq!(moved.len(), 1, "{texts:?}");
        assert_eq!(moved[0]["points"][2], serde_json::json!([2.0, 0.2]));
        assert!(texts.iter().all(|m| m["type"] != "trail"));
        // Nothing new: nothing about the trail.
        let texts = sent_texts(&live, &mut sent);
        assert!(texts
            .iter()
            .all(|m| m["type"] != "trail" && m["type"] != "trail_moved"));
    }
}

#[cfg(test)]
mod fuzz_tests {
    use drivers::test_support::fuzz;
    use proptest::prelude::*;

    use super::*;

    #[test]
    fn text_that_only_mentions_ping_was_answered() {
        assert!(is_ping(r#"{"type":"ping"}"#));
        assert!(is_ping(r#" { "type" : "ping", "t": 3 } "#));
        assert!(!is_ping(r#"{"type":"pong","note":"ping"}"#));
        assert!(!is_ping(r#""ping""#));
        assert!(!is_ping(&format!(
            r#"{{"type":"ping","pad":"{}"}}"#,
            "x".repeat(2000)
        )));
    }

    fn arb_text() -> impl Strategy<Value = String> {
        prop_oneof![
            Just(r#"{"type":"ping"}"#.to_string()),
            (any::<String>(), any::<String>())
                .prop_map(|(a, b)| format!(r#"{{"type":{a:?},{b:?}:"ping"}}"#)),
            (1usize..400).prop_map(|n| "{\"type\":".repeat(n) + "\"ping\"" + &"}".repeat(n)),
            (1usize..3000).prop_map(|n| "[".repeat(n)),
            any::<String>(),
            proptest::collection::vec(
                prop_oneof![
                    Just("{"),
                    Just("}"),
                    Just("\"type\""),
                    Just(":"),
                    Just("\"ping\""),
                    Just(","),
                    Just("null"),
                    Just("\\")
                ],
                0..30
            )
            .prop_map(|v| v.concat()),
        ]
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_ws_client_text(text in arb_text()) {
            fuzz::within("ws client text", move || -> Result<(), TestCaseError> {
                let ping = is_ping(&text);
                // Answered only for a JSON object whose type is "ping".
                let parsed: Option<serde_json::Value> = serde_json::from_str(&text).ok();
                let expected = text.len() <= MAX_CLIENT_TEXT
                    && parsed.is_some_and(|v| v.get("type") == Some(&serde_json::json!("ping")));
                prop_assert_eq!(ping, expected, "{:?}", text);
                prop_assert!(!ping || (text.contains("\"ping\"") && text.contains("\"type\"")));
                Ok(())
            })?;
        }
    }
}
