//! The emergency stop, shared by whoever can press it and whoever delivers it.
//!
//! [`EstopLatch`] is set by the operator (an HTTP handler, a signal) from any thread and read
//! by the thread that drives the robot. A driver that can stop its base from any thread
//! offers a [`StopHandle`] ([`RobotDriver::stop_handle`](crate::RobotDriver::stop_handle)):
//! the press then reaches the robot at once, whatever the driving thread is busy with. The
//! latch records when it was engaged and when the first `Stop` reached the driver, so the
//! delay is measured on every press.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

/// Stops a robot's base from any thread: what a driver's own command path does with
/// `ActuatorCommand::Stop`, without the driver's `&mut`. Returns whether the stop was handed
/// to the device (a link that is down cannot take it; its device stops itself).
#[derive(Clone)]
pub struct StopHandle(Arc<dyn Fn() -> bool + Send + Sync>);

impl StopHandle {
    pub fn new(stop: impl Fn() -> bool + Send + Sync + 'static) -> Self {
        Self(Arc::new(stop))
    }

    pub fn stop(&self) -> bool {
        (self.0)()
    }
}

impl std::fmt::Debug for StopHandle {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("StopHandle")
    }
}

#[derive(Debug, Default, Clone, Copy)]
struct Timing {
    engaged_at: Option<Instant>,
    delivered_at: Option<Instant>,
}

/// The emergency stop's latch: engaged until released, with the time it took to reach the
/// robot.
#[derive(Debug, Default)]
pub struct EstopLatch {
    engaged: AtomicBool,
    timing: Mutex<Timing>,
}

impl EstopLatch {
    pub fn new() -> Self {
        Self::default()
    }

    /// Engages the latch; returns true when it was not engaged before. Never blocks for
    /// longer than another thread's bookkeeping (no lock is held across any work).
    pub fn engage(&self) -> bool {
        let newly = !self.engaged.swap(true, Ordering::SeqCst);
        if newly {
            *self.timing() = Timing {
                engaged_at: Some(Instant::now()),
                delivered_at: None,
            };
        }
        newly
    }

    /// Engages the latch and, when the robot's driver offers a [`StopHandle`], stops the
    /// base from this thread at once.
    pub fn engage_and_stop(&self, handle: Option<&StopHandle>) -> bool {
        let newly = self.engage();
        if let Some(h) = handle {
            if h.stop() {
                self.mark_delivered();
            }
        }
        newly
    }

    pub fn release(&self) {
        self.engaged.store(false, Ordering::SeqCst);
    }

    pub fn is_engaged(&self) -> bool {
        self.engaged.load(Ordering::SeqCst)
    }

    /// A `Stop` has reached the driver since the latch was engaged (only the first counts).
    pub fn mark_delivered(&self) {
        let mut t = self.timing();
        if t.engaged_at.is_some() && t.delivered_at.is_none() {
            t.delivered_at = Some(Instant::now());
        }
    }

    /// From the last engagement to the first `Stop` handed to the driver; `None` while it
    /// has not been delivered (or never engaged).
    pub fn delivery_delay(&self) -> Option<Duration> {
        let t = *self.timing();
        Some(t.delivered_at?.saturating_duration_since(t.engaged_at?))
    }

    fn timing(&self) -> std::sync::MutexGuard<'_, Timing> {
        // The timing is two instants: a panic elsewhere cannot leave it inconsistent.
        self.timing.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicUsize;

    #[test]
    fn engage_release_and_delivery_delay() {
        let latch = EstopLatch::new();
        assert!(!latch.is_engaged());
        assert_eq!(latch.delivery_delay(), None);
        latch.mark_delivered(); // not engaged: nothing to deliver
        assert_eq!(latch.delivery_delay(), None);
        assert!(latch.engage());
        assert!(!latch.engage(), "a second press is harmless");
        assert!(latch.is_engaged());
        assert_eq!(latch.delivery_delay(), None);
        latch.mark_delivered();
        let first = latch.delivery_delay().unwrap();
        latch.mark_delivered();
        assert_eq!(
            latch.delivery_delay(),
            Some(first),
            "only the first stop counts"
        );
        latch.release();
        assert!(!latch.is_engaged());
        assert!(latch.engage(), "engaged anew after a release");
        assert_eq!(latch.delivery_delay(), None);
    }

    #[test]
    fn a_stop_handle_delivers_at_the_press() {
        let stops = Arc::new(AtomicUsize::new(0));
        let counted = stops.clone();
        let handle = StopHandle::new(move || {
            counted.fetch_add(1, Ordering::SeqCst);
            true
        });
        let latch = EstopLatch::new();
        latch.engage_and_stop(Some(&handle));
        assert_eq!(stops.load(Ordering::SeqCst), 1);
        assert!(latch.delivery_delay().is_some());
        let refused = StopHandle::new(|| false);
        let latch = EstopLatch::new();
        latch.engage_and_stop(Some(&refused));
        assert_eq!(
            latch.delivery_delay(),
            None,
            "a link that is down took nothing"
        );
    }
}
