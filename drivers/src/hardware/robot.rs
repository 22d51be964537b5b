//! [`HardwareRobot`]: a [`RobotDriver`] over a P2OS base, a SICK laser and an optional VISCA
//! head, each on its own thread owning its link, all talking to the driver through bounded
//! channels. Dropping the driver stops and joins the threads.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;
use std::thread::JoinHandle;

use super::base::{self, BaseCommand, BaseInbox};
use super::config::{ConfigError, HardwareConfig};
use super::device::{Clock, DeviceContext, Event, HealthCell};
use super::{head, laser};
use crate::driver::{DriverError, RobotDriver};
use crate::health::DriverHealth;
use crate::scan_guard::ScanGuard;
use crate::spec::RobotSpec;
use crate::stamped_history::StampedHistory;
use crate::types::{ActuatorCommand, CameraState, LaserScan, Pose2, SensorFrame, VelocityCommand};

/// Frames waiting for the driver; at 10 Hz odometry, 25 Hz scans and 10 Hz head, many seconds.
const EVENT_QUEUE: usize = 1024;
const COMMAND_QUEUE: usize = 32;
/// Odometry poses kept: 5 s of SIPs at 20 Hz, far more than a frame waits for its pose.
const ODOM_CAPACITY: usize = 100;

/// Why the driver could not start.
#[derive(Debug, thiserror::Error)]
pub enum HardwareError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("cannot start the {device} thread: {source}")]
    Thread {
        device: &'static str,
        source: std::io::Error,
    },
}

/// A frame waiting for odometry at or after its stamp.
#[derive(Debug)]
enum Pending {
    Scan(LaserScan),
    Head(CameraState),
}

impl Pending {
    fn stamp_s(&self) -> f64 {
        match self {
            Self::Scan(s) => s.stamp_s,
            Self::Head(c) => c.stamp_s,
        }
    }
}

/// The real robot.
#[derive(Debug)]
pub struct HardwareRobot {
    spec: RobotSpec,
    clock: Clock,
    stop: Arc<AtomicBool>,
    base: SyncSender<BaseCommand>,
    stop_overflow: Arc<AtomicBool>,
    head: Option<(SyncSender<f64>, f64, f64)>,
    events: Receiver<Event>,
    health: Vec<Arc<HealthCell>>,
    threads: Vec<JoinHandle<()>>,
    /// Odometry poses, to place scans and head angles at their stamps.
    history: StampedHistory<Pose2>,
    pending: Vec<Pending>,
    max_linear_m_s: f64,
    max_angular_rad_s: f64,
    /// Too many unknown readings ahead slow or stop the robot (drivers' shared rule).
    guard: ScanGuard,
    /// The last velocity asked for, clamped, and when: sent again under a tighter guard
    /// while the base's watchdog would still follow it.
    requested: VelocityCommand,
    requested_at_s: f64,
    command_timeout_s: f64,
}

