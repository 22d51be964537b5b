//! [`RosbridgeRobot`]: a ROS robot behind rosbridge as a [`RobotDriver`].

use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::{sync_channel, Receiver};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::client::{lock, ClientThread, Context, Mailbox};
use super::clock::{DriverClock, StampMapper};
use super::config::{ConfigError, RosbridgeConfig};
use super::inbound::{Decoder, Inbound};
use super::link_report::{LinkReport, TopicKind};
use super::messages::RosScan;
use super::watchdog::BaseCommand;
use crate::driver::{DriverError, RobotDriver};
use crate::health::DriverHealth;
use crate::scan_guard::ScanGuard;
use crate::spec::{LaserSpec, RobotSpec};
use crate::stamped_history::StampedHistory;
use crate::types::{ActuatorCommand, CameraState, LaserScan, Pose2, SensorFrame, VelocityCommand};

/// Decoded messages waiting for `poll`: a few seconds of a 40 Hz scanner and 50 Hz odometry.
const INBOUND_CAPACITY: usize = 512;
/// A scan waits at most this long (driver time) for odometry at or after its stamp, then
/// takes the newest pose if that is within the history's gap.
const SCAN_HOLD_S: f64 = 0.25;
/// Poses kept; at 50 Hz odometry, 4 s of history, more than any scan waits.
const ODOM_CAPACITY: usize = 200;
/// Scans waiting for odometry at most; older ones are dropped.
const PENDING_SCANS: usize = 32;

/// Why the driver could not start.
#[derive(Debug, thiserror::Error)]
pub enum RosbridgeError {
    #[error(transparent)]
    Config(#[from] ConfigError),
    #[error("rosbridge {url}: cannot start the client thread: {source}")]
    Thread { url: String, source: std::io::Error },
}

/// A ROS robot through a rosbridge v2 server: `sensor_msgs/LaserScan` and
/// `nav_msgs/Odometry` (or TF) in, `geometry_msgs/Twist` out. See `docs/rosbridge.md`.
#[derive(Debug)]
pub struct RosbridgeRobot {
    config: RosbridgeConfig,
    spec: RobotSpec,
    /// Whether `spec.laser` was taken from a scan yet.
    laser_known: bool,
    clock: DriverClock,
    report: Arc<Mutex<LinkReport>>,
    inbound: Receiver<Inbound>,
    mailbox: Arc<Mutex<Mailbox>>,
    mapper: StampMapper,
    /// Odometry poses on the driver clock.
    history: StampedHistory<Pose2>,
    /// Scans (stamp mapped), their mount and arrival, waiting for odometry at their stamp.
    pending: VecDeque<(RosScan, Pose2, f64)>,
    /// Frames read by [`Self::wait_for_laser`], handed out by the next `poll`.
    backlog: Vec<SensorFrame>,
    rejected_commands: u64,
    /// Too many unknown (`null`) readings ahead slow or stop the robot (drivers' shared
    /// rule), with the last clamped velocity asked for and when.
    guard: ScanGuard,
    requested: Option<(VelocityCommand, f64)>,
    // Dropped last (fields drop in order): joins the client thread, which stops the base,
    // unsubscribes and closes the WebSocket.
    _client: ClientThread,
}

impl RosbridgeRobot {
    /// Starts connecting in the background; the link is reported in [`RobotDriver::health`].
    pub fn connect(config: RosbridgeConfig) -> Result<Self, RosbridgeError> {
        config.validate()?;
        let clock = DriverClock::new();
        let topics = Decoder::new(&config).subscriptions;
        let report = Arc::new(Mutex::new(LinkReport::new(
            &config.url,
            topics
                .iter()
                .filter(|s| s.kind != TopicKind::StaticTf)
                .map(|s| (s.kind, s.topic.as_str())),
            config.silence_timeout_s,
        )));
        let (inbound_tx, inbound) = sync_channel(INBOUND_CAPACITY);
        let mailbox = Arc::new(Mutex::new(Mailbox::default()));
        let client = ClientThread::spawn(Context {
            config: config.clone(),
            clock,
            report: report.clone(),
            inbound: inbound_tx,
            mailbox: mailbox.clone(),
            stop: Arc::new(AtomicBool::new(false)),
        })
        .map_err(|source| RosbridgeError::Thread {
            url: config.url.clone(),
            source,
        })?;
        let default = RobotSpec::default();
        let mut spec = RobotSpec {
            radius_m: config.radius_m,
            max_linear_m_s: config.max_linear_m_s,
            max_angular_rad_s: config.max_angular_rad_s,
            laser: LaserSpec {
                laser_in_robot: config.laser_in_robot,
                range_noise_m: 0.0,
                ..default.laser
            },
            camera: config.camera.clone(),
        };
        // A head that cannot be turned has no pan range, or the engine would wait for sweeps.
        if config.pan_command_topic.is_none() {
            spec.camera.pan_min_rad = 0.0;
            spec.camera.pan_max_rad = 0.0;
        }
        Ok(Self {
            config,
            spec,
            laser_known: false,
            clock,
            report,
            inbound,
            mailbox,
            mapper: StampMapper::default(),
            history: StampedHistory::with_capacity(ODOM_CAPACITY),
            pending: VecDeque::new(),
            backlog: Vec::new(),
            rejected_commands: 0,
            guard: ScanGuard::default(),
            requested: None,
            _client: client,
        })
    }

