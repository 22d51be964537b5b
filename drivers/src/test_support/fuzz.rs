//! The fuzz targets' shared settings (docs/fuzzing.md).
//!
//! A fuzz target is a property test named `fuzz_*`, next to the parser it feeds. Each one
//! runs [`cases`] inputs: a few hundred by default, so the whole set stays short in CI;
//! `FUZZ_CASES=1000000` runs them for hours. [`within`] turns a hang or a runaway loop on
//! one input into a failed case instead of a stuck test.

use std::sync::mpsc;
use std::time::Duration;

use proptest::test_runner::Config;

/// Inputs per target when `FUZZ_CASES` is not set.
pub const DEFAULT_CASES: u32 = 256;

/// How long one input may take before it counts as a hang. Inputs are at most kilobytes
/// and parse in micro- to milliseconds; this is three orders of magnitude above that, so a
/// loaded machine does not trip it, and a loop that never ends does.
pub const HANG_LIMIT: Duration = Duration::from_secs(10);

/// `FUZZ_CASES`, or [`DEFAULT_CASES`].
pub fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(DEFAULT_CASES)
}

/// The proptest configuration of every fuzz target: [`cases`] inputs, no failure files.
pub fn config() -> Config {
    Config {
        cases: cases(),
        failure_persistence: None,
        ..Config::default()
    }
}

/// Runs `f` on its own thread; panics (failing the case) if it panicked or took longer
/// than [`HANG_LIMIT`]. A hung thread is left behind: the test has failed anyway.
pub fn within<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = mpsc::sync_channel(1);
    let worker = std::thread::spawn(move || {
        let _ = tx.send(f());
    });
    match rx.recv_timeout(HANG_LIMIT) {
        Ok(value) => {
            let _ = worker.join();
            value
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => match worker.join() {
            Err(panic) => std::panic::resume_unwind(panic),
            Ok(()) => panic!("{what}: the worker ended without a result"),
        },
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("{what}: no answer within {HANG_LIMIT:?} (a hang on this input)")
        }
    }
}

/// `wire` cut into consecutive pieces of the given sizes (each at least 1 byte; the last
/// piece takes what is left), as bytes arrive from a link: framers are fed each piece.
pub fn pieces<'a>(wire: &'a [u8], sizes: &'a [usize]) -> impl Iterator<Item = &'a [u8]> + 'a {
    let mut rest = wire;
    let mut sizes = sizes.iter().copied();
    std::iter::from_fn(move || {
        if rest.is_empty() {
            return None;
        }
        let n = sizes.next().unwrap_or(usize::MAX).clamp(1, rest.len());
        let (now, later) = rest.split_at(n);
        rest = later;
        Some(now)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn within_returns_the_value_and_passes_panics_on() {
        assert_eq!(within("add", || 1 + 1), 2);
        let caught = std::panic::catch_unwind(|| within("boom", || panic!("boom")));
        assert!(caught.is_err());
    }

    #[test]
    fn pieces_cover_the_wire_in_order() {
        let wire = [1u8, 2, 3, 4, 5, 6];
        let cut: Vec<&[u8]> = pieces(&wire, &[2, 0, 1]).collect();
        assert_eq!(cut, vec![&[1, 2][..], &[3], &[4], &[5, 6]]);
        assert_eq!(pieces(&[], &[3]).count(), 0);
    }
}