impl HardwareRobot {
    /// Validates `config` and starts the device threads; they connect (and reconnect) on
    /// their own, so this returns at once and `health()` tells when everything is up.
    pub fn new(config: HardwareConfig) -> Result<Self, HardwareError> {
        config.validate()?;
        let clock = Clock::new();
        let stop = Arc::new(AtomicBool::new(false));
        let (event_tx, events) = sync_channel(EVENT_QUEUE);
        let base_health = Arc::new(HealthCell::new("base"));
        let laser_health = Arc::new(HealthCell::new("laser"));
        let head_health = config
            .head
            .as_ref()
            .map(|_| Arc::new(HealthCell::new("head")));
        let ctx = |health: &Arc<HealthCell>| DeviceContext {
            clock,
            stop: stop.clone(),
            health: health.clone(),
            events: event_tx.clone(),
            backoff: config.backoff,
        };
        let mut spec = config.spec.clone();
        let units = config.laser.model.units();
        spec.laser.laser_in_robot = config.laser.laser_in_robot;
        spec.laser.range_max_m = spec.laser.range_max_m.min(units.range_max_m);
        spec.laser.range_min_m = spec
            .laser
            .range_min_m
            .max(units.range_min_m)
            .min(spec.laser.range_max_m);

        let mut robot = Self {
            max_linear_m_s: spec.max_linear_m_s.min(config.limits.max_linear_m_s),
            max_angular_rad_s: spec.max_angular_rad_s.min(config.limits.max_angular_rad_s),
            spec,
            clock,
            stop: stop.clone(),
            base: sync_channel(1).0,
            stop_overflow: Arc::new(AtomicBool::new(false)),
            head: None,
            events,
            health: vec![base_health.clone(), laser_health.clone()],
            threads: Vec::new(),
            history: StampedHistory::with_capacity(ODOM_CAPACITY),
            pending: Vec::new(),
            guard: ScanGuard::default(),
            requested: VelocityCommand::STOP,
            requested_at_s: f64::NEG_INFINITY,
            command_timeout_s: config.command_timeout_s,
        };
        // From here on, an error drops `robot`, which stops and joins what was started.
        let spawn = |name: &'static str, f: Box<dyn FnOnce() + Send>| {
            std::thread::Builder::new()
                .name(format!("hw-{name}"))
                .spawn(f)
                .map_err(|source| HardwareError::Thread {
                    device: name,
                    source,
                })
        };
        let laser_ctx = ctx(&laser_health);
        let laser_config = config.laser.clone();
        robot.threads.push(spawn(
            "laser",
            Box::new(move || laser::run(laser_ctx, laser_config)),
        )?);
        if let (Some(h), Some(health)) = (config.head.clone(), head_health.clone()) {
            let (tx, rx) = sync_channel(COMMAND_QUEUE);
            let units = h.model.units();
            let cam = &robot.spec.camera;
            let min = cam.pan_min_rad.max(-units.pan_max_rad());
            let max = cam.pan_max_rad.min(units.pan_max_rad()).max(min);
            robot.head = Some((tx, min, max));
            robot.health.push(health.clone());
            let head_ctx = ctx(&health);
            robot
                .threads
                .push(spawn("head", Box::new(move || head::run(head_ctx, h, rx)))?);
        }
        let (tx, rx) = sync_channel(COMMAND_QUEUE);
        robot.base = tx;
        let inbox = BaseInbox {
            commands: rx,
            stop_overflow: robot.stop_overflow.clone(),
        };
        let others: Vec<_> = robot.health[1..].to_vec();
        let base_ctx = ctx(&base_health);
        let (base_config, timeout_s) = (config.base.clone(), config.command_timeout_s);
        robot.threads.push(spawn(
            "base",
            Box::new(move || base::run(base_ctx, base_config, inbox, others, timeout_s)),
        )?);
        Ok(robot)
    }

    /// Never fails for a full queue (the base thread is busy connecting): a velocity is
    /// then dropped (the watchdog covers it), a stop is flagged and still applied.
    fn send_base(&self, c: BaseCommand) -> Result<(), DriverError> {
        match self.base.try_send(c) {
            Ok(()) => Ok(()),
            Err(TrySendError::Full(BaseCommand::Stop)) => {
                self.stop_overflow.store(true, Ordering::Relaxed);
                Ok(())
            }
            Err(TrySendError::Full(_)) => {
                tracing::debug!("base command queue full: velocity dropped");
                Ok(())
            }
            Err(TrySendError::Disconnected(_)) => {
                Err(DriverError::Disconnected("base thread has ended".into()))
            }
        }
    }

    /// Feeds a scan to the guard; a change is noted on the laser, and a tighter limit goes to
    /// the base at once rather than with the next command (only for a request the base's
    /// watchdog still follows: a stale one must not start the robot again).
    fn judge(&mut self, scan: &LaserScan) -> Result<(), DriverError> {
        let Some(ahead) = self.guard.observe(scan) else {
            return Ok(());
        };
        // The laser's cell is the second (`new` pushes base, laser, then head).
        if let Some(laser) = self.health.get(1) {
            laser.note(format!("laser: {}", ahead.describe()));
        }
        let limited = self.guard.limit(self.requested);
        let fresh = self.clock.now_s() - self.requested_at_s <= self.command_timeout_s;
        if limited != self.requested && fresh {
            self.send_base(BaseCommand::Velocity(limited))?;
        }
        Ok(())
    }

    /// Moves pending frames whose pose is known (or will never be) to `frames`.
    fn release(&mut self, frames: &mut Vec<SensorFrame>) {
        let now_s = self.clock.now_s();
        let latest = self.history.latest_stamp_s();
        let mut keep = Vec::new();
        for p in self.pending.drain(..) {
            let stamp_s = p.stamp_s();
            let covered = latest.is_some_and(|l| l >= stamp_s);
            // Waiting longer than the gap would not help: the newest pose would be too old.
            if !covered && now_s - stamp_s <= self.history.max_gap_s() {
                keep.push(p);
                continue;
            }
            let pose = match self.history.at(stamp_s) {
                Ok(pose) => pose,
                Err(why) => {
                    tracing::debug!(stamp_s, %why, "no odometry near the frame: dropped");
                    continue;
                }
            };
            frames.push(match p {
                Pending::Scan(mut s) => {
                    s.pose_in_odom = pose;
                    SensorFrame::Laser(s)
                }
                Pending::Head(mut c) => {
                    c.pose_in_odom = pose.compose(&self.spec.camera.head_in_robot);
                    SensorFrame::Camera(c)
                }
            });
        }
        self.pending = keep;
    }
}

