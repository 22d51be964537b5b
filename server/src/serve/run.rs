//! Running the server on a socket until Ctrl-C or SIGTERM.

use std::future::Future;
use std::sync::Arc;

use tokio::net::TcpListener;

use super::{app, listener, reserved_app, AppState, Server};

/// Serves `server` on `listener` until a shutdown signal; then the robot is stopped first,
/// stream clients are closed and open requests finish.
pub async fn run_until_signal(listener: TcpListener, mut server: Server) -> std::io::Result<()> {
    let handle = server.shutdown_handle();
    let until = async move {
        shutdown_signal().await;
        tracing::info!("shutting down: stopping the robot");
        handle.begin();
    };
    let result = serve_until(listener, server.state.clone(), until).await;
    // Joins the mission thread (which has stopped the robot) off the async workers.
    tokio::task::spawn_blocking(move || server.stop())
        .await
        .map_err(std::io::Error::other)?;
    result
}

/// Serves the API on `listener` under the server's connection limits until `until`
/// resolves, then lets open requests finish. The mission thread is not touched (tests and
/// embedders stop it with `Server::stop`).
pub async fn serve_until(
    listener: TcpListener,
    state: Arc<AppState>,
    until: impl Future<Output = ()>,
) -> std::io::Result<()> {
    let limits = state.config.limits;
    let (api, reserved) = (app(state.clone()), reserved_app(state));
    listener::serve(listener, api, reserved, limits, until).await
}

async fn shutdown_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
            Ok(mut term) => {
                tokio::select! {
                    _ = ctrl_c => {}
                    _ = term.recv() => {}
                }
            }
            Err(_) => {
                let _ = ctrl_c.await;
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}
