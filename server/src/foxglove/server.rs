//! Serving the live view: the SDK's WebSocket server on its own port and its own tokio
//! runtime, with the mission's channels ([`Telemetry`], fed on its own thread) and its
//! services; who may reach it is `cli/serve.rs`'s rule (docs/security.md, "Foxglove").
//!
//! Its own runtime because the SDK bounds neither its connections nor the work of sending
//! every client its messages: on the server's runtime, a crowd of Foxglove connections would
//! take the workers that answer the REST API and its emergency stop. On one thread of its
//! own it only competes for the CPU, as any other thread.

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

/// Worker threads of the live view's runtime.
const RUNTIME_THREADS: usize = 1;

/// The running live view.
#[derive(Debug)]
pub struct FoxgloveView {
    /// The runtime the SDK's server runs on (see the module's documentation).
    runtime: Option<tokio::runtime::Runtime>,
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
    #[error("starting the Foxglove server's runtime: {0}")]
    Runtime(std::io::Error),
}

/// Starts the live view of `state`'s missions on `context` (awaited on the server's runtime;
/// the view runs on its own).
pub async fn start(
    state: &Arc<AppState>,
    options: FoxgloveOptions,
    context: Arc<Context>,
) -> Result<FoxgloveView, FoxgloveViewError> {
    let telemetry = Telemetry::new(&context, state.head_in_robot, TimeBase::Wall);
    let addr = options.addr;
    let resend = feed::Resend::default();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(RUNTIME_THREADS)
        .thread_name("foxglove")
        .enable_all()
        .build()
        .map_err(FoxgloveViewError::Runtime)?;
    let server = WebSocketServer::new()
        .context(&context)
        .listener(Arc::new(resend.clone()))
        .name("mission-control")
        .bind(addr.ip().to_string(), addr.port())
        .supported_encodings([ENCODING])
        .services(services(state, options.moving_commands))
        .message_backlog_size(CLIENT_BACKLOG)
        .tokio_runtime(runtime.handle());
    // Started on its runtime, so that its listening socket (and every connection it accepts)
    // is driven there too.
    let started = runtime.spawn(server.start()).await;
    let handle = match started {
        Ok(started) => started.map_err(|source| FoxgloveViewError::Server { addr, source }),
        Err(join) => Err(FoxgloveViewError::Runtime(std::io::Error::other(join))),
    };
    let handle = match handle {
        Ok(handle) => handle,
        Err(e) => {
            // Dropping a runtime inside the server's runtime would panic; this one has
            // nothing left to finish.
            runtime.shutdown_background();
            return Err(e);
        }
    };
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
        runtime: Some(runtime),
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
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_background();
        }
    }
}

impl Drop for FoxgloveView {
    /// A view dropped without [`FoxgloveView::stop`] (an error path) still ends its runtime,
    /// without waiting (the server's runtime may be the caller's context).
    fn drop(&mut self) {
        let _ = self.stop_feed.send(true);
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_background();
        }
    }
}
