//! The byte buffer under every framer (P2OS, SICK CoLa, VISCA): bytes come in as they
//! arrive; the framer finds a message in them, takes it, or skips what is not one. Stray
//! bytes count as one fault per run, so a burst of noise is one fault, not hundreds.

#[derive(Debug, Default)]
pub struct StreamBuf {
    buf: Vec<u8>,
    faults: u64,
    /// Inside a run of skipped bytes (already counted).
    junk: bool,
}

impl StreamBuf {
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    pub fn bytes(&self) -> &[u8] {
        &self.buf
    }

    /// Corrupt messages and runs of stray bytes seen so far.
    pub fn faults(&self) -> u64 {
        self.faults
    }

    /// Forgets what is buffered (a new connection); the count stays.
    pub fn clear(&mut self) {
        self.buf.clear();
        self.junk = false;
    }

    /// Drops `n` stray bytes; the run they belong to counts once.
    pub fn skip(&mut self, n: usize) {
        if n > 0 {
            self.buf.drain(..n);
            if !self.junk {
                self.junk = true;
                self.faults += 1;
            }
        }
    }

    /// Drops the first byte of a message found corrupt: counted whatever came before.
    pub fn reject(&mut self) {
        self.faults += 1;
        self.junk = true;
        self.buf.drain(..1);
    }

    /// Takes the first `n` bytes: a whole message, which ends any run of junk.
    pub fn take(&mut self, n: usize) -> Vec<u8> {
        self.junk = false;
        self.buf.drain(..n).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_of_junk_is_one_fault_and_a_rejected_message_one_more() {
        let mut b = StreamBuf::default();
        b.push(b"xxxxOKyy");
        b.skip(2);
        b.skip(2);
        assert_eq!(b.faults(), 1);
        assert_eq!(b.take(2), b"OK");
        b.skip(1);
        assert_eq!(b.faults(), 2);
        b.reject();
        assert_eq!((b.faults(), b.bytes()), (3, &b""[..]));
    }
}
