//! Reassembling rosbridge `fragment` operations. A server with a `max_message_size` (or
//! `fragment_size` on a subscription) serialises a message, cuts the text into pieces and
//! sends each as `{"op": "fragment", "id": <id>, "data": <piece>, "num": <n>, "total": <t>}`
//! (rosbridge_suite `capabilities/fragmentation.py`, `_create_fragment`; the `fragment` op
//! of ROSBRIDGE_PROTOCOL.md). Joined in `num` order, the pieces are the original message's
//! JSON text.
//!
//! Bounded: at most [`MAX_PENDING_MESSAGES`] messages and [`MAX_PENDING_BYTES`] of pieces
//! wait at once, a message may not be longer than [`MAX_MESSAGE_BYTES`] nor have more than
//! [`MAX_FRAGMENTS`] pieces, and a message not complete [`TIMEOUT_S`] after its first piece
//! is dropped. Every drop is counted and named.

use std::collections::HashMap;

/// Messages being reassembled at once (a scan and a TF burst interleaved, and some).
pub const MAX_PENDING_MESSAGES: usize = 8;
/// Bytes of pieces held at once, over all pending messages.
pub const MAX_PENDING_BYTES: usize = 16 << 20;
/// Longest reassembled message: a 100,000-beam scan as JSON is under 2 MB.
pub const MAX_MESSAGE_BYTES: usize = 8 << 20;
/// Most pieces one message may be cut into.
pub const MAX_FRAGMENTS: u64 = 100_000;
/// Longest a message may take to arrive whole, from its first piece.
pub const TIMEOUT_S: f64 = 2.0;
/// What a piece costs besides its text (its slot in the map), counted against the byte
/// bounds so that many empty pieces cannot grow the map unbounded.
const PIECE_OVERHEAD: usize = 64;

/// One `fragment` operation.
#[derive(Debug, Clone, PartialEq)]
pub struct Fragment {
    /// The message's id (rosbridge sends a number, the spec a string; kept as text).
    pub id: String,
    pub data: String,
    pub num: u64,
    pub total: u64,
}

/// Why pieces were dropped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FragmentError {
    #[error("fragment {num} of {total} of message {id}: `num` must be below `total`")]
    BadIndex { id: String, num: u64, total: u64 },
    #[error("fragment of message {id}: `total` {total} is not within 1..={MAX_FRAGMENTS}")]
    BadTotal { id: String, total: u64 },
    #[error("fragment of message {id}: `total` changed from {was} to {now}")]
    TotalChanged { id: String, was: u64, now: u64 },
    #[error("message {id}: {bytes} bytes in fragments, more than {max}")]
    TooLong {
        id: String,
        bytes: usize,
        max: usize,
    },
    #[error("message {id}: {missing} of {total} fragments still missing after {TIMEOUT_S} s")]
    TimedOut {
        id: String,
        missing: u64,
        total: u64,
    },
    #[error("message {id}: dropped to make room ({MAX_PENDING_MESSAGES} messages or {MAX_PENDING_BYTES} bytes pending)")]
    Evicted { id: String },
}

#[derive(Debug)]
struct Pending {
    total: u64,
    first_s: f64,
    bytes: usize,
    pieces: HashMap<u64, String>,
}

/// The messages being reassembled.
#[derive(Debug, Default)]
pub struct Reassembler {
    pending: HashMap<String, Pending>,
    bytes: usize,
    /// Messages dropped (bad pieces, too long, timed out, evicted), since the start.
    pub dropped: u64,
}

