//! Serving the live view: the SDK's WebSocket server on its own port, on the server's tokio
//! runtime, with the mission's channels ([`Telemetry`], fed on its own thread) and its
//! services; who may reach it is `cli/serve.rs`'s rule (docs/security.md, "Foxglove").

use std::net::SocketAddr;
use std::sync::Arc;

use ::foxglove::{Context, WebSocketServer, WebSocketServerHandle};

use super::feed;
use super::services::{services, ENCODING};
use super::telemetry::{Telemetry, TimeBase};
use crate::serve::AppState;

/// Messages queued per Foxglove client before its oldest are dropped (the SDK's rule: a slow
/// viewer loses messages, never slows the feed).
pub const CLIENT_BACKLOG: usize = 1024;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FoxgloveOptions {
    pub addr: SocketAddr,
    /// Also offer the services that set the robot moving (start, resume, release).
    pub moving_commands: bool,
}

/// The running live view.
#[derive(Debug)]
pub struct FoxgloveView {
    handle: Option<WebSocketServerHandle>,
    feed: Option<std::thread::JoinHandle<()>>,
    stop_feed: tokio::sync::watch::Sender<bool>,
    /// Where it listens (the port chosen when `addr` asked for 0).
    pub local_addr: SocketAddr,
    /// The context its channels are on: another sink (an MCAP writer) may be added to it.
    pub context: Arc<Context>,
}

#[derive(Debug, thiserror::Error)]
pub enum FoxgloveViewError {
    #[error("the Foxglove server on {addr}: {source}")]
    Server {
        addr: SocketAddr,
        source: foxglove::FoxgloveError,
    },
    #[error("starting the Foxglove feed thread: {0}")]
    Feed(#[from] std::io::Error),
}

/// Starts the live view of `state`'s missions on `context` (called on the server's runtime).
pub async fn start(
    state: &Arc<AppState>,
    options: FoxgloveOptions,
    context: Arc<Context>,
) -> Result<FoxgloveView, FoxgloveViewError> {
    let telemetry = Telemetry::new(&context, state.head_in_robot, TimeBase::Wall);
    let addr = options.addr;
    let resend = feed::Resend::default();
    let handle = WebSocketServer::new()
        .context(&context)
        .listener(Arc::new(resend.clone()))
        .name("mission-control")
        .bind(addr.ip().to_string(), addr.port())
        .supported_encodings([ENCODING])
        .services(services(state, options.moving_commands))
        .message_backlog_size(CLIENT_BACKLOG)
        .tokio_runtime(&tokio::runtime::Handle::current())
        .start()
        .await
        .map_err(|source| FoxgloveViewError::Server { addr, source })?;
    let local_addr = SocketAddr::new(addr.ip(), handle.port());
    let (stop_feed, stop_rx) = tokio::sync::watch::channel(false);
    let feed = feed::spawn(
        telemetry,
        state.live.clone(),
        state.events.subscribe(),
        state.shutdown.clone(),
        stop_rx,
        resend,
    )?;
    Ok(FoxgloveView {
        handle: Some(handle),
        feed: Some(feed),
        stop_feed,
        local_addr,
        context,
    })
}

impl FoxgloveView {
    /// Ends the feed, closes the Foxglove clients and waits for both.
    pub async fn stop(mut self) {
        let _ = self.stop_feed.send(true);
        if let Some(handle) = self.handle.take() {
            handle.stop().wait().await;
        }
        if let Some(feed) = self.feed.take() {
            let _ = tokio::task::spawn_blocking(move || feed.join()).await;
        }
    }
}
