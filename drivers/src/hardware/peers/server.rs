//! A one-connection-at-a-time TCP server that runs a protocol session and injects faults.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener};
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// How long the server waits for bytes before ticking the session.
pub(super) const POLL: Duration = Duration::from_millis(5);

/// A protocol, as a peer speaks it: bytes in, frames out.
pub(super) trait Session: Send {
    /// Bytes from the driver; replies go to `out`, one frame each.
    fn on_bytes(&mut self, bytes: &[u8], out: &mut Vec<Vec<u8>>);
    /// Called every few milliseconds: unsolicited frames (SIPs, scans) go to `out`.
    fn tick(&mut self, out: &mut Vec<Vec<u8>>);
}

/// Fault injection, shared with the test that holds the peer.
#[derive(Debug, Default)]
pub struct Faults {
    drop: AtomicBool,
    refuse: AtomicBool,
    silent: AtomicBool,
    split: AtomicBool,
    corrupt: AtomicU32,
    garbage: Mutex<Vec<u8>>,
    connections: AtomicU32,
}

impl Faults {
    /// Closes the current connection (the next one is accepted as usual).
    pub fn drop_connection(&self) {
        self.drop.store(true, Ordering::Relaxed);
    }

    /// While refusing, connections are accepted and closed at once (a device powered off
    /// behind a serial bridge that still accepts TCP).
    pub fn set_refuse(&self, refuse: bool) {
        self.refuse.store(refuse, Ordering::Relaxed);
    }

    /// While silent, the peer reads but sends nothing.
    pub fn set_silent(&self, silent: bool) {
        self.silent.store(silent, Ordering::Relaxed);
    }

    /// Writes every frame one byte at a time.
    pub fn set_split(&self, split: bool) {
        self.split.store(split, Ordering::Relaxed);
    }

    /// Flips the last byte (checksum or terminator) of the next `n` frames.
    pub fn corrupt_next(&self, n: u32) {
        self.corrupt.store(n, Ordering::Relaxed);
    }

    /// Sends these bytes once, between two frames.
    pub fn send_garbage(&self, bytes: &[u8]) {
        self.garbage
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .extend_from_slice(bytes);
    }

    /// For peers with their own loop (UDP): the pending drop, silence, garbage and
    /// whether to corrupt the next frame.
    pub(super) fn take_drop(&self) -> bool {
        self.drop.swap(false, Ordering::Relaxed)
    }

    pub(super) fn is_silent(&self) -> bool {
        self.silent.load(Ordering::Relaxed)
    }

    pub(super) fn take_garbage(&self) -> Vec<u8> {
        std::mem::take(&mut *self.garbage.lock().unwrap_or_else(|e| e.into_inner()))
    }

    pub(super) fn take_corrupt(&self) -> bool {
        self.corrupt
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| n.checked_sub(1))
            .is_ok()
    }

    /// For peers with their own accept loop (the camera): whether to refuse, and counting a
    /// connection.
    #[cfg(feature = "vision")]
    pub(super) fn is_refusing(&self) -> bool {
        self.refuse.load(Ordering::Relaxed)
    }

    #[cfg(feature = "vision")]
    pub(super) fn count_connection(&self) {
        self.connections.fetch_add(1, Ordering::Relaxed);
    }

    /// Connections accepted so far.
    pub fn connections(&self) -> u32 {
        self.connections.load(Ordering::Relaxed)
    }
}

