//! How the camera link stands, written by the grab thread and read by `health()`.

use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::health::{DeviceHealth, LinkState};

/// The device name in [`DriverHealth`](crate::DriverHealth).
pub const DEVICE: &str = "camera";

#[derive(Debug, Default)]
struct State {
    open: bool,
    last_error: Option<String>,
    reconnect_attempts: u32,
    faults: u64,
    /// When the source was opened or last gave a frame.
    last_frame: Option<Instant>,
    /// Whether the last report was Silent, so that each silence counts as one fault.
    silent: bool,
}

#[derive(Debug)]
pub(super) struct LinkCell {
    source: String,
    silent_timeout: Duration,
    state: Mutex<State>,
}

impl LinkCell {
    pub fn new(source: &str, silent_timeout: Duration) -> Self {
        Self {
            source: source.to_owned(),
            silent_timeout,
            state: Mutex::new(State {
                last_error: Some(format!("camera {source}: opening")),
                ..State::default()
            }),
        }
    }

    fn with<R>(&self, f: impl FnOnce(&mut State) -> R) -> R {
        f(&mut self.state.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Opening failed, or the open source failed: reopening, with backoff. The error is
    /// worded to name the source.
    pub fn failed(&self, error: String) {
        let error = if error.contains(&self.source) {
            error
        } else {
            format!("camera {}: {error}", self.source)
        };
        self.with(|s| {
            if s.open {
                s.faults += 1;
            }
            s.open = false;
            s.reconnect_attempts += 1;
            s.last_error = Some(error);
        });
    }

    pub fn opened(&self, at: Instant) {
        self.with(|s| {
            s.open = true;
            s.reconnect_attempts = 0;
            s.last_frame = Some(at);
        });
    }

    pub fn frame(&self, at: Instant) {
        self.with(|s| s.last_frame = Some(at));
    }

    pub fn health(&self, now: Instant) -> DeviceHealth {
        self.with(|s| {
            let quiet = s
                .last_frame
                .map_or(Duration::ZERO, |t| now.saturating_duration_since(t));
            let silent = s.open && quiet > self.silent_timeout;
            if silent && !s.silent {
                s.faults += 1;
                s.last_error = Some(format!(
                    "camera {}: no frame for {:.1} s",
                    self.source,
                    quiet.as_secs_f64()
                ));
            }
            s.silent = silent;
            let state = match (s.open, silent) {
                (false, _) => LinkState::Connecting,
                (true, true) => LinkState::Silent,
                (true, false) => LinkState::Up,
            };
            DeviceHealth {
                device: DEVICE.to_owned(),
                state,
                last_error: s.last_error.clone(),
                reconnect_attempts: s.reconnect_attempts,
                faults: s.faults,
                frames: None,
                power: None,
            }
        })
    }
}
