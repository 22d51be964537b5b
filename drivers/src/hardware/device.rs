//! What the device threads share with the driver: the clock, each device's health, the
//! events they send, the stop flag, and the reconnection backoff.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use super::config::Backoff;
use crate::health::{DeviceHealth, LinkState, PowerHealth};
use crate::types::{LaserScan, Odometry};

/// Every read waits at most this long, so threads notice a stop quickly.
pub const READ_TIMEOUT: Duration = Duration::from_millis(20);

/// The driver's monotonic clock: seconds since the driver started.
#[derive(Debug, Clone, Copy)]
pub struct Clock {
    start: Instant,
}

impl Clock {
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }

    pub fn now_s(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

impl Default for Clock {
    fn default() -> Self {
        Self::new()
    }
}

/// What a device thread reports.
#[derive(Debug, Clone)]
pub enum Event {
    Odometry(Odometry),
    /// A valid scan, stamped; its `pose_in_odom` is filled by the driver.
    Scan(LaserScan),
    Head {
        stamp_s: f64,
        pan_rad: f64,
        tilt_rad: f64,
    },
}

/// One device's health, written by its thread, read by `health()`.
#[derive(Debug)]
pub struct HealthCell(Mutex<DeviceHealth>);

impl HealthCell {
    pub fn new(device: &str) -> Self {
        let mut h = DeviceHealth::up(device);
        h.state = LinkState::Connecting;
        Self(Mutex::new(h))
    }

    fn with<R>(&self, f: impl FnOnce(&mut DeviceHealth) -> R) -> R {
        // A panicking device thread cannot leave the health half-written in a way that
        // matters; keep reading it.
        let mut g = self.0.lock().unwrap_or_else(|e| e.into_inner());
        f(&mut g)
    }

    pub fn get(&self) -> DeviceHealth {
        self.with(|h| h.clone())
    }

    pub fn state(&self) -> LinkState {
        self.with(|h| h.state)
    }

    pub fn set_up(&self) {
        self.with(|h| {
            h.state = LinkState::Up;
            h.reconnect_attempts = 0;
        });
    }

    /// A fault: counted, worded, and the state it leaves the link in.
    pub fn fault(&self, state: LinkState, message: String) {
        tracing::warn!(device = %self.with(|h| h.device.clone()), %message, "device fault");
        self.with(|h| {
            h.state = state;
            h.faults += 1;
            h.last_error = Some(message);
        });
    }

    /// A fault that leaves the link as it is (a corrupt packet skipped, a device error).
    pub fn note(&self, message: String) {
        let state = self.state();
        self.fault(state, message);
    }

    /// The base's latest power report; a new warning (battery low, fault flags) is also
    /// noted as a fault, once, so that it reaches `last_error` and the operator.
    pub fn set_power(&self, power: PowerHealth) {
        // What makes a warning: a low battery, the fault flags (not the voltage, which moves).
        let key = |p: &PowerHealth| (p.low_battery, p.fault_flags.unwrap_or(0));
        let now = key(&power);
        let warning = power.warning();
        let before = self.with(|h| h.power.replace(power).map(|p| key(&p)));
        if let Some(w) = warning.filter(|_| before != Some(now)) {
            let device = self.with(|h| h.device.clone());
            self.note(format!("{device}: {w}"));
        }
    }

    pub fn attempt(&self) {
        self.with(|h| h.reconnect_attempts += 1);
    }
}

/// What every device thread holds.
#[derive(Debug, Clone)]
pub struct DeviceContext {
    pub clock: Clock,
    pub stop: Arc<AtomicBool>,
    pub health: Arc<HealthCell>,
    pub events: SyncSender<Event>,
    pub backoff: Backoff,
}

impl DeviceContext {
    pub fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Sends without blocking: a driver that does not poll loses frames, not the device.
    pub fn emit(&self, event: Event) {
        if let Err(TrySendError::Full(_)) = self.events.try_send(event) {
            tracing::debug!("driver not polling: frame dropped");
        }
    }

    /// Sleeps `seconds` in short slices, calling `tick` in each; false if stopping.
    pub fn wait(&self, seconds: f64, mut tick: impl FnMut()) -> bool {
        let until = Instant::now() + Duration::from_secs_f64(seconds.max(0.0));
        while Instant::now() < until {
            if self.stopping() {
                return false;
            }
            tick();
            std::thread::sleep(READ_TIMEOUT.min(until.saturating_duration_since(Instant::now())));
        }
        !self.stopping()
    }
}

/// Exponential backoff between connection attempts.
#[derive(Debug, Clone)]
pub struct Retry {
    config: Backoff,
    next_s: f64,
}

impl Retry {
    pub fn new(config: Backoff) -> Self {
        Self {
            config,
            next_s: config.initial_s,
        }
    }

    pub fn reset(&mut self) {
        self.next_s = self.config.initial_s;
    }

    /// The wait before the next attempt; doubles each call up to `max_s`.
    pub fn next_delay_s(&mut self) -> f64 {
        let d = self.next_s;
        self.next_s = (self.next_s * 2.0).min(self.config.max_s);
        d
    }
}

/// Tracks silence: the time of the last good data.
#[derive(Debug, Clone, Copy)]
pub struct Silence {
    pub last_data_s: f64,
    pub timeout_s: f64,
}

impl Silence {
    /// How long a silence may last before the link is dropped and reopened.
    pub const RECONNECT_FACTOR: f64 = 4.0;

    pub fn silent_for_s(&self, now_s: f64) -> f64 {
        now_s - self.last_data_s
    }
}

/// Why a device session ended.
#[derive(Debug)]
pub enum End {
    Stopped,
    /// The link is to be dropped and reopened; the message names the fault.
    Fault(String),
}

/// Connects, runs `session` on the link, and on any fault reconnects with backoff, until
/// the driver stops. `idle` runs while waiting (the base drains its commands there).
pub fn run_device(
    ctx: &DeviceContext,
    link_config: &super::link::LinkConfig,
    mut session: impl FnMut(&mut super::link::Link, &mut Retry) -> End,
    mut idle: impl FnMut(),
) {
    let mut retry = Retry::new(ctx.backoff);
    let device = ctx.health.get().device;
    let timeout = Duration::from_secs_f64(ctx.backoff.handshake_timeout_s);
    while !ctx.stopping() {
        ctx.health.attempt();
        match super::link::Link::open(link_config, timeout, READ_TIMEOUT) {
            Ok(mut link) => match session(&mut link, &mut retry) {
                End::Stopped => return,
                End::Fault(message) => ctx.health.fault(
                    LinkState::Connecting,
                    format!("{device} {link_config}: {message}"),
                ),
            },
            Err(e) => ctx
                .health
                .fault(LinkState::Connecting, format!("{device} {e}")),
        }
        if !ctx.wait(retry.next_delay_s(), &mut idle) {
            return;
        }
    }
}