    /// Polls until the first scan arrived, so that [`RobotDriver::spec`] has the scanner's
    /// real geometry (until then it holds a placeholder); `false` on timeout. The frames
    /// read meanwhile are kept for the next `poll`.
    pub fn wait_for_laser(&mut self, timeout_s: f64) -> bool {
        let until_s = self.clock.now_s() + timeout_s.max(0.0);
        while !self.laser_known && self.clock.now_s() < until_s {
            let mut frames = std::mem::take(&mut self.backlog);
            self.drain(&mut frames);
            self.backlog = frames;
            std::thread::sleep(Duration::from_millis(10));
        }
        self.laser_known
    }

    /// Frames that were not rosbridge JSON, and messages on our topics that did not decode
    /// (or, with `laser_from_tf`, scans whose mount is not known yet).
    pub fn malformed_messages(&self) -> u64 {
        lock(&self.report).malformed
    }

    /// Frames dropped because `poll` was not called often enough and the queue was full.
    pub fn dropped_frames(&self) -> u64 {
        lock(&self.report).dropped_frames
    }

    /// Commands that held NaN (or, for a velocity, infinity): a velocity is turned into a
    /// stop, a pan ignored.
    pub fn rejected_commands(&self) -> u64 {
        self.rejected_commands
    }

    fn drain(&mut self, frames: &mut Vec<SensorFrame>) {
        let first_new = frames.len();
        while let Ok(message) = self.inbound.try_recv() {
            match message {
                Inbound::Odom {
                    mut odom,
                    arrival_s,
                } => {
                    odom.stamp_s = self.mapper.map(odom.stamp_s, arrival_s);
                    if self.history.push(odom.stamp_s, odom.pose) {
                        frames.push(SensorFrame::Odometry(odom));
                        // No head topic: a fixed camera, reported with each pose.
                        if self.config.pan_topic.is_none() {
                            let head = self.spec.camera.head_in_robot;
                            frames.push(camera(odom.stamp_s, 0.0, odom.pose.compose(&head)));
                        }
                    }
                }
                Inbound::Pan { pan_rad, arrival_s } => {
                    // Without odometry near it there is no pose to report it with.
                    if let Ok(pose) = self.history.at(arrival_s) {
                        let head = self.spec.camera.head_in_robot;
                        frames.push(camera(arrival_s, pan_rad, pose.compose(&head)));
                    }
                }
                Inbound::Scan {
                    mut scan,
                    laser_in_robot,
                    arrival_s,
                } => {
                    self.judge(&scan, laser_in_robot);
                    scan.stamp_s = self.mapper.map(scan.stamp_s, arrival_s);
                    if self.pending.len() == PENDING_SCANS {
                        self.pending.pop_front();
                    }
                    self.pending.push_back((scan, laser_in_robot, arrival_s));
                }
            }
        }
        self.release_scans(frames);
        // Oldest first across topics (a scan may have waited for later odometry).
        frames[first_new..].sort_by(|a, b| a.stamp_s().total_cmp(&b.stamp_s()));
    }

    /// Feeds a scan to the guard; a change is noted on the scan topic, and a tighter limit
    /// replaces the command in the mailbox (with its own send time, so that the watchdog
    /// still times it out; a stale one is left alone).
    fn judge(&mut self, scan: &RosScan, laser_in_robot: Pose2) {
        let Some(ahead) = self.guard.observe_beams(
            scan.angle_min_rad,
            scan.angle_increment_rad,
            laser_in_robot.theta,
            &scan.ranges_m,
        ) else {
            return;
        };
        lock(&self.report).scan_note(&ahead.describe());
        let Some((v, sent_s)) = self.requested else {
            return;
        };
        let limited = self.guard.limit(v);
        if limited != v && self.clock.now_s() - sent_s <= self.config.command_timeout_s {
            lock(&self.mailbox).base = Some((BaseCommand::Velocity(limited), sent_s));
        }
    }

