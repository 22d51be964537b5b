//! A simulated IP camera: an HTTP server on 127.0.0.1 that streams the simulator's
//! synthetic camera image (from the true pose and the current pan) as MJPEG
//! (`multipart/x-mixed-replace`, one JPEG per part), as network cameras do, so the driver
//! reads it through OpenCV's FFmpeg backend exactly as it would a real one.
//!
//! One client at a time: a new connection replaces the current one (a client that
//! reconnects after a timeout is served at once). Faults: silent (connected, no parts),
//! drop the connection, refuse connections.

use std::io::{ErrorKind, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use opencv::core::{Mat, Vector};
use opencv::imgcodecs;

use super::server::{Faults, PeerServer, POLL};
use super::sim_robot::SimRobot;

/// The path the stream is served on (any request gets the stream).
pub const PATH: &str = "/video.mjpg";
const BOUNDARY: &str = "frame";
/// A client that has not sent its request by then gets the stream anyway.
const REQUEST_WAIT: Duration = Duration::from_millis(500);
/// A client that stops reading for this long is dropped.
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

/// Renders the next image; `None` when there is none to send.
pub type Render = Box<dyn FnMut() -> Option<Mat> + Send>;

/// The running camera; dropping it ends its thread.
#[derive(Debug)]
pub struct CameraPeer {
    server: PeerServer,
    served: Arc<AtomicU64>,
}

impl CameraPeer {
    /// The synthetic camera of `robot`'s simulator (which needs `SimConfig::camera`), at
    /// `fps` frames per second.
    pub fn spawn(robot: Arc<SimRobot>, fps: f64) -> std::io::Result<Self> {
        Self::spawn_with(
            Box::new(move || match robot.with(|s| s.camera_frame()) {
                Some(Ok(image)) => Some(image),
                Some(Err(e)) => {
                    tracing::warn!(error = %e, "camera peer: frame not rendered");
                    None
                }
                None => None,
            }),
            fps,
        )
    }

    /// Any images, from `render`, at `fps` frames per second.
    pub fn spawn_with(render: Render, fps: f64) -> std::io::Result<Self> {
        if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
            return Err(std::io::Error::new(
                ErrorKind::InvalidInput,
                format!("camera peer fps must be in (0, 1000], got {fps}"),
            ));
        }
        let listener = TcpListener::bind("127.0.0.1:0")?;
        listener.set_nonblocking(true)?;
        let address = listener.local_addr()?;
        let served = Arc::new(AtomicU64::new(0));
        let counter = served.clone();
        let period = Duration::from_secs_f64(1.0 / fps);
        let server = PeerServer::spawn_with("camera", address, move |faults, stop| {
            serve(&listener, render, period, &counter, faults, stop);
        })?;
        Ok(Self { server, served })
    }

    /// `127.0.0.1:port`.
    pub fn address(&self) -> String {
        self.server.address()
    }

    /// The stream's URL, for `CameraSource::open` or `CameraConfig::source`.
    pub fn url(&self) -> String {
        format!("http://{}{PATH}", self.address())
    }

    /// While silent, the connection stays open but no image is sent.
    pub fn set_silent(&self, silent: bool) {
        self.server.faults().set_silent(silent);
    }

    pub fn faults(&self) -> &Faults {
        self.server.faults()
    }

    /// Images sent so far.
    pub fn frames_served(&self) -> u64 {
        self.served.load(Ordering::Relaxed)
    }
}

fn serve(
    listener: &TcpListener,
    mut render: Render,
    period: Duration,
    served: &AtomicU64,
    faults: &Faults,
    stop: &AtomicBool,
) {
    let mut client: Option<TcpStream> = None;
    let mut next = Instant::now();
    let mut jpeg = Vector::<u8>::new();
    while !stop.load(Ordering::Relaxed) {
        if let Ok((stream, _)) = listener.accept() {
            if !faults.is_refusing() {
                faults.count_connection();
                client = start(stream).ok();
            }
        }
        if faults.take_drop() {
            client = None;
        }
        let now = Instant::now();
        if now < next {
            std::thread::sleep(POLL.min(next - now));
            continue;
        }
        // A slow machine sends fewer frames rather than a burst of stale ones.
        next = (next + period).max(now);
        let Some(stream) = client.as_mut() else {
            continue;
        };
        if faults.is_silent() {
            continue;
        }
        let Some(image) = render() else { continue };
        let encoded = imgcodecs::imencode(".jpg", &image, &mut jpeg, &Vector::new());
        if !matches!(encoded, Ok(true)) {
            tracing::warn!("camera peer: JPEG encoding failed");
            continue;
        }
        if write_part(stream, jpeg.as_slice()).is_err() {
            client = None;
        } else {
            served.fetch_add(1, Ordering::Relaxed);
        }
    }
}

/// Reads the client's request (whatever it asks for) and answers with the stream's header.
fn start(mut stream: TcpStream) -> std::io::Result<TcpStream> {
    stream.set_nonblocking(false)?;
    stream.set_nodelay(true)?;
    stream.set_read_timeout(Some(POLL))?;
    stream.set_write_timeout(Some(WRITE_TIMEOUT))?;
    let started = Instant::now();
    let mut request = Vec::new();
    let mut buf = [0u8; 1024];
    while !request.windows(4).any(|w| w == b"\r\n\r\n") && started.elapsed() < REQUEST_WAIT {
        match stream.read(&mut buf) {
            Ok(0) => return Err(ErrorKind::UnexpectedEof.into()),
            Ok(n) => request.extend_from_slice(&buf[..n]),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(e) => return Err(e),
        }
    }
    let header = format!(
        "HTTP/1.0 200 OK\r\nContent-Type: multipart/x-mixed-replace; boundary={BOUNDARY}\r\n\
         Cache-Control: no-cache\r\nConnection: close\r\n\r\n"
    );
    stream.write_all(header.as_bytes())?;
    Ok(stream)
}

fn write_part(stream: &mut TcpStream, jpeg: &[u8]) -> std::io::Result<()> {
    let head = format!(
        "--{BOUNDARY}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\r\n",
        jpeg.len()
    );
    stream.write_all(head.as_bytes())?;
    stream.write_all(jpeg)?;
    stream.write_all(b"\r\n")?;
    stream.flush()
}