/// A peer's server thread.
#[derive(Debug)]
pub struct PeerServer {
    address: SocketAddr,
    faults: Arc<Faults>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl PeerServer {
    pub(super) fn spawn<S: Session + 'static>(
        name: &str,
        mut make: impl FnMut() -> S + Send + 'static,
    ) -> std::io::Result<Self> {
        let listener = TcpListener::bind("127.0.0.1:0")?;
        listener.set_nonblocking(true)?;
        let address = listener.local_addr()?;
        let faults = Arc::new(Faults::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (f, st) = (faults.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name(format!("peer-{name}"))
            .spawn(move || {
                while !st.load(Ordering::Relaxed) {
                    match listener.accept() {
                        Ok((stream, _)) if f.refuse.load(Ordering::Relaxed) => drop(stream),
                        Ok((stream, _)) => {
                            f.connections.fetch_add(1, Ordering::Relaxed);
                            f.drop.store(false, Ordering::Relaxed);
                            if stream.set_read_timeout(Some(POLL)).is_ok() {
                                let _ = stream.set_nodelay(true);
                                serve(stream, true, &mut make(), &f, &st);
                            }
                        }
                        Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(POLL),
                        Err(_) => std::thread::sleep(POLL),
                    }
                }
            })?;
        Ok(Self {
            address,
            faults,
            stop,
            thread: Some(thread),
        })
    }

    /// The same, on the master side of a pseudo-terminal: the driver opens the returned
    /// slave path as a serial port. A dropped "connection" restarts the session (as a robot
    /// power-cycled behind its cable would).
    pub(super) fn spawn_serial<S: Session + 'static>(
        name: &str,
        mut make: impl FnMut() -> S + Send + 'static,
    ) -> std::io::Result<(Self, String)> {
        use serialport::SerialPort;
        let (mut master, slave) = serialport::TTYPort::pair().map_err(std::io::Error::other)?;
        let path = slave
            .name()
            .ok_or_else(|| std::io::Error::other("pseudo-terminal without a name"))?;
        master.set_timeout(POLL).map_err(std::io::Error::other)?;
        let faults = Arc::new(Faults::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (f, st) = (faults.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name(format!("peer-{name}-pty"))
            .spawn(move || {
                // The slave end stays open here so the terminal lives as long as the peer.
                let _slave = slave;
                while !st.load(Ordering::Relaxed) {
                    f.connections.fetch_add(1, Ordering::Relaxed);
                    f.drop.store(false, Ordering::Relaxed);
                    serve(&mut master, false, &mut make(), &f, &st);
                    std::thread::sleep(POLL);
                }
            })?;
        let address = SocketAddr::from(([0, 0, 0, 0], 0));
        Ok((
            Self {
                address,
                faults,
                stop,
                thread: Some(thread),
            },
            path,
        ))
    }

    /// A server whose loop `run(faults, stop)` is the peer's own (UDP), on `address`.
    pub(super) fn spawn_with(
        name: &str,
        address: SocketAddr,
        run: impl FnOnce(&Faults, &AtomicBool) + Send + 'static,
    ) -> std::io::Result<Self> {
        let faults = Arc::new(Faults::default());
        let stop = Arc::new(AtomicBool::new(false));
        let (f, st) = (faults.clone(), stop.clone());
        let thread = std::thread::Builder::new()
            .name(format!("peer-{name}"))
            .spawn(move || run(&f, &st))?;
        Ok(Self {
            address,
            faults,
            stop,
            thread: Some(thread),
        })
    }

    /// `127.0.0.1:port`.
    pub fn address(&self) -> String {
        self.address.to_string()
    }

    pub fn faults(&self) -> &Faults {
        &self.faults
    }
}

/// `tcp`: a read of 0 bytes is the driver closing (a terminal has no such end).
fn serve(
    mut stream: impl Read + Write,
    tcp: bool,
    session: &mut dyn Session,
    faults: &Faults,
    stop: &AtomicBool,
) {
    let mut buf = [0u8; 4096];
    let mut out = Vec::new();
    while !stop.load(Ordering::Relaxed) && !faults.drop.swap(false, Ordering::Relaxed) {
        match stream.read(&mut buf) {
            Ok(0) if tcp => return,
            Ok(0) => {}
            Ok(n) => session.on_bytes(&buf[..n], &mut out),
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return,
        }
        session.tick(&mut out);
        if faults.silent.load(Ordering::Relaxed) {
            out.clear();
            continue;
        }
        if write_frames(&mut stream, &mut out, faults).is_err() {
            return;
        }
    }
}

fn write_frames(
    stream: &mut impl Write,
    out: &mut Vec<Vec<u8>>,
    faults: &Faults,
) -> std::io::Result<()> {
    let garbage = faults.take_garbage();
    if !garbage.is_empty() {
        stream.write_all(&garbage)?;
    }
    for mut frame in out.drain(..) {
        if faults.take_corrupt() {
            if let Some(last) = frame.last_mut() {
                *last ^= 0x5A;
            }
        }
        if faults.split.load(Ordering::Relaxed) {
            for b in &frame {
                stream.write_all(std::slice::from_ref(b))?;
                stream.flush()?;
            }
        } else {
            stream.write_all(&frame)?;
        }
    }
    Ok(())
}

impl Drop for PeerServer {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