    fn release_scans(&mut self, frames: &mut Vec<SensorFrame>) {
        let now_s = self.clock.now_s();
        while let Some((scan, _, arrival_s)) = self.pending.front() {
            let covered = self
                .history
                .latest_stamp_s()
                .is_some_and(|t| t >= scan.stamp_s);
            let waited_out = now_s - arrival_s > SCAN_HOLD_S;
            if !covered && !waited_out {
                break;
            }
            let pose_in_odom = match self.history.at(scan.stamp_s) {
                Ok(pose) => pose,
                // No odometry near it (none yet, or a dropout): a scan without a pose, or at
                // a stale one, is no use to the engine.
                Err(why) => {
                    tracing::debug!(stamp_s = scan.stamp_s, %why, "scan dropped");
                    self.pending.pop_front();
                    continue;
                }
            };
            let Some((scan, laser_in_robot, _)) = self.pending.pop_front() else {
                break;
            };
            if !self.laser_known {
                self.learn_laser(&scan, laser_in_robot);
            }
            frames.push(SensorFrame::Laser(LaserScan {
                stamp_s: scan.stamp_s,
                pose_in_odom,
                laser_in_robot,
                angle_min_rad: scan.angle_min_rad,
                angle_increment_rad: scan.angle_increment_rad,
                range_min_m: scan.range_min_m,
                range_max_m: scan.range_max_m,
                ranges_m: scan.ranges_m,
            }));
        }
    }

    fn learn_laser(&mut self, scan: &RosScan, laser_in_robot: Pose2) {
        let l = &mut self.spec.laser;
        l.laser_in_robot = laser_in_robot;
        l.fov_rad = scan.angle_increment_rad * (scan.ranges_m.len().saturating_sub(1)) as f64;
        l.angle_increment_rad = scan.angle_increment_rad;
        l.range_min_m = scan.range_min_m;
        l.range_max_m = scan.range_max_m;
        self.laser_known = true;
    }
}

fn camera(stamp_s: f64, pan_rad: f64, pose_in_odom: Pose2) -> SensorFrame {
    SensorFrame::Camera(CameraState {
        stamp_s,
        pan_rad,
        tilt_rad: 0.0,
        pose_in_odom,
    })
}

impl RobotDriver for RosbridgeRobot {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }

    fn now_s(&self) -> f64 {
        self.clock.now_s()
    }

    fn send(&mut self, command: &ActuatorCommand) -> Result<(), DriverError> {
        let limits = (self.config.max_linear_m_s, self.config.max_angular_rad_s);
        let sent_s = self.clock.now_s();
        let mut mail = lock(&self.mailbox);
        match *command {
            // A fault upstream is a `Stop`: a zero Twist at once, and no repeats.
            ActuatorCommand::Velocity(v) if !v.is_finite() => {
                self.rejected_commands += 1;
                self.requested = None;
                mail.base = Some((BaseCommand::Stop, sent_s));
            }
            ActuatorCommand::Velocity(v) => {
                let v = v.clamped(limits.0, limits.1);
                self.requested = Some((v, sent_s));
                mail.base = Some((BaseCommand::Velocity(self.guard.limit(v)), sent_s));
            }
            ActuatorCommand::Stop => {
                self.requested = None;
                mail.base = Some((BaseCommand::Stop, sent_s));
            }
            // Without a head topic the camera stays at pan 0.
            ActuatorCommand::Pan { .. } if self.config.pan_command_topic.is_none() => {}
            ActuatorCommand::Pan { pan_rad } if pan_rad.is_nan() => self.rejected_commands += 1,
            ActuatorCommand::Pan { pan_rad } => {
                let cam = &self.config.camera;
                mail.pan_rad = Some(pan_rad.clamp(cam.pan_min_rad, cam.pan_max_rad));
            }
        }
        Ok(())
    }

    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        frames.append(&mut self.backlog);
        self.drain(frames);
        Ok(())
    }

    fn health(&self) -> DriverHealth {
        lock(&self.report).health()
    }

    /// The stop goes into the mailbox the client thread sends from, replacing any velocity.
    fn stop_handle(&self) -> Option<crate::StopHandle> {
        let (mailbox, clock) = (self.mailbox.clone(), self.clock);
        Some(crate::StopHandle::new(move || {
            lock(&mailbox).base = Some((BaseCommand::Stop, clock.now_s()));
            true
        }))
    }
}

#[cfg(test)]
#[path = "robot_tests.rs"]
mod tests;