impl Reassembler {
    /// Takes one piece at `now_s`. `Ok(Some(text))` when it completed its message; the
    /// errors are drops (already counted), of this message or of one evicted for room.
    pub fn push(&mut self, f: Fragment, now_s: f64) -> Result<Option<String>, FragmentError> {
        let mut evicted = self.expire(now_s).into_iter().next();
        if !(1..=MAX_FRAGMENTS).contains(&f.total) {
            return Err(self.drop_message(
                &f.id,
                FragmentError::BadTotal {
                    id: f.id.clone(),
                    total: f.total,
                },
            ));
        }
        if f.num >= f.total {
            return Err(self.drop_message(
                &f.id,
                FragmentError::BadIndex {
                    id: f.id.clone(),
                    num: f.num,
                    total: f.total,
                },
            ));
        }
        if let Some(p) = self.pending.get(&f.id) {
            if p.total != f.total {
                let e = FragmentError::TotalChanged {
                    id: f.id.clone(),
                    was: p.total,
                    now: f.total,
                };
                return Err(self.drop_message(&f.id, e));
            }
        } else {
            // Room for a new message: evict the oldest rather than refuse the newest (a
            // message that lost a piece would otherwise hold its slot until it times out).
            if self.pending.len() >= MAX_PENDING_MESSAGES {
                evicted = evicted.or(self.evict_oldest(None));
            }
            self.pending.insert(
                f.id.clone(),
                Pending {
                    total: f.total,
                    first_s: now_s,
                    bytes: 0,
                    pieces: HashMap::new(),
                },
            );
        }
        let len = f.data.len() + PIECE_OVERHEAD;
        let message_bytes = self.pending.get(&f.id).map_or(0, |p| p.bytes) + len;
        if message_bytes > MAX_MESSAGE_BYTES {
            let e = FragmentError::TooLong {
                id: f.id.clone(),
                bytes: message_bytes,
                max: MAX_MESSAGE_BYTES,
            };
            return Err(self.drop_message(&f.id, e));
        }
        while self.bytes + len > MAX_PENDING_BYTES {
            match self.evict_oldest(Some(&f.id)) {
                Some(e) => evicted = evicted.or(Some(e)),
                None => break,
            }
        }
        let Some(p) = self.pending.get_mut(&f.id) else {
            return Ok(None);
        };
        // A repeated piece replaces the earlier one.
        if let Some(old) = p.pieces.insert(f.num, f.data) {
            p.bytes -= old.len() + PIECE_OVERHEAD;
            self.bytes -= old.len() + PIECE_OVERHEAD;
        }
        p.bytes += len;
        self.bytes += len;
        if p.pieces.len() as u64 == p.total {
            let done = self.pending.remove(&f.id).map(|mut p| {
                self.bytes -= p.bytes;
                let mut text = String::with_capacity(p.bytes);
                for n in 0..p.total {
                    // Every index below total is present: `len == total` with distinct keys
                    // each below total.
                    text.push_str(&p.pieces.remove(&n).unwrap_or_default());
                }
                text
            });
            return Ok(done);
        }
        match evicted {
            Some(e) => Err(e),
            None => Ok(None),
        }
    }

    /// Drops messages older than [`TIMEOUT_S`]; their errors.
    pub fn expire(&mut self, now_s: f64) -> Vec<FragmentError> {
        let stale: Vec<String> = self
            .pending
            .iter()
            .filter(|(_, p)| now_s - p.first_s > TIMEOUT_S)
            .map(|(id, _)| id.clone())
            .collect();
        stale
            .into_iter()
            .map(|id| {
                let (missing, total) = self
                    .pending
                    .get(&id)
                    .map_or((0, 0), |p| (p.total - p.pieces.len() as u64, p.total));
                let e = FragmentError::TimedOut {
                    id: id.clone(),
                    missing,
                    total,
                };
                self.drop_message(&id, e)
            })
            .collect()
    }

    /// Bytes of pieces held now.
    #[cfg(test)]
    pub fn pending_bytes(&self) -> usize {
        self.bytes
    }

    #[cfg(test)]
    pub fn pending_messages(&self) -> usize {
        self.pending.len()
    }

    fn drop_message(&mut self, id: &str, e: FragmentError) -> FragmentError {
        if let Some(p) = self.pending.remove(id) {
            self.bytes -= p.bytes;
        }
        self.dropped += 1;
        e
    }

    /// Drops the message whose first piece is oldest, other than `keep`.
    fn evict_oldest(&mut self, keep: Option<&str>) -> Option<FragmentError> {
        let id = self
            .pending
            .iter()
            .filter(|(id, _)| Some(id.as_str()) != keep)
            .min_by(|a, b| a.1.first_s.total_cmp(&b.1.first_s))
            .map(|(id, _)| id.clone())?;
        Some(self.drop_message(&id.clone(), FragmentError::Evicted { id }))
    }
}

#[cfg(test)]
#[path = "fragments_tests.rs"]
mod tests;
