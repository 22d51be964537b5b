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

#[cfg(test)]
mod fuzz_tests {
    use proptest::prelude::*;

    use super::*;
    use crate::test_support::fuzz;

    #[derive(Debug, Clone)]
    enum Op {
        Push(Vec<u8>),
        Skip(usize),
        Reject,
        Take(usize),
        Clear,
    }

    fn op() -> impl Strategy<Value = Op> {
        prop_oneof![
            3 => proptest::collection::vec(any::<u8>(), 0..40).prop_map(Op::Push),
            2 => any::<usize>().prop_map(Op::Skip),
            1 => Just(Op::Reject),
            2 => any::<usize>().prop_map(Op::Take),
            1 => Just(Op::Clear),
        ]
    }

    /// The framers call skip, take and reject only within what is buffered; any sequence
    /// of such calls keeps the bytes those of a plain model, and a run of skips and
    /// rejects counts as the documented faults.
    fn run(ops: Vec<Op>) -> Result<(), TestCaseError> {
        let mut b = StreamBuf::default();
        let (mut model, mut faults, mut junk) = (Vec::<u8>::new(), 0u64, false);
        for op in ops {
            match op {
                Op::Push(bytes) => {
                    b.push(&bytes);
                    model.extend_from_slice(&bytes);
                }
                Op::Skip(n) => {
                    let n = n % (model.len() + 1);
                    b.skip(n);
                    model.drain(..n);
                    if n > 0 && !junk {
                        (faults, junk) = (faults + 1, true);
                    }
                }
                Op::Reject if !model.is_empty() => {
                    b.reject();
                    model.remove(0);
                    (faults, junk) = (faults + 1, true);
                }
                Op::Reject => {}
                Op::Take(n) => {
                    let n = n % (model.len() + 1);
                    let taken: Vec<u8> = model.drain(..n).collect();
                    prop_assert_eq!(b.take(n), taken);
                    junk = false;
                }
                Op::Clear => {
                    b.clear();
                    model.clear();
                    junk = false;
                }
            }
            prop_assert_eq!(b.bytes(), &model[..]);
            prop_assert_eq!(b.faults(), faults);
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(fuzz::config())]

        #[test]
        fn fuzz_stream_buf_ops_match_a_model(ops in proptest::collection::vec(op(), 0..60)) {
            fuzz::within("stream_buf ops", move || run(ops))?;
        }
    }
}
