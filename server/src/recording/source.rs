//! A mission log as a robot: [`LogSource`] hands out the recorded frames up to its clock,
//! which the server advances at the mission's speed like the simulator's (`serve
//! --replay`), so that the engine, the page and every publication see the recorded mission
//! again. The engine's commands are counted and dropped: the log already says what the
//! robot did. A reader thread streams the file through a bounded queue, so a long log is
//! never in memory at once and the mission thread never waits on the disk.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, SyncSender, TryRecvError};

use drivers::{ActuatorCommand, DriverError, RobotDriver, RobotSpec, SensorFrame};
use engine::EngineConfig;

use super::channels;
use super::reader::{self, ChannelInfo, Limits, Visitor};
use super::RecordingError;
use crate::runner::frame_tally::FrameTally;

/// Frames read ahead of the mission.
const READ_AHEAD_FRAMES: usize = 4096;
/// Mission time one step advances, as the simulator's default step.
pub const STEP_S: f64 = 0.02;

/// The engine a log was recorded with, read from its attachments.
#[derive(Debug, Clone)]
pub struct LogSetup {
    pub config: EngineConfig,
    pub robot: RobotSpec,
    pub mission: BTreeMap<String, String>,
    /// The zones the mission started with (the `zones.json` attachment; none without it).
    pub zones: Vec<engine::map::zones::Zone>,
}

/// The `zones.json` attachment as the engine's zones.
pub fn zones_of(data: &[u8]) -> Result<Vec<engine::map::zones::Zone>, String> {
    let body: crate::serve::zones::ZonesBody =
        serde_json::from_slice(data).map_err(|e| format!("zones.json: {e}"))?;
    crate::serve::zones::to_zones(&body.zones).map_err(|e| format!("zones.json: {e}"))
}

#[derive(Debug, Default)]
struct SetupVisitor {
    config: Option<Vec<u8>>,
    robot: Option<Vec<u8>>,
    zones: Option<Vec<u8>>,
    mission: Option<BTreeMap<String, String>>,
}

impl Visitor for SetupVisitor {
    fn message(&mut self, _: &ChannelInfo, _: u64, _: &[u8]) -> ControlFlow<()> {
        // The attachments come before the first message.
        ControlFlow::Break(())
    }
    fn attachment(&mut self, name: &str, data: &[u8]) {
        match name {
            channels::ATTACH_ENGINE_CONFIG => self.config = Some(data.to_vec()),
            channels::ATTACH_ROBOT_SPEC => self.robot = Some(data.to_vec()),
            channels::ATTACH_ZONES => self.zones = Some(data.to_vec()),
            _ => {}
        }
    }
    fn metadata(&mut self, name: &str, m: &BTreeMap<String, String>) {
        if name == channels::META_MISSION {
            self.mission = Some(m.clone());
        }
    }
}

/// Reads a log's engine configuration and robot (the start of the file only).
pub fn read_setup(path: &Path) -> Result<LogSetup, RecordingError> {
    let label = path.display().to_string();
    let foreign = |why: String| RecordingError::Foreign(label.clone(), why);
    let mut v = SetupVisitor::default();
    reader::read(path, &Limits::default(), &mut v)?;
    let mission = v
        .mission
        .filter(|m| m.get("format").map(String::as_str) == Some(channels::LIBRARY))
        .ok_or_else(|| foreign("no `mission` metadata of format mission-control".into()))?;
    let config = serde_json::from_slice(
        &v.config
            .ok_or_else(|| foreign("no engine_config.json attachment".into()))?,
    )
    .map_err(|e| foreign(format!("engine_config.json: {e}")))?;
    let robot = serde_json::from_slice(
        &v.robot
            .ok_or_else(|| foreign("no robot_spec.json attachment".into()))?,
    )
    .map_err(|e| foreign(format!("robot_spec.json: {e}")))?;
    let zones = match v.zones.as_deref() {
        Some(data) => zones_of(data).map_err(foreign)?,
        None => Vec::new(),
    };
    Ok(LogSetup {
        config,
        robot,
        mission,
        zones,
    })
}

/// Sends each decodable frame to the mission, blocking while the queue is full (this is
/// the reader's own thread).
struct Feeder {
    tx: SyncSender<SensorFrame>,
}

impl Visitor for Feeder {
    fn message(&mut self, channel: &ChannelInfo, _: u64, data: &[u8]) -> ControlFlow<()> {
        let Some(kind) = channels::frame_kind(&channel.topic) else {
            return ControlFlow::Continue(());
        };
        let Ok((_, frame)) = kind.decode(data) else {
            return ControlFlow::Continue(());
        };
        match self.tx.send(frame) {
            Ok(()) => ControlFlow::Continue(()),
            // The mission is gone.
            Err(_) => ControlFlow::Break(()),
        }
    }
}

