//! P2OS framing: `0xFA 0xFB`, byte count (payload + 2), payload, 16-bit checksum.
//!
//! Checksum (Pioneer manual, ARCOS "packet integrity checksum"): the payload is summed as
//! big-endian 16-bit pairs, kept to 16 bits; an odd trailing byte is XOR-ed into the low
//! byte; the result goes on the wire high byte first.

use super::P2osError;
use crate::hardware::stream_buf::StreamBuf;

pub const HEADER: [u8; 2] = [0xFA, 0xFB];
/// Most a byte count may say (payload + checksum), per the ARCOS manual.
pub const MAX_COUNT: usize = 249;
/// The longest payload a packet holds.
pub const MAX_PAYLOAD: usize = MAX_COUNT - 2;

pub fn checksum(payload: &[u8]) -> u16 {
    let mut pairs = payload.chunks_exact(2);
    let mut sum: u16 = 0;
    for p in &mut pairs {
        sum = sum.wrapping_add(u16::from_be_bytes([p[0], p[1]]));
    }
    if let [last] = pairs.remainder() {
        sum ^= u16::from(*last);
    }
    sum
}

/// The whole packet for `payload`.
pub fn frame(payload: &[u8]) -> Result<Vec<u8>, P2osError> {
    if payload.is_empty() {
        return Err(P2osError::Empty);
    }
    if payload.len() > MAX_PAYLOAD {
        return Err(P2osError::TooLong { len: payload.len() });
    }
    let mut out = Vec::with_capacity(payload.len() + 5);
    out.extend_from_slice(&HEADER);
    // Fits: at most 249 (checked above).
    out.push((payload.len() + 2) as u8);
    out.extend_from_slice(payload);
    out.extend_from_slice(&checksum(payload).to_be_bytes());
    Ok(out)
}

/// Cuts a byte stream into packets. A packet with a bad count or checksum, or bytes that are
/// no packet at all, are skipped (resynchronising at the next header) and counted.
#[derive(Debug, Default)]
pub struct Decoder {
    buf: StreamBuf,
}

impl Decoder {
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.push(bytes);
    }

    /// Corrupt packets and runs of stray bytes seen so far.
    pub fn faults(&self) -> u64 {
        self.buf.faults()
    }

    pub fn clear(&mut self) {
        self.buf.clear();
    }

    /// Bytes held for a message not yet whole (bounded: see the fuzz targets).
    pub fn buffered(&self) -> usize {
        self.buf.bytes().len()
    }

    /// The payload of the next whole, intact packet, if one has arrived.
    pub fn next_packet(&mut self) -> Option<Vec<u8>> {
        loop {
            let buf = self.buf.bytes();
            let start = buf.windows(2).position(|w| w == HEADER);
            let skip = match start {
                Some(s) => s,
                // Keep a trailing 0xFA: it may be the first half of a header.
                None => buf.len() - usize::from(buf.last() == Some(&HEADER[0])),
            };
            self.buf.skip(skip);
            start?;
            let buf = self.buf.bytes();
            if buf.len() < 3 {
                return None;
            }
            let count = usize::from(buf[2]);
            if !(3..=MAX_COUNT).contains(&count) {
                self.buf.reject();
                continue;
            }
            if buf.len() < 3 + count {
                return None;
            }
            let sent = u16::from_be_bytes([buf[1 + count], buf[2 + count]]);
            if checksum(&buf[3..1 + count]) != sent {
                self.buf.reject();
                continue;
            }
            let packet = self.buf.take(3 + count);
            return Some(packet[3..1 + count].to_vec());
        }
    }
}
