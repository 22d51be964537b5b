//! Telegram framing. CoLa A: `STX (0x02) text ETX (0x03)`, no checksum. CoLa B: `02 02 02 02`,
//! payload length (4 bytes, big-endian), payload, one checksum byte (XOR of the payload).
//! Corrupt telegrams and stray bytes are skipped up to the next start and counted.

use super::Dialect;
use crate::hardware::stream_buf::StreamBuf;

pub const STX: u8 = 0x02;
pub const ETX: u8 = 0x03;
pub const COLA_B_START: [u8; 4] = [0x02; 4];
/// Longest telegram accepted; far above any scan (an LMS1xx scan with RSSI is about 5 kB),
/// it bounds the buffer when a stream is garbage.
pub const MAX_TELEGRAM: usize = 65_536;

pub fn xor_checksum(payload: &[u8]) -> u8 {
    payload.iter().fold(0, |a, b| a ^ b)
}

/// The framed telegram for `payload`.
pub fn frame(dialect: Dialect, payload: &[u8]) -> Vec<u8> {
    match dialect {
        Dialect::ColaA => [&[STX][..], payload, &[ETX]].concat(),
        Dialect::ColaB => {
            // Our payloads are a few kB at most; a longer one is a caller bug and is cut.
            let len = u32::try_from(payload.len()).unwrap_or(u32::MAX);
            let mut out = COLA_B_START.to_vec();
            out.extend_from_slice(&len.to_be_bytes());
            out.extend_from_slice(payload);
            out.push(xor_checksum(payload));
            out
        }
    }
}

/// Cuts a stream of one dialect into telegram payloads.
#[derive(Debug)]
pub struct Decoder {
    dialect: Dialect,
    buf: StreamBuf,
}

impl Decoder {
    pub fn new(dialect: Dialect) -> Self {
        Self {
            dialect,
            buf: StreamBuf::default(),
        }
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.push(bytes);
    }

    /// Corrupt telegrams and runs of stray bytes seen so far.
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

    pub fn next_telegram(&mut self) -> Option<Vec<u8>> {
        match self.dialect {
            Dialect::ColaA => self.next_a(),
            Dialect::ColaB => self.next_b(),
        }
    }

    fn next_a(&mut self) -> Option<Vec<u8>> {
        loop {
            let Some(start) = self.buf.bytes().iter().position(|&b| b == STX) else {
                self.buf.skip(self.buf.bytes().len());
                return None;
            };
            self.buf.skip(start);
            let body = &self.buf.bytes()[1..];
            match body.iter().position(|&b| b == STX || b == ETX) {
                Some(i) if body[i] == ETX => {
                    let telegram = self.buf.take(i + 2);
                    return Some(telegram[1..=i].to_vec());
                }
                // A new start before the end: the first telegram was cut short.
                Some(i) => self.buf.skip(i + 1),
                None if self.buf.bytes().len() > MAX_TELEGRAM => self.buf.skip(1),
                None => return None,
            }
        }
    }

    fn next_b(&mut self) -> Option<Vec<u8>> {
        loop {
            let buf = self.buf.bytes();
            let Some(start) = buf.windows(4).position(|w| w == COLA_B_START) else {
                let keep = buf.iter().rev().take(3).take_while(|&&b| b == STX).count();
                self.buf.skip(buf.len() - keep);
                return None;
            };
            self.buf.skip(start);
            let buf = self.buf.bytes();
            if buf.len() < 8 {
                return None;
            }
            let len = u32::from_be_bytes([buf[4], buf[5], buf[6], buf[7]]);
            let len = usize::try_from(len).unwrap_or(usize::MAX);
            if len == 0 || len > MAX_TELEGRAM {
                self.buf.skip(1);
                continue;
            }
            if buf.len() < 9 + len {
                return None;
            }
            if xor_checksum(&buf[8..8 + len]) != buf[8 + len] {
                self.buf.skip(1);
                continue;
            }
            let telegram = self.buf.take(9 + len);
            return Some(telegram[8..8 + len].to_vec());
        }
    }
}
