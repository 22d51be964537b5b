//! The task that feeds [`Telemetry`] from the server's publication, as a stream client does:
//! it reads the latest `Live` from the `watch` and the events from the bounded broadcast
//! (lagging drops and counts, never waits), on a thread of its own so that building the
//! grids never takes a worker of the server's runtime from a request or the e-stop.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use ::foxglove::websocket::{ChannelView, Client, ServerListener};

use tokio::sync::broadcast::error::RecvError;
use tokio::sync::{broadcast, watch};

use super::telemetry::Telemetry;
use crate::serve::live::Live;
use crate::serve::messages::{EventKind, EventMsg};

/// How often the feed looks whether a client subscribed since (and needs everything again).
pub const RESEND_POLL: Duration = Duration::from_millis(250);

/// Set when a Foxglove client subscribes to a channel: the protocol keeps no last message,
/// so the feed logs everything again (the map of a paused or ended mission too).
#[derive(Debug, Default, Clone)]
pub struct Resend(pub Arc<AtomicBool>);

impl ServerListener for Resend {
    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.store(true, Ordering::Relaxed);
    }
}

/// Feeds `telemetry` until the server's `shutdown` or the view's own `stop` flips, or the
/// mission thread's channels close.
pub fn spawn(
    mut telemetry: Telemetry,
    mut live: watch::Receiver<Arc<Live>>,
    mut events: broadcast::Receiver<Arc<EventMsg>>,
    mut shutdown: watch::Receiver<bool>,
    mut stop: watch::Receiver<bool>,
    resend: Resend,
) -> std::io::Result<std::thread::JoinHandle<()>> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_time()
        .build()?;
    std::thread::Builder::new()
        .name("foxglove-feed".into())
        .spawn(move || {
            runtime.block_on(async move {
                let mut poll = tokio::time::interval(RESEND_POLL);
                poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
                loop {
                    tokio::select! {
                        changed = live.changed() => {
                            if changed.is_err() {
                                break;
                            }
                            let latest = live.borrow_and_update().clone();
                            telemetry.publish(&latest);
                        }
                        event = events.recv() => match event {
                            Ok(event) => telemetry.event(&event),
                            Err(RecvError::Lagged(n)) => {
                                telemetry.events_lagged += n;
                                let t = live.borrow().export.stamp_s;
                                telemetry.event(&EventMsg {
                                    t,
                                    kind: EventKind::Resync,
                                    message: format!(
                                        "the Foxglove feed fell behind: {n} events dropped ({} so far)",
                                        telemetry.events_lagged
                                    ),
                                });
                            }
                            Err(RecvError::Closed) => break,
                        },
                        _ = poll.tick() => {
                            if resend.0.swap(false, Ordering::Relaxed) {
                                let latest = live.borrow().clone();
                                telemetry.republish(&latest);
                            }
                        }
                        _ = shutdown.changed() => break,
                        _ = stop.changed() => break,
                    }
                    if *shutdown.borrow() || *stop.borrow() {
                        break;
                    }
                }
            });
        })
}
