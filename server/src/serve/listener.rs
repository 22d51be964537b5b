//! The server's front door: how many connections it holds, how long a client may take, and
//! the slots kept for the emergency stop (docs/security.md, "Connections").
//!
//! - **A connection limit** below the process's descriptor limit: past it, new connections
//!   are not served by the full API, so a flood of sockets cannot exhaust the descriptors
//!   the robot's links and the e-stop need.
//! - **A header deadline**, which is also the keep-alive idle limit: hyper starts it when
//!   it waits for a request's head, so a half-sent request and an idle connection are both
//!   closed when it passes.
//! - **A write-stall limit**: a client that stops reading has its connection closed once a
//!   write has waited that long, so it does not hold a slot and a response buffer forever.
//! - **Reserved slots** (`reserved`): when the pool is full, a new connection waits on a
//!   reserved slot, unread, until its first bytes show what it is: a request that is not
//!   `POST /api/mission/estop` gets a canned JSON 503 and is closed; an e-stop is served
//!   (token, Host and Origin checks included), one request, with a short header deadline.
//!   When every slot is taken, the oldest connection that has shown nothing yet is dropped
//!   for the newcomer; one that has sent the e-stop's request line never is.

use std::future::Future;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use axum::Router;

use super::reserved::{refuse, Waiting};
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{watch, Semaphore};
use tokio::time::Sleep;

/// How many connections the server holds and how long a client may take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConnectionLimits {
    /// Connections served by the full API at once.
    pub max_connections: usize,
    /// Connections kept for the emergency stop once `max_connections` are open.
    pub reserved: usize,
    /// From waiting for a request's head to having all of it; also how long an idle
    /// keep-alive connection is kept.
    pub header_timeout: Duration,
    /// The same on a reserved slot.
    pub reserved_header_timeout: Duration,
    /// How long a write may wait on a client that does not read.
    pub write_stall_timeout: Duration,
}

/// Descriptors kept for everything but client connections: the robot's links, files,
/// the render device, the runtime.
const DESCRIPTORS_KEPT: u64 = 128;

impl ConnectionLimits {
    /// Limits that fit under a process's descriptor limit (`None`: unknown, 1024 assumed).
    pub fn for_descriptor_limit(descriptors: Option<u64>) -> Self {
        let descriptors = descriptors.unwrap_or(1024);
        let reserved = 16;
        let room = descriptors.saturating_sub(DESCRIPTORS_KEPT + reserved as u64);
        Self {
            max_connections: usize::try_from(room.min(1024)).unwrap_or(1024).max(8),
            reserved,
            header_timeout: Duration::from_secs(10),
            reserved_header_timeout: Duration::from_secs(2),
            write_stall_timeout: Duration::from_secs(30),
        }
    }
}

impl Default for ConnectionLimits {
    fn default() -> Self {
        Self::for_descriptor_limit(descriptor_limit())
    }
}

/// The soft limit on open descriptors of this process (Linux: /proc/self/limits).
pub fn descriptor_limit() -> Option<u64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits.lines().find(|l| l.starts_with("Max open files"))?;
    line.split_whitespace().nth(3)?.parse().ok()
}

/// Serves `api` on `listener` under `limits`, and `reserved` on the reserved slots, until
/// `shutdown` resolves; then open connections are asked to finish (at most 5 s).
pub async fn serve(
    listener: TcpListener,
    api: Router,
    reserved: Router,
    limits: ConnectionLimits,
    shutdown: impl Future<Output = ()>,
) -> std::io::Result<()> {
    let pool = Arc::new(Semaphore::new(limits.max_connections));
    // Reserved connections that have not yet shown their request line, oldest first.
    let mut waiting = Waiting::new(limits.reserved, limits.reserved_header_timeout);
    // Reserved connections being served an e-stop.
    let estop_slots = Arc::new(Semaphore::new(limits.reserved.max(1)));
    let (closing, closing_rx) = watch::channel(false);
    let mut accept_errors = 0u64;
    tokio::pin!(shutdown);
    loop {
        let accepted = tokio::select! {
            () = &mut shutdown => break,
            accepted = listener.accept() => Some(accepted),
            // While connections wait on the reserved slots, look at them often.
            () = tokio::time::sleep(Duration::from_millis(2)), if !waiting.is_empty() => None,
        };
        let estops = match accepted {
            None => waiting.sort(Instant::now()),
            Some(Err(e)) => {
                // Out of descriptors (or a reset before accept): never spin on it.
                accept_errors += 1;
                if accept_errors.is_power_of_two() {
                    tracing::warn!("accept error ({accept_errors} so far): {e}");
                }
                tokio::time::sleep(Duration::from_millis(10)).await;
                continue;
            }
            Some(Ok((stream, _peer))) => {
                let _ = stream.set_nodelay(true);
                if let Ok(permit) = pool.clone().try_acquire_owned() {
                    let conn = Conn {
                        stream,
                        router: api.clone(),
                        header_timeout: limits.header_timeout,
                        write_stall: limits.write_stall_timeout,
                        keep_alive: true,
                    };
                    conn.spawn(closing_rx.clone(), permit);
                    continue;
                }
                match stream.into_std() {
                    Ok(std_stream) => waiting.admit(std_stream, Instant::now()),
                    Err(_) => continue,
                }
            }
        };
        for std_stream in estops {
            let Ok(permit) = estop_slots.clone().try_acquire_owned() else {
                refuse(&std_stream);
                continue;
            };
            let Ok(stream) = TcpStream::from_std(std_stream) else {
                continue;
            };
            let conn = Conn {
                stream,
                router: reserved.clone(),
                header_timeout: limits.reserved_header_timeout,
                write_stall: limits.reserved_header_timeout,
                keep_alive: false,
            };
            conn.spawn(closing_rx.clone(), permit);
        }
    }
    drop(listener);
    let _ = closing.send(true);
    let all = u32::try_from(limits.max_connections).unwrap_or(u32::MAX);
    let _ = tokio::time::timeout(Duration::from_secs(5), pool.acquire_many(all)).await;
    Ok(())
}

