//! The server's renderer: one thread owning one [`Renderer`] (one device for the process's
//! life), fed through a bounded queue so concurrent requests wait their turn and a burst is
//! refused instead of piling up. The device is made on the first request; if that fails
//! (no adapter), each request says why and a later one tries again.

use std::sync::mpsc;

use renderer::Renderer;
use tokio::sync::oneshot;

use super::Prepared;

/// Snapshots waiting at most; one more is refused as busy.
pub const QUEUE_LEN: usize = 8;

#[derive(Debug)]
enum Job {
    Render(Box<Prepared>, oneshot::Sender<Result<Vec<u8>, String>>),
    Shutdown,
}

/// Why a snapshot was not rendered.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ServiceError {
    #[error("the renderer is busy ({QUEUE_LEN} snapshots queued): try again")]
    Busy,
    #[error("the renderer has stopped")]
    Stopped,
    #[error("{0}")]
    Render(String),
}

#[derive(Debug, Clone)]
pub struct RenderService {
    jobs: mpsc::SyncSender<Job>,
}

impl RenderService {
    pub fn spawn() -> std::io::Result<(Self, std::thread::JoinHandle<()>)> {
        let (jobs, rx) = mpsc::sync_channel(QUEUE_LEN);
        let thread = std::thread::Builder::new()
            .name("renderer".into())
            .spawn(move || run(rx))?;
        Ok((Self { jobs }, thread))
    }

    /// Renders and encodes a PNG, waiting behind the snapshots already queued.
    pub async fn render(&self, prepared: Prepared) -> Result<Vec<u8>, ServiceError> {
        let (tx, rx) = oneshot::channel();
        self.jobs
            .try_send(Job::Render(Box::new(prepared), tx))
            .map_err(|e| match e {
                mpsc::TrySendError::Full(_) => ServiceError::Busy,
                mpsc::TrySendError::Disconnected(_) => ServiceError::Stopped,
            })?;
        rx.await
            .map_err(|_| ServiceError::Stopped)?
            .map_err(ServiceError::Render)
    }

    /// Asks the thread to finish after the queued snapshots.
    pub fn shutdown(&self) {
        // Blocks while the queue is full, which is a few snapshots at most; a stopped thread
        // needs no asking.
        let _ = self.jobs.send(Job::Shutdown);
    }
}

fn run(jobs: mpsc::Receiver<Job>) {
    let mut renderer: Option<Renderer> = None;
    while let Ok(job) = jobs.recv() {
        let (prepared, reply) = match job {
            Job::Render(p, reply) => (p, reply),
            Job::Shutdown => break,
        };
        if reply.is_closed() {
            continue; // the client went away while it waited
        }
        let r = match renderer.as_mut() {
            Some(r) => Ok(r),
            None => match Renderer::new() {
                Ok(r) => {
                    tracing::info!(adapter = %r.adapter(), "renderer ready");
                    Ok(renderer.insert(r))
                }
                Err(e) => Err(e.to_string()),
            },
        };
        let png = r.and_then(|r| {
            r.render_png(&prepared.scene, prepared.width_px, prepared.height_px)
                .map_err(|e| e.to_string())
        });
        let _ = reply.send(png);
    }
}
