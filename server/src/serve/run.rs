//! Running the server on a socket until Ctrl-C or SIGTERM.

use tokio::net::TcpListener;

use super::{app, Server};

/// Serves `server` on `listener` until a shutdown signal; then the robot is stopped first,
/// stream clients are closed and open requests finish.
pub async fn run_until_signal(listener: TcpListener, mut server: Server) -> std::io::Result<()> {
    let handle = server.shutdown_handle();
    let router = app(server.state.clone());
    let result = axum::serve(listener, router)
        .with_graceful_shutdown(async move {
            shutdown_signal().await;
            tracing::info!("shutting down: stopping the robot");
            handle.begin();
        })
        .await;
    // Joins the mission thread (which has stopped the robot) off the async workers.
    tokio::task::spawn_blocking(move || server.stop())
        .await
        .map_err(std::io::Error::other)?;
    result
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
