//! The reserved slots of the accept loop (see `listener`): connections that arrive when the
//! pool is full wait here, unread, until their first bytes show whether they are the
//! emergency stop. The accept loop itself looks at them (a non-blocking peek) before it
//! drops any, so an e-stop whose request line has arrived is never dropped for a newcomer;
//! only connections that have shown nothing yet are, oldest first.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

/// The e-stop's request line, as far as a reserved slot looks.
const ESTOP_LINE: &[u8] = b"POST /api/mission/estop";

/// What a reserved slot answers to anything but the e-stop.
pub(super) const AT_LIMIT_REPLY: &[u8] = b"HTTP/1.1 503 Service Unavailable\r\n\
content-type: application/json\r\nconnection: close\r\ncontent-length: 93\r\n\r\n\
{\"error\":\"the server is at its connection limit: only POST /api/mission/estop is served now\"}";

/// What a connection's first bytes say.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Seen {
    /// The e-stop's request line (followed by a space or a query).
    Estop,
    /// Something else: answered with [`AT_LIMIT_REPLY`] and closed.
    Other,
    /// Closed by the client, or failed.
    Gone,
    /// Not enough bytes yet.
    Undecided,
}

/// Classifies the bytes a connection has sent so far.
pub(super) fn classify(seen: &[u8]) -> Seen {
    let common = seen.len().min(ESTOP_LINE.len());
    if seen[..common] != ESTOP_LINE[..common] {
        return Seen::Other;
    }
    match seen.get(ESTOP_LINE.len()) {
        Some(b' ' | b'?') => Seen::Estop,
        Some(_) => Seen::Other,
        None => Seen::Undecided,
    }
}

/// Looks at a non-blocking socket's first bytes without taking them.
fn look(stream: &std::net::TcpStream) -> Seen {
    let mut buf = [0u8; ESTOP_LINE.len() + 1];
    match stream.peek(&mut buf) {
        Ok(0) => Seen::Gone,
        Ok(n) => classify(&buf[..n]),
        Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => Seen::Undecided,
        Err(_) => Seen::Gone,
    }
}

/// Connections waiting for their first bytes, oldest first.
#[derive(Debug)]
pub(super) struct Waiting {
    slots: usize,
    deadline: Duration,
    queue: VecDeque<(std::net::TcpStream, Instant)>,
    /// Connections dropped for a newcomer before they showed anything.
    pub(super) evicted: u64,
}

impl Waiting {
    pub(super) fn new(slots: usize, deadline: Duration) -> Self {
        Self {
            slots: slots.max(1),
            deadline,
            queue: VecDeque::new(),
            evicted: 0,
        }
    }

    pub(super) fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }

    /// Classifies every waiting connection; returns the e-stops to serve. The others that
    /// showed their request are answered 503 and closed, as are those past the deadline.
    pub(super) fn sort(&mut self, now: Instant) -> Vec<std::net::TcpStream> {
        let mut estops = Vec::new();
        let mut keep = VecDeque::with_capacity(self.queue.len());
        for (stream, since) in self.queue.drain(..) {
            match look(&stream) {
                Seen::Estop => estops.push(stream),
                Seen::Other => refuse(&stream),
                Seen::Gone => {}
                Seen::Undecided if now.duration_since(since) >= self.deadline => refuse(&stream),
                Seen::Undecided => keep.push_back((stream, since)),
            }
        }
        self.queue = keep;
        estops
    }

    /// Takes a newcomer: first sorts the queue (so a waiting e-stop is served, not
    /// dropped), then drops the oldest undecided connection if the slots are still full.
    /// Returns the e-stops to serve.
    pub(super) fn admit(
        &mut self,
        stream: std::net::TcpStream,
        now: Instant,
    ) -> Vec<std::net::TcpStream> {
        let estops = self.sort(now);
        if self.queue.len() >= self.slots {
            self.queue.pop_front();
            self.evicted += 1;
        }
        self.queue.push_back((stream, now));
        estops
    }
}