struct Conn {
    stream: TcpStream,
    router: Router,
    header_timeout: Duration,
    write_stall: Duration,
    keep_alive: bool,
}

impl Conn {
    /// Serves the connection on its own task, holding `slot` until it ends.
    fn spawn(self, closing: watch::Receiver<bool>, slot: tokio::sync::OwnedSemaphorePermit) {
        tokio::spawn(async move {
            self.run(closing).await;
            drop(slot);
        });
    }

    /// Serves the connection until it ends or the server closes.
    async fn run(self, mut closing: watch::Receiver<bool>) {
        let io = TokioIo::new(StallGuard::new(self.stream, self.write_stall));
        let service = TowerToHyperService::new(self.router);
        let mut builder = hyper::server::conn::http1::Builder::new();
        builder
            .timer(TokioTimer::new())
            .header_read_timeout(self.header_timeout)
            .keep_alive(self.keep_alive)
            .max_buf_size(64 * 1024);
        let conn = builder.serve_connection(io, service).with_upgrades();
        tokio::pin!(conn);
        loop {
            tokio::select! {
                result = conn.as_mut() => {
                    if let Err(e) = result {
                        tracing::debug!("connection ended: {e}");
                    }
                    return;
                }
                changed = closing.changed() => {
                    if changed.is_err() || *closing.borrow() {
                        conn.as_mut().graceful_shutdown();
                    }
                }
            }
        }
    }
}

/// A socket whose writes fail once one has waited `limit` on a client that does not read.
struct StallGuard {
    inner: TcpStream,
    limit: Duration,
    stalled: Option<Pin<Box<Sleep>>>,
}

impl StallGuard {
    fn new(inner: TcpStream, limit: Duration) -> Self {
        Self {
            inner,
            limit,
            stalled: None,
        }
    }

    /// After a write or flush came back pending: has the stall lasted too long?
    fn check_stall(&mut self, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let limit = self.limit;
        let sleep = self
            .stalled
            .get_or_insert_with(|| Box::pin(tokio::time::sleep(limit)));
        match sleep.as_mut().poll(cx) {
            Poll::Ready(()) => Poll::Ready(Err(std::io::Error::new(
                std::io::ErrorKind::TimedOut,
                "the client stopped reading",
            ))),
            Poll::Pending => Poll::Pending,
        }
    }
}

impl AsyncRead for StallGuard {
    fn poll_read(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_read(cx, buf)
    }
}

impl AsyncWrite for StallGuard {
    fn poll_write(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        let this = self.get_mut();
        match Pin::new(&mut this.inner).poll_write(cx, buf) {
            Poll::Ready(r) => {
                this.stalled = None;
                Poll::Ready(r)
            }
            Poll::Pending => this.check_stall(cx).map(|r| r.map(|()| 0)),
        }
    }

    fn poll_flush(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let this = self.get_mut();
        match Pin::new(&mut this.inner).poll_flush(cx) {
            Poll::Ready(r) => {
                this.stalled = None;
                Poll::Ready(r)
            }
            Poll::Pending => this.check_stall(cx),
        }
    }

    fn poll_shutdown(self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.get_mut().inner).poll_shutdown(cx)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_fit_under_the_descriptor_limit() {
        let l = ConnectionLimits::for_descriptor_limit(Some(1024));
        assert!(l.max_connections + l.reserved + 128 <= 1024, "{l:?}");
        let tiny = ConnectionLimits::for_descriptor_limit(Some(64));
        assert_eq!(tiny.max_connections, 8, "a floor, so the page still works");
        let big = ConnectionLimits::for_descriptor_limit(Some(1 << 20));
        assert_eq!(big.max_connections, 1024);
    }

    #[test]
    fn reads_this_process_descriptor_limit() {
        if std::path::Path::new("/proc/self/limits").exists() {
            assert!(descriptor_limit().is_some_and(|n| n >= 64));
        }
    }
}
