//! The camera wrapper against a scripted driver and a scripted frame source (clock, pan
//! history and images all under the test's control), and the MJPEG camera peer read through
//! OpenCV. The end-to-end tests over the hardware peers are in `tests/hardware.rs`.

use std::sync::mpsc::{Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use opencv::core::{Mat, Scalar, CV_8UC3};
use opencv::prelude::*;

use super::stamp::image_stamp_s;
use super::*;
use crate::driver::DriverError;
use crate::health::{DriverHealth, LinkState};
use crate::spec::RobotSpec;
use crate::stamped_history::StampedHistory;
use crate::types::{ActuatorCommand, CameraState, Odometry, Pose2, SensorFrame};
use crate::vision::{CameraSource, Recogniser, VisionError};

const W: u32 = 320;
const H: u32 = 240;
/// How long a test waits for what must happen, however loaded the machine: only a hang (or
/// the behaviour under test broken) runs out of it.
const PATIENCE: Duration = Duration::from_secs(60);

/// A driver whose clock and frames the test sets.
#[derive(Debug, Default)]
struct Scripted {
    spec: RobotSpec,
    now_s: Arc<Mutex<f64>>,
    queue: Arc<Mutex<Vec<SensorFrame>>>,
}

impl RobotDriver for Scripted {
    fn spec(&self) -> &RobotSpec {
        &self.spec
    }
    fn now_s(&self) -> f64 {
        *self.now_s.lock().unwrap()
    }
    fn send(&mut self, _: &ActuatorCommand) -> Result<(), DriverError> {
        Ok(())
    }
    fn poll(&mut self, frames: &mut Vec<SensorFrame>) -> Result<(), DriverError> {
        frames.append(&mut self.queue.lock().unwrap());
        Ok(())
    }
    fn health(&self) -> DriverHealth {
        DriverHealth::default()
    }
}

/// Frames sent by the test; `grab` blocks until one comes, errors once the test hangs up.
struct Fed(Receiver<Mat>);

impl FrameSource for Fed {
    fn name(&self) -> &str {
        "fed"
    }
    fn grab(&mut self) -> Result<Option<Mat>, VisionError> {
        self.0.recv().map(Some).map_err(|_| VisionError::Camera {
            source_name: "fed".into(),
            reason: "hung up".into(),
        })
    }
}

fn recogniser() -> Recogniser {
    super::recogniser(
        &CameraConfig::new("fed", W, H),
        &RobotSpec::default().camera,
    )
    .unwrap()
}

fn blank(w: u32, h: u32) -> Mat {
    Mat::new_rows_cols_with_default(h as i32, w as i32, CV_8UC3, Scalar::all(128.0)).unwrap()
}

struct Bench {
    camera: WithCamera<Scripted>,
    now_s: Arc<Mutex<f64>>,
    queue: Arc<Mutex<Vec<SensorFrame>>>,
    feed: Sender<Mat>,
}

fn bench(config: CameraConfig) -> Bench {
    let driver = Scripted::default();
    let (now_s, queue) = (driver.now_s.clone(), driver.queue.clone());
    let (feed, rx) = std::sync::mpsc::channel();
    let mut rx = Some(rx);
    let open: OpenSource = Box::new(move || match rx.take() {
        Some(r) => Ok(Box::new(Fed(r)) as Box<dyn FrameSource>),
        None => Err(VisionError::BadFrame("fed only once".into())),
    });
    let camera = WithCamera::new(driver, &config, recogniser(), open).unwrap();
    Bench {
        camera,
        now_s,
        queue,
        feed,
    }
}

fn head(stamp_s: f64, pan_rad: f64, x: f64, theta: f64) -> SensorFrame {
    SensorFrame::Camera(CameraState {
        stamp_s,
        pan_rad,
        tilt_rad: 0.0,
        pose_in_odom: Pose2::new(x, 0.0, theta),
    })
}

impl Bench {
    fn at(&self, now_s: f64, frames: Vec<SensorFrame>) {
        *self.now_s.lock().unwrap() = now_s;
        self.queue.lock().unwrap().extend(frames);
    }

    /// Feeds one image and waits until the grab thread has handed it over.
    fn feed(&self, w: u32, h: u32) {
        let before = self.camera.stats().grabbed;
        self.feed.send(blank(w, h)).unwrap();
        let start = Instant::now();
        while self.camera.stats().grabbed == before {
            assert!(
                start.elapsed() < PATIENCE,
                "the grab thread did not take the image in {PATIENCE:?}: {:?}",
                self.camera.stats()
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Polls until `done` or [`PATIENCE`]; every frame polled (the caller asserts on them).
    fn poll_until(
        &mut self,
        mut done: impl FnMut(&WithCamera<Scripted>, &[SensorFrame]) -> bool,
    ) -> Vec<SensorFrame> {
        let mut frames = Vec::new();
        let start = Instant::now();
        while start.elapsed() < PATIENCE {
            self.camera.poll(&mut frames).unwrap();
            if done(&self.camera, &frames) {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        frames
    }
}

fn detections(frames: &[SensorFrame]) -> Vec<&crate::Detections> {
    frames
        .iter()
        .filter_map(|f| match f {
            SensorFrame::Detections(d) => Some(d),
            _ => None,
        })
        .collect()
}

fn sample(pan_rad: f64, x: f64, theta: f64) -> HeadSample {
    HeadSample {
        pan_rad,
        pose_in_odom: Pose2::new(x, 2.0 * x, theta),
    }
}

/// The gap policy is `StampedHistory`'s (tested there); this is the head sample's part.
#[test]
fn pan_and_pose_are_interpolated_at_the_stamp_on_the_shortest_arc() {
    let mut h = StampedHistory::with_capacity(8);
    h.push(1.0, sample(0.2, 0.0, 3.0));
    h.push(1.2, sample(0.6, 1.0, -3.0));
    h.push(1.4, sample(3.1, 2.0, -3.0));
    h.push(1.6, sample(-3.1, 3.0, -3.0));
    let HeadSample {
        pan_rad,
        pose_in_odom,
    } = h.at(1.05).unwrap();
    assert!((pan_rad - 0.3).abs() < 1e-9, "{pan_rad}");
    assert!((pose_in_odom.x - 0.25).abs() < 1e-9 && (pose_in_odom.y - 0.5).abs() < 1e-9);
    // Heading 3.0 to -3.0 is 0.28 rad through pi, not 6 rad back through 0.
    let pi = std::f64::consts::PI;
    assert!((pose_in_odom.theta - (3.0 + 0.25 * (2.0 * pi - 6.0))).abs() < 1e-9);
    // Pan 3.1 to -3.1 crosses pi: half way is pi itself, never near 0.
    let pan_rad = h.at(1.5).unwrap().pan_rad;
    assert!((pan_rad.abs() - pi).abs() < 1e-9, "{pan_rad}");
    let pan_rad = h.at(1.45).unwrap().pan_rad;
    assert!(
        (pan_rad - (3.1 + 0.25 * (2.0 * pi - 6.2))).abs() < 1e-9,
        "{pan_rad}"
    );
    // On a sample exactly, its values.
    assert_eq!(h.at(1.2), Ok(sample(0.6, 1.0, -3.0)));
    // A sample with a NaN pan or pose is not kept.
    assert!(!h.push(5.0, sample(f64::NAN, 0.0, 0.0)));
    assert!(!h.push(5.0, sample(0.0, f64::INFINITY, 0.0)));
    assert_eq!(h.latest_stamp_s(), Some(1.6));
}

#[test]
fn an_image_is_stamped_at_arrival_less_its_age_and_the_latency() {
    let s = image_stamp_s(100.0, Duration::from_millis(250), 0.05);
    assert!((s - 99.7).abs() < 1e-12, "{s}");
    assert_eq!(image_stamp_s(3.0, Duration::ZERO, 0.0), 3.0);
}

#[test]
fn an_image_gets_the_head_angle_at_its_stamp_and_waits_for_it() {
    let mut config = CameraConfig::new("fed", W, H);
    // The image is stamped 0.45 s before the clock reads, less the time between its
    // arrival and the poll (a few ms, more on a loaded machine): about 9.55.
    config.latency_s = 0.45;
    let mut b = bench(config);
    b.at(
        10.0,
        vec![head(9.0, 3.0, 0.0, 0.0), head(9.4, 3.0, 0.4, 0.0)],
    );
    b.feed(W, H);
    // Stamp ~9.55 is after the last head sample: held, nothing out yet.
    let mut frames = Vec::new();
    b.camera.poll(&mut frames).unwrap();
    assert!(detections(&frames).is_empty());
    assert_eq!(b.camera.stats().recognised, 0);
    // The head reports again (now across pi): the image is placed between 9.4 and 9.6.
    b.at(10.0, vec![head(9.6, -3.0, 0.6, 0.0)]);
    let frames = b.poll_until(|_, f| !detections(f).is_empty());
    let d = detections(&frames);
    assert_eq!(d.len(), 1, "{:?}", b.camera.stats());
    let d = d[0];
    assert!(d.stamp_s > 9.4 && d.stamp_s <= 9.55, "{}", d.stamp_s);
    assert!(
        d.pan_rad.abs() > 2.99,
        "the short way round through pi: {}",
        d.pan_rad
    );
    assert!(
        (d.pose_in_odom.x - d.stamp_s + 9.0).abs() < 1e-6,
        "{:?}",
        d.pose_in_odom
    );
    // The driver's own frames came through too. The detections may come in the same poll
    // (then first, being older) or a later one (then after): the recogniser is a thread.
    assert_eq!(frames.len(), 2);
    assert!(frames
        .iter()
        .any(|f| matches!(f, SensorFrame::Camera(c) if c.stamp_s == 9.6)));
    let s = b.camera.stats();
    assert_eq!((s.grabbed, s.recognised), (1, 1), "{s:?}");
}

#[test]
fn old_wrong_size_and_too_frequent_images_are_dropped_and_counted() {
    let mut config = CameraConfig::new("fed", W, H);
    config.latency_s = 1.5;
    config.recognise_period_s = 0.5;
    let mut b = bench(config);
    // History from 9.1: an image stamped ~8.5 is older than all of it, by more than the gap.
    b.at(
        10.0,
        vec![head(9.1, 0.0, 0.0, 0.0), head(10.0, 0.0, 0.0, 0.0)],
    );
    b.feed(W, H);
    let frames = b.poll_until(|c, _| c.stats().dropped_too_old == 1);
    assert!(detections(&frames).is_empty());
    // Another right away is within the recognition period of the first.
    b.feed(W, H);
    b.poll_until(|c, _| c.stats().dropped_rate == 1);
    b.feed(W + 2, H);
    b.poll_until(|c, _| c.stats().dropped_wrong_size == 1);
    // Two images before a poll: the older is replaced by the newer.
    b.feed(W, H);
    b.feed(W, H);
    b.poll_until(|c, _| c.stats().dropped_superseded == 1);
    let s = b.camera.stats();
    assert_eq!(s.grabbed, 5, "{s:?}");
    assert_eq!(s.recognised, 0, "{s:?}");
    // The head silent since 10.0: a frame at ~10.8, with the clock at 12.3, has waited
    // longer than MAX_HOLD_S for it, and the last angle is more than the gap older.
    b.at(12.3, vec![]);
    b.feed(W, H);
    b.poll_until(|c, _| c.stats().dropped_unbracketed == 1);
    assert_eq!(b.camera.stats().recognised, 0);
}

#[test]
fn without_a_head_images_get_pan_zero_and_the_odometry_pose() {
    let mut config = CameraConfig::new("fed", W, H);
    config.latency_s = 0.5;
    let mut b = bench(config);
    let odom = |stamp_s: f64, x: f64| {
        SensorFrame::Odometry(Odometry {
            stamp_s,
            pose: Pose2::new(x, 1.0, 0.5),
            linear_m_s: 0.0,
            angular_rad_s: 0.0,
        })
    };
    b.at(10.0, vec![odom(9.0, 0.0), odom(9.5, 0.5), odom(10.0, 1.0)]);
    b.feed(W, H);
    let frames = b.poll_until(|_, f| !detections(f).is_empty());
    let d = detections(&frames);
    assert_eq!(d.len(), 1, "{:?}", b.camera.stats());
    let d = d[0];
    assert_eq!(d.pan_rad, 0.0);
    assert!(
        (d.pose_in_odom.x - 0.5).abs() < 0.05 && d.pose_in_odom.theta == 0.5,
        "{:?}",
        d.pose_in_odom
    );
}

#[test]
fn dropping_does_not_hang_on_a_source_blocked_in_grab() {
    let b = bench(CameraConfig::new("fed", W, H));
    let Bench { camera, feed, .. } = b;
    // The grab stays blocked until `feed` is dropped, after this: a drop that joined it would
    // never return. Dropped on a thread of its own, so that a hang fails the test.
    let start = Instant::now();
    let (done_tx, done_rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        drop(camera);
        let _ = done_tx.send(());
    });
    assert!(
        done_rx.recv_timeout(PATIENCE).is_ok(),
        "dropping the camera hung on the blocked grab ({PATIENCE:?})"
    );
    eprintln!("dropped in {:?}", start.elapsed());
    // Now the blocked grab returns (an error) and its thread ends.
    drop(feed);
}

#[test]
fn config_defaults_and_bad_fields_are_named() {
    let c: CameraConfig = serde_yaml_ng::from_str(
        "source: http://10.0.0.5/video.mjpg\nimage_width_px: 640\nimage_height_px: 480\n",
    )
    .unwrap();
    assert_eq!(c, CameraConfig::new("http://10.0.0.5/video.mjpg", 640, 480));
    assert_eq!(
        (c.latency_s, c.recognise_period_s, c.silent_timeout_s),
        (0.05, 0.5, 2.0)
    );
    assert_eq!((c.backoff.initial_s, c.backoff.max_s), (0.1, 5.0));
    assert_eq!(c.hfov_rad, None);
    c.validate().unwrap();
    let e = serde_yaml_ng::from_str::<CameraConfig>(
        "source: x\nimage_width_px: 1\nimage_height_px: 1\nfps: 3\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("fps"), "{e}");
    let bad = |f: &dyn Fn(&mut CameraConfig)| {
        let mut c = CameraConfig::new("0", 640, 480);
        f(&mut c);
        c.validate().unwrap_err().to_string()
    };
    let e = bad(&|c| c.latency_s = -0.1);
    assert!(
        e.contains("camera config: latency_s") && e.contains("-0.1"),
        "{e}"
    );
    let e = bad(&|c| c.image_width_px = 0);
    assert!(
        e.contains("camera config: image_width_px") && e.contains('0'),
        "{e}"
    );
    let e = bad(&|c| c.hfov_rad = Some(4.0));
    assert!(
        e.contains("camera config: hfov_rad") && e.contains('4'),
        "{e}"
    );
    let e = bad(&|c| c.recognise_period_s = f64::NAN);
    assert!(
        e.contains("camera config: recognise_period_s") && e.contains("NaN"),
        "{e}"
    );
    let e = bad(&|c| c.backoff.max_s = 0.01);
    assert!(e.contains("camera config: backoff.max_s"), "{e}");
    let e = bad(&|c| c.source = " ".into());
    assert!(e.contains("camera config: source"), "{e}");
    // attach says the same, before building anything.
    let mut c = CameraConfig::new("0", 640, 480);
    c.silent_timeout_s = 0.0;
    let e = attach(Box::new(Scripted::default()), &c)
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("camera config: silent_timeout_s"), "{e}");
}

#[test]
fn a_camera_that_cannot_be_opened_is_connecting_with_its_name() {
    let mut c = CameraConfig::new("/no/such/camera.avi", W, H);
    c.backoff.initial_s = 0.01;
    let robot = attach(Box::new(Scripted::default()), &c).unwrap();
    let start = Instant::now();
    let camera = loop {
        let h = robot.health();
        let cam = h
            .devices
            .iter()
            .find(|d| d.device == DEVICE)
            .unwrap()
            .clone();
        if cam.reconnect_attempts >= 2 || start.elapsed() > PATIENCE {
            break cam;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(camera.state, LinkState::Connecting);
    let e = camera.last_error.unwrap();
    assert!(e.contains("/no/such/camera.avi"), "{e}");
    assert!(camera.reconnect_attempts >= 2);
}

#[test]
fn the_camera_peer_is_an_mjpeg_stream_opencv_reads() {
    use crate::hardware::peers::CameraPeer;
    let peer = CameraPeer::spawn_with(Box::new(|| Some(blank(W, H))), 20.0).unwrap();
    let mut source =
        CameraSource::open_with_timeout(&peer.url(), Some(Duration::from_secs(5))).unwrap();
    for _ in 0..3 {
        let image = source.grab().unwrap().unwrap();
        assert_eq!((image.cols(), image.rows()), (W as i32, H as i32));
    }
    // The peer counts a frame once its write returned, which can be after the reader has
    // it (a race seen in a fresh-clone run): wait for the count rather than read it once.
    let start = std::time::Instant::now();
    while peer.frames_served() < 3 && start.elapsed() < PATIENCE {
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(peer.frames_served() >= 3, "{}", peer.frames_served());
    // OpenCV may try GStreamer before FFmpeg, and each may connect: at least one did.
    let first = peer.faults().connections();
    assert!(first >= 1, "{first}");
    // Silent: the open stream's read times out rather than blocking for ever.
    let mut source =
        CameraSource::open_with_timeout(&peer.url(), Some(Duration::from_millis(500))).unwrap();
    source.grab().unwrap().unwrap();
    assert!(peer.faults().connections() > first);
    peer.set_silent(true);
    // OpenCV's own read timeout is 30 s: an error well before it is the 0.5 s one we set.
    // The bound is generous (20 x the timeout) so that only that difference can fail it.
    let started = Instant::now();
    while started.elapsed() < Duration::from_secs(25) {
        match source.grab() {
            Ok(Some(_)) => continue,
            Ok(None) => panic!("a stream has no end"),
            Err(e) => {
                assert!(e.to_string().contains(&peer.url()), "{e}");
                break;
            }
        }
    }
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "the silent stream was reported after {:?}, not near its 0.5 s timeout",
        started.elapsed()
    );
}

#[test]
fn a_ros_robot_with_the_camera_sees_the_object_ahead() {
    use crate::hardware::peers::CameraPeer;
    use crate::rosbridge::{PeerConfig, SimPeer};
    use crate::{DetectorModel, RosbridgeConfig, RosbridgeRobot, SimConfig, Simulator, World};
    // A chair 2 m straight ahead; no pan head, so the camera is fixed at pan 0.
    let world = World::from_json_str(
        r#"{"name": "room", "walls": [[[0, 0], [6, 0], [6, 6], [0, 6], [0, 0]]],
            "objects": [{"label": "chair", "x": 4, "y": 3, "radius": 0.2}],
            "start": {"x": 2, "y": 3, "theta": 0}}"#,
        std::path::Path::new("."),
        "room.json",
        None,
    )
    .unwrap();
    let sim_config = SimConfig {
        camera: Some(Default::default()),
        detector: DetectorModel {
            enabled: false,
            ..Default::default()
        },
        ..SimConfig::default()
    };
    let ros = Arc::new(
        SimPeer::start(
            Simulator::new(world, sim_config).unwrap(),
            PeerConfig::default(),
        )
        .unwrap(),
    );
    let sim = ros.clone();
    let render = Box::new(move || sim.with_sim(|s| s.camera_frame()).and_then(Result::ok));
    let camera_peer = CameraPeer::spawn_with(render, 10.0).unwrap();
    let robot = RosbridgeRobot::connect(RosbridgeConfig {
        url: ros.url(),
        ..RosbridgeConfig::default()
    })
    .unwrap();
    let mut config = CameraConfig::new(camera_peer.url(), 640, 480);
    config.recognise_period_s = 0.3;
    let mut robot = attach(Box::new(robot), &config).unwrap();
    let mut frames = Vec::new();
    let start = Instant::now();
    let chair = |f: &[SensorFrame]| {
        detections(f)
            .into_iter()
            .filter(|d| d.detections.iter().any(|x| x.label == "chair"))
            .count()
    };
    while chair(&frames) < 2 && start.elapsed() < PATIENCE {
        robot.poll(&mut frames).unwrap();
        std::thread::sleep(Duration::from_millis(10));
    }
    assert!(chair(&frames) >= 2, "{:?}", robot.health());
    for d in detections(&frames) {
        assert_eq!(d.pan_rad, 0.0);
        assert!(
            (d.pose_in_odom.x - 2.0).abs() < 0.01,
            "{:?}",
            d.pose_in_odom
        );
        for x in &d.detections {
            assert_eq!(x.label, "chair");
            assert!(
                x.bearing_rad.abs() < 0.03 && (x.range_m - 2.0).abs() < 0.3,
                "{x:?}"
            );
        }
    }
    assert!(robot.health().is_ok(), "{:?}", robot.health());
}