/// Best effort: the reply fits in any socket buffer, and the connection closes after it.
/// What the client sent is read first (as much as has arrived, at most 8 KiB): a socket
/// closed with unread bytes is reset, and the reset can overtake the reply.
pub(super) fn refuse(stream: &std::net::TcpStream) {
    let mut sink = [0u8; 8192];
    let _ = std::io::Read::read(&mut &*stream, &mut sink);
    let _ = std::io::Write::write(&mut &*stream, AT_LIMIT_REPLY);
    let _ = stream.shutdown(std::net::Shutdown::Write);
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{Read, Write};

    #[test]
    fn only_the_estop_request_line_counts() {
        assert_eq!(
            classify(b"POST /api/mission/estop HTTP/1.1\r\n"),
            Seen::Estop
        );
        assert_eq!(
            classify(b"POST /api/mission/estop?token=x HTTP/1.1"),
            Seen::Estop
        );
        assert_eq!(classify(b"POST /api/mission/estopX HTTP/1.1"), Seen::Other);
        assert_eq!(classify(b"GET /api/mission HTTP/1.1"), Seen::Other);
        assert_eq!(classify(b"POST /api/mis"), Seen::Undecided);
        assert_eq!(classify(b""), Seen::Undecided);
    }

    #[test]
    fn the_canned_reply_is_well_formed_json() {
        let text = std::str::from_utf8(AT_LIMIT_REPLY).unwrap();
        let (head, body) = text.split_once("\r\n\r\n").unwrap();
        let length: usize = head
            .lines()
            .find_map(|l| l.strip_prefix("content-length: "))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(length, body.len());
        let v: serde_json::Value = serde_json::from_str(body).unwrap();
        assert!(v["error"].as_str().unwrap().contains("connection limit"));
    }

    fn pair(listener: &std::net::TcpListener) -> (std::net::TcpStream, std::net::TcpStream) {
        let client = std::net::TcpStream::connect(listener.local_addr().unwrap()).unwrap();
        let (server, _) = listener.accept().unwrap();
        server.set_nonblocking(true).unwrap();
        (client, server)
    }

    /// However many silent connections arrive after it, an e-stop that has sent its
    /// request line is served; the silent ones are dropped oldest first.
    #[test]
    fn a_flood_of_newcomers_never_drops_a_waiting_estop() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let mut waiting = Waiting::new(4, Duration::from_secs(60));
        let now = Instant::now();
        let mut clients = Vec::new();
        let (mut estop_client, estop_server) = pair(&listener);
        assert!(waiting.admit(estop_server, now).is_empty());
        estop_client
            .write_all(b"POST /api/mission/estop HTTP/1.1\r\n")
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
        let mut served = Vec::new();
        for _ in 0..20 {
            let (c, s) = pair(&listener);
            clients.push(c);
            served.extend(waiting.admit(s, now));
        }
        assert_eq!(served.len(), 1, "the e-stop was handed over");
        assert_eq!(waiting.evicted, 20 - 4, "silent ones dropped, oldest first");
        // A request that is not the e-stop gets the JSON 503 and is closed.
        let (mut other, other_server) = pair(&listener);
        other
            .write_all(b"GET /api/mission HTTP/1.1\r\n\r\n")
            .unwrap();
        std::thread::sleep(Duration::from_millis(50));
        served.extend(waiting.admit(other_server, now));
        let _ = waiting.sort(now);
        drop(waiting);
        let mut reply = Vec::new();
        other.read_to_end(&mut reply).unwrap();
        assert!(reply.starts_with(b"HTTP/1.1 503"), "{reply:?}");
    }

    #[test]
    fn silent_connections_are_refused_at_the_deadline() {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        let mut waiting = Waiting::new(4, Duration::from_millis(10));
        let (mut client, server) = pair(&listener);
        let t0 = Instant::now();
        waiting.admit(server, t0);
        assert!(!waiting.is_empty());
        waiting.sort(t0 + Duration::from_millis(20));
        assert!(waiting.is_empty());
        let mut reply = Vec::new();
        client.read_to_end(&mut reply).unwrap();
        assert!(reply.starts_with(b"HTTP/1.1 503"));
    }
}