impl RobotDriver for HardwareRobot {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn now_s(&self) -> f64 {
        self.clock.now_s()
    }

    fn send(&mut self, command: &ActuatorCommand) -> Result<(), DriverError> {
        match *command {
            ActuatorCommand::Velocity(v) => {
                self.requested = v.clamped(self.max_linear_m_s, self.max_angular_rad_s);
                self.requested_at_s = self.clock.now_s();
                self.send_base(BaseCommand::Velocity(self.guard.limit(self.requested)))
            }
            ActuatorCommand::Stop => {
                self.requested = VelocityCommand::STOP;
                self.send_base(BaseCommand::Stop)
            }
            ActuatorCommand::Pan { pan_rad } => {
                let Some((tx, min, max)) = &self.head else {
                    return Err(DriverError::Rejected("no pan-tilt head configured".into()));
                };
                if !pan_rad.is_finite() {
                    return Err(DriverError::Rejected(format!("pan angle {pan_rad}")));
                }
                match tx.try_send(pan_rad.clamp(*min, *max)) {
                    Ok(()) => Ok(()),
                    // The head thread is reconnecting; camera frames report where it points.
                    Err(TrySendError::Full(_)) => {
                        tracing::debug!("head command queue full: pan dropped");
                        Ok(())
                    }
                    Err(TrySendError::Disconnected(_)) => {
                        Err(DriverError::Disconnected("head thread has ended".into()))
                    }
                }
            }
        }
    }

    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        let first = frames.len();
        while let Ok(event) = self.events.try_recv() {
            match event {
                Event::Odometry(o) => {
                    self.history.push(o.stamp_s, o.pose);
                    frames.push(SensorFrame::Odometry(o));
                }
                Event::Scan(s) => {
                    self.judge(&s)?;
                    self.pending.push(Pending::Scan(s));
                }
                Event::Head {
                    stamp_s,
                    pan_rad,
                    tilt_rad,
                } => self.pending.push(Pending::Head(CameraState {
                    stamp_s,
                    pan_rad,
                    tilt_rad,
                    pose_in_odom: Default::default(),
                })),
            }
        }
        self.release(frames);
        frames[first..].sort_by(|a, b| a.stamp_s().total_cmp(&b.stamp_s()));
        Ok(())
    }

    fn health(&self) -> DriverHealth {
        DriverHealth {
            devices: self.health.iter().map(|h| h.get()).collect(),
        }
    }

    /// The base thread's own queue, as `send` uses it: a full queue raises the overflow flag,
    /// which the base thread turns into a stop.
    fn stop_handle(&self) -> Option<crate::StopHandle> {
        let (base, overflow) = (self.base.clone(), self.stop_overflow.clone());
        Some(crate::StopHandle::new(move || {
            match base.try_send(BaseCommand::Stop) {
                Ok(()) => true,
                Err(TrySendError::Full(_)) => {
                    overflow.store(true, Ordering::Relaxed);
                    true
                }
                Err(TrySendError::Disconnected(_)) => false,
            }
        }))
    }
}

impl Drop for HardwareRobot {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            // A device thread that panicked has nothing left to clean up.
            let _ = t.join();
        }
    }
}