#[derive(Debug)]
pub struct LogSource {
    robot: RobotSpec,
    path: PathBuf,
    rx: Receiver<SensorFrame>,
    /// The next frame, once its time has not come yet.
    next: Option<SensorFrame>,
    now_s: f64,
    done: bool,
    commands: u64,
    tally: FrameTally,
}

impl LogSource {
    /// Starts reading `path` on its own thread.
    pub fn open(path: &Path, robot: RobotSpec) -> Result<Self, RecordingError> {
        let (tx, rx) = mpsc::sync_channel(READ_AHEAD_FRAMES);
        let file = path.to_path_buf();
        std::thread::Builder::new()
            .name("mcap-replay".into())
            .spawn(move || {
                if let Err(e) = reader::read(&file, &Limits::default(), &mut Feeder { tx }) {
                    tracing::warn!("replaying {}: {e}", file.display());
                }
            })
            .map_err(|e| RecordingError::Io(path.display().to_string(), e))?;
        Ok(Self {
            robot,
            path: path.to_path_buf(),
            rx,
            next: None,
            now_s: 0.0,
            done: false,
            commands: 0,
            tally: FrameTally::default(),
        })
    }

    /// One step of mission time.
    pub fn step(&mut self) {
        self.now_s += STEP_S;
    }

    pub fn time_s(&self) -> f64 {
        self.now_s
    }

    /// Every recorded frame has been handed out.
    pub fn finished(&self) -> bool {
        self.done && self.next.is_none()
    }

    /// Commands the engine sent (and the log ignored).
    pub fn commands(&self) -> u64 {
        self.commands
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The head's pan in the last camera frame handed out.
    pub fn pan_rad(&self) -> f64 {
        self.tally.pan_rad
    }

    /// Odometry's path length over the frames handed out.
    pub fn distance_m(&self) -> f64 {
        self.tally.distance_m
    }
}

impl RobotDriver for LogSource {
    fn spec(&self) -> &RobotSpec {
        &self.robot
    }

    fn now_s(&self) -> f64 {
        self.now_s
    }

    fn send(&mut self, _command: &ActuatorCommand) -> Result<(), DriverError> {
        self.commands += 1;
        Ok(())
    }

    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        loop {
            let frame = match self.next.take() {
                Some(f) => f,
                None => match self.rx.try_recv() {
                    Ok(f) => f,
                    // The reader is behind: the rest comes on a later poll.
                    Err(TryRecvError::Empty) => return Ok(()),
                    Err(TryRecvError::Disconnected) => {
                        self.done = true;
                        return Ok(());
                    }
                },
            };
            if frame.stamp_s() > self.now_s {
                self.next = Some(frame);
                return Ok(());
            }
            self.tally.observe(&frame);
            frames.push(frame);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::recording::{MissionHeader, Recorder};
    use drivers::{Odometry, Pose2};

    #[test]
    fn frames_come_out_at_their_time_and_then_the_log_is_finished() {
        let dir = std::env::temp_dir().join(format!("mcap-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("odometry.mcap");
        let mut r = Recorder::create(&path, &MissionHeader::default()).unwrap();
        for i in 0..50 {
            r.frame(&SensorFrame::Odometry(Odometry {
                stamp_s: f64::from(i) * 0.05,
                pose: Pose2::new(f64::from(i) * 0.01, 0.0, 0.0),
                linear_m_s: 0.2,
                angular_rad_s: 0.0,
            }));
        }
        r.finish(BTreeMap::new(), Vec::new()).unwrap();
        let robot = drivers::SimConfig::default().robot;
        let mut source = LogSource::open(&path, robot).unwrap();
        let mut frames = Vec::new();
        let mut seen = Vec::new();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(10);
        while !source.finished() {
            assert!(
                std::time::Instant::now() < deadline,
                "{} frames",
                seen.len()
            );
            source.step();
            frames.clear();
            source.poll(&mut frames).unwrap();
            for f in &frames {
                // Never a frame from the source's future.
                assert!(f.stamp_s() <= source.time_s() + 1e-12);
                seen.push(f.stamp_s());
            }
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        assert_eq!(seen.len(), 50);
        assert!(seen.windows(2).all(|w| w[0] < w[1]));
        assert!((source.distance_m() - 0.49).abs() < 1e-9);
        assert!(source.send(&ActuatorCommand::Stop).is_ok());
        assert_eq!(source.commands(), 1);
        std::fs::remove_dir_all(&dir).ok();
    }
}
