//! Real robots, end to end: the simulator served over the robots' own protocols (a P2OS base,
//! a SICK laser, a VISCA head and an MJPEG IP camera; a rosbridge server), driven by the
//! server through the real drivers, in real time, on a small room. Faults (a silent laser, a dropped rosbridge link)
//! stop the robot and hold the mission, which goes on when the data come back; the emergency
//! stop holds it until released. The map stays true to the room throughout.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::http::StatusCode;
use drivers::hardware::p2os::BaseModel;
use drivers::hardware::peers::{CameraPeer, P2osPeer, SickPeer, SimRobot, ViscaPeer};
use drivers::hardware::sick::Dialect;
use drivers::hardware::visca::HeadModel;
use drivers::rosbridge::{PeerConfig, SimPeer};
use drivers::{Pose2, RobotFile, SimConfig, Simulator, World};
use serde_json::Value;
use server::serve::{RealRobot, Server};

use crate::server::{assert_error, call, config, hello_config, robot_shape};
use crate::support::temp_dir;

/// A 4 m x 3 m room with a chair: a mission takes about a minute of real time.
const ROOM: &str = r#"{"name": "room",
    "walls": [[[0, 0], [4, 0], [4, 3], [0, 3], [0, 0]]],
    "objects": [{"label": "chair", "x": 3.2, "y": 2.2, "radius": 0.2}],
    "start": {"x": 1.0, "y": 1.5, "theta": 0}}"#;

/// Longest a whole mission may take, faults included, however loaded the machine (a minute
/// unloaded; a starved machine trips the drivers' silence timeouts and the mission is held
/// again and again, which only makes it slower). What fails a mission early is
/// [`MissionWatch`]: mission time standing still for [`PATIENCE`].
const MISSION_PATIENCE: Duration = Duration::from_secs(1800);
/// Longest any one step (links up, a fault seen, a recovery) may take: only a hang runs out.
const PATIENCE: Duration = crate::support::PATIENCE;

/// The room's simulator; with `camera`, it renders the synthetic camera's images too.
fn simulator(camera: bool) -> Simulator {
    let world = World::from_json_str(ROOM, Path::new("."), "room.json", None).unwrap();
    let config = SimConfig {
        camera: camera.then(Default::default),
        ..SimConfig::default()
    };
    Simulator::new(world, config).unwrap()
}

/// A minimal HTTP/1.1 client for the spawned server: status and JSON body.
fn http(addr: &str, method: &str, path: &str) -> (u16, Value, Vec<u8>) {
    let mut stream = TcpStream::connect(addr).unwrap();
    // Only a hang: a loaded machine has been seen to take over 10 s to answer.
    stream.set_read_timeout(Some(PATIENCE)).unwrap();
    let request = format!(
        "{method} {path} HTTP/1.1\r\nHost: {addr}\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
    );
    stream.write_all(request.as_bytes()).unwrap();
    let mut bytes = Vec::new();
    stream
        .read_to_end(&mut bytes)
        .unwrap_or_else(|e| panic!("{method} {path}: no answer in {PATIENCE:?}: {e}"));
    let split = bytes
        .windows(4)
        .position(|w| w == b"\r\n\r\n")
        .expect("an HTTP response");
    let head = String::from_utf8_lossy(&bytes[..split]).to_string();
    let code: u16 = head.split(' ').nth(1).unwrap().parse().unwrap();
    let body = bytes[split + 4..].to_vec();
    (
        code,
        serde_json::from_slice(&body).unwrap_or(Value::Null),
        body,
    )
}

/// Polls `get` every 100 ms until `done` holds; panics with the last value after `patience`.
fn wait_for(
    patience: Duration,
    what: &str,
    mut get: impl FnMut() -> Value,
    done: impl Fn(&Value) -> bool,
) -> Value {
    let start = Instant::now();
    loop {
        let v = get();
        if done(&v) {
            return v;
        }
        assert!(
            start.elapsed() < patience,
            "timed out waiting for {what}: {v}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Every occupied cell of the map_server export lies on the room's walls or the chair:
/// a map corrupted by a fault (a scan at the wrong pose, garbage ranges) would smear them.
/// `odom_in_world`: where the robot's odometry frame (the map's frame) lies in the room.
fn assert_map_true_to_room(pgm: &[u8], yaml: &str, odom_in_world: Pose2) {
    let field = |name: &str| -> String {
        yaml.lines()
            .find_map(|l| l.strip_prefix(&format!("{name}:")))
            .unwrap()
            .trim()
            .to_string()
    };
    let resolution_m: f64 = field("resolution").parse().unwrap();
    let origin: Vec<f64> = field("origin")
        .trim_matches(['[', ']'])
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    // P5, comment lines, width height, maxval, then the pixels (top row first).
    let mut header = Vec::new();
    let mut rest = pgm;
    while header.len() < 4 {
        let end = rest.iter().position(|&b| b == b'\n').unwrap();
        let line = String::from_utf8_lossy(&rest[..end]).to_string();
        if !line.starts_with('#') {
            header.extend(line.split_whitespace().map(str::to_string));
        }
        rest = &rest[end + 1..];
    }
    assert_eq!(header[0], "P5");
    let (w, h): (usize, usize) = (header[1].parse().unwrap(), header[2].parse().unwrap());
    assert_eq!(rest.len(), w * h);
    let (mut occupied, mut stray) = (0, Vec::new());
    for row in 0..h {
        for col in 0..w {
            if rest[row * w + col] != 0 {
                continue;
            }
            occupied += 1;
            let in_map = Pose2::new(
                origin[0] + (col as f64 + 0.5) * resolution_m,
                origin[1] + ((h - 1 - row) as f64 + 0.5) * resolution_m,
                0.0,
            );
            let Pose2 { x, y, .. } = odom_in_world.compose(&in_map);
            let to_wall = x
                .abs()
                .min((x - 4.0).abs())
                .min(y.abs())
                .min((y - 3.0).abs());
            let to_chair = ((x - 3.2).hypot(y - 2.2) - 0.2).abs();
            if to_wall.min(to_chair) > 0.2 {
                stray.push((x, y));
            }
        }
    }
    assert!(occupied > 100, "only {occupied} occupied cells");
    assert!(
        stray.len() * 100 <= occupied,
        "{} of {occupied} occupied cells off the walls: {:?}",
        stray.len(),
        &stray[..stray.len().min(10)]
    );
}

/// The server with `--robot`, its address from the first line of stdout.
struct Served {
    child: Child,
    addr: String,
    /// The server's log (stderr), beside the robot file: its journal explains a failure.
    log: std::path::PathBuf,
}

impl Served {
    fn spawn(robot_file: &Path) -> Self {
        let log = robot_file.with_extension("log");
        let stderr = std::fs::File::create(&log).unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_mission-control"))
            .args(["serve", "--addr", "127.0.0.1:0", "--robot"])
            .arg(robot_file)
            // Its mission logs beside the robot file, in the test's directory (regression: the
            // default `recordings` put one into the source tree).
            .arg("--record")
            .arg(robot_file.with_extension("recordings"))
            .arg("--no-save")
            .env("RUST_LOG", "info")
            .stdout(Stdio::piped())
            .stderr(stderr)
            .spawn()
            .expect("start the server");
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        let addr = first
            .trim()
            .strip_prefix("listening on http://")
            .unwrap_or_else(|| panic!("{first:?}"))
            .to_string();
        Self { child, addr, log }
    }

    fn mission(&self) -> Value {
        http(&self.addr, "GET", "/api/mission").1
    }

    /// The mission's journal and the camera's frame counts, for a failure message.
    fn diagnosis(&self) -> String {
        let log = std::fs::read_to_string(&self.log).unwrap_or_default();
        let journal: Vec<&str> = log.lines().filter(|l| l.contains("kind=")).collect();
        let camera = self.mission()["robot"]["devices"]
            .as_array()
            .and_then(|d| d.iter().find(|d| d["device"] == "camera").cloned())
            .unwrap_or_default();
        format!("camera: {camera}\njournal:\n{}", journal.join("\n"))
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Watches a mission on its way to the end: fails it when its time has not moved for
/// [`PATIENCE`] (a hang, or a hold that never lifts), or after [`MISSION_PATIENCE`] in all.
struct MissionWatch {
    start: Instant,
    last_time_s: f64,
    last_move: Instant,
}

impl MissionWatch {
    fn new() -> Self {
        Self {
            start: Instant::now(),
            last_time_s: f64::NEG_INFINITY,
            last_move: Instant::now(),
        }
    }

    /// Panics if `v`, a status, says the mission is stuck; call it with every status read.
    fn check(&mut self, v: &Value) {
        let t = v["figures"]["sim_time_s"].as_f64().unwrap_or(0.0);
        if t > self.last_time_s {
            self.last_time_s = t;
            self.last_move = Instant::now();
        }
        assert!(
            self.last_move.elapsed() < PATIENCE,
            "mission time stood still at {t} s for {PATIENCE:?}: {v}"
        );
        assert!(
            self.start.elapsed() < MISSION_PATIENCE,
            "the mission did not end in {MISSION_PATIENCE:?}: {v}"
        );
    }
}

/// Polls the status until the mission is over, as long as it moves on ([`MissionWatch`]).
fn wait_for_end(served: &Served) -> Value {
    let mut watch = MissionWatch::new();
    loop {
        let v = served.mission();
        if is_over(&v) {
            return v;
        }
        watch.check(&v);
        std::thread::sleep(Duration::from_millis(100));
    }
}

fn state(v: &Value) -> &str {
    v["state"].as_str().unwrap_or("")
}

fn is_over(v: &Value) -> bool {
    matches!(state(v), "complete" | "stalled" | "failed" | "stopped")
}

// In real time, with every camera frame recognised by OpenCV as it comes: beside the other
// e2e tests on CI's 2 cores the recogniser got no time and the chair no detection (three
// fresh-clone runs failed so; alone it gets 5). `scripts/test.sh` runs it on its own after
// the suite: `cargo test --release --workspace --test e2e -- --ignored robot::a_pioneer`.
#[test]
#[ignore = "needs the CPU alone: scripts/test.sh runs it after the suite"]
fn a_pioneer_over_p2os_sick_visca_and_an_ip_camera_completes_a_mission_through_a_silent_laser() {
    let sim = Arc::new(SimRobot::new(simulator(true)));
    let base = P2osPeer::spawn(sim.clone(), BaseModel::P3dx).unwrap();
    let laser = SickPeer::spawn(sim.clone(), Dialect::ColaB).unwrap();
    let head = ViscaPeer::spawn(sim.clone(), HeadModel::EviD70, 1).unwrap();
    // An IP camera: the simulator's synthetic images as an MJPEG stream over HTTP. It is
    // recognised at 5 Hz, not the default 2 Hz: the room is seen in about 30 s, and at 2 Hz
    // a run once ended (on CI) before a frame with the chair sharp enough came through.
    let camera = CameraPeer::spawn(sim.clone(), 10.0).unwrap();
    let dir = temp_dir("robot-hardware");
    let file = dir.join("pioneer.yaml");
    std::fs::write(
        &file,
        format!(
            "name: pioneer\n\
             hardware:\n  \
               base: {{link: {{type: tcp, address: '{}'}}, model: p3dx}}\n  \
               laser:\n    \
                 link: {{type: tcp, address: '{}'}}\n    \
                 model: lms1xx\n    \
                 dialect: cola_b\n    \
                 laser_in_robot: {{x: 0.0, y: 0.0, theta: 0.0}}\n  \
               head: {{link: {{type: tcp, address: '{}'}}, model: evi_d70}}\n  \
               backoff: {{initial_s: 0.05, max_s: 0.5}}\n\
             camera: {{source: '{}', image_width_px: 640, image_height_px: 480, recognise_period_s: 0.2}}\n",
            base.address(),
            laser.address(),
            head.address(),
            camera.url()
        ),
    )
    .unwrap();
    let served = Served::spawn(&file);
    let idle = wait_for(
        PATIENCE,
        "the robot's links",
        || served.mission(),
        |v| v["robot"]["ok"] == true,
    );
    assert_eq!(state(&idle), "idle", "a real robot never starts on its own");
    assert_eq!(idle["robot"]["driver"], "hardware");
    assert_eq!(idle["robot"]["name"], "pioneer");
    let devices: Vec<&str> = idle["robot"]["devices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["device"].as_str().unwrap())
        .collect();
    assert_eq!(devices, ["base", "laser", "head", "camera"]);

    let (code, started, _) = http(&served.addr, "POST", "/api/mission/start");
    assert_eq!(code, 200, "{started}");
    assert_eq!(started["world"], "pioneer");
    wait_for(
        PATIENCE,
        "the robot to drive",
        || served.mission(),
        |v| v["figures"]["path_length_m"].as_f64().unwrap_or(0.0) > 0.3,
    );

    // The laser goes silent: the robot is stopped, the mission waits and its clock stops.
    laser.faults().set_silent(true);
    let faulted = wait_for(
        PATIENCE,
        "the fault",
        || served.mission(),
        |v| state(v) == "faulted",
    );
    assert!(
        faulted["fault"].as_str().unwrap().contains("laser"),
        "{faulted}"
    );
    std::thread::sleep(Duration::from_millis(1500));
    let held = served.mission();
    assert_eq!(state(&held), "faulted");
    let speed = sim.with(|s| s.velocity());
    assert!(
        speed.linear_m_s.abs() < 0.01 && speed.angular_rad_s.abs() < 0.01,
        "the base still moves while the laser is silent: {speed:?}"
    );
    let commands = base.velocity_commands();
    assert_eq!(
        commands.last().map(|c| c.1),
        Some(0),
        "the last velocity on the wire is zero: {:?}",
        &commands[commands.len().saturating_sub(4)..]
    );
    let t_held = held["figures"]["sim_time_s"].as_f64().unwrap();
    assert!(
        (t_held - faulted["figures"]["sim_time_s"].as_f64().unwrap()).abs() < 0.2,
        "mission time runs while held: {t_held} vs {}",
        faulted["figures"]["sim_time_s"]
    );

    // The laser is back: the mission goes on where it was.
    laser.faults().set_silent(false);
    let going = |v: &Value| matches!(state(v), "exploring" | "improving" | "complete");
    wait_for(PATIENCE, "the recovery", || served.mission(), going);
    // Then telegrams with bad checksums: each is dropped, none reaches the map, and past the
    // laser's 0.5 s silence timeout they hold the mission like silence. They go on (2.5 s
    // worth topped up at every poll) until the test has seen the hold, so that a loaded
    // machine cannot make the test miss it; then the laser is clean again.
    let corrupt = wait_for(
        PATIENCE,
        "the corrupt-data fault",
        || {
            laser.faults().corrupt_next(25);
            served.mission()
        },
        |v| state(v) == "faulted" || is_over(v),
    );
    laser.faults().corrupt_next(0);
    assert_eq!(state(&corrupt), "faulted", "{corrupt}");
    assert!(
        corrupt["fault"].as_str().unwrap().contains("laser"),
        "{corrupt}"
    );
    wait_for(PATIENCE, "the second recovery", || served.mission(), going);
    let end = wait_for_end(&served);
    assert_eq!(state(&end), "complete", "{end}");
    assert!(
        end["figures"]["camera_coverage_of_known"].as_f64().unwrap() >= 0.95,
        "{end}"
    );
    let camera = &end["robot"]["devices"][3];
    assert!(camera["frames"]["used"].as_u64().unwrap() > 0, "{camera}");
    let (_, _, pgm) = http(&served.addr, "GET", "/api/map.pgm");
    let (_, _, yaml) = http(&served.addr, "GET", "/api/map.yaml");
    // The camera's frames, tagged with the head's angle, found the chair where it is.
    let (_, map, _) = http(&served.addr, "GET", "/api/map");
    let chairs: Vec<&Value> = map["objects"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|o| o["label"] == "chair")
        .collect();
    assert_eq!(
        chairs.len(),
        1,
        "{}\n{}",
        map["objects"],
        served.diagnosis()
    );
    let mean = &chairs[0]["mean"];
    let in_room = Pose2::new(1.0, 1.5, 0.0).compose(&Pose2::new(
        mean[0].as_f64().unwrap(),
        mean[1].as_f64().unwrap(),
        0.0,
    ));
    assert!(
        in_room.distance_to(&Pose2::new(3.2, 2.2, 0.0)) < 0.25,
        "the chair is at {in_room:?}, not (3.2, 2.2)"
    );
    // P2OS counts its odometry from where the base was switched on: the start pose.
    assert_map_true_to_room(
        &pgm,
        &String::from_utf8_lossy(&yaml),
        Pose2::new(1.0, 1.5, 0.0),
    );
}

/// Under `serve --robot`, the page draws the robot of the file, not the simulator's.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_gets_the_robot_file_s_radius_and_camera() {
    let peer = SimPeer::start(simulator(false), PeerConfig::default()).unwrap();
    let file = RobotFile::parse(&format!(
        "name: wide\n\
         rosbridge:\n  \
           url: '{}'\n  \
           radius_m: 0.31\n  \
           camera: {{hfov_rad: 1.1, perception_max_m: 4.5}}\n",
        peer.url()
    ))
    .unwrap();
    let driver = file.connect().unwrap();
    let spec = driver.spec().clone();
    assert_eq!(
        (
            spec.radius_m,
            spec.camera.hfov_rad,
            spec.camera.perception_max_m
        ),
        (0.31, 1.1, 4.5),
        "the file's values, not the defaults"
    );
    let robot = RealRobot {
        name: file.name.clone(),
        driver_kind: file.kind().name(),
        driver,
    };
    let mut server = Server::start_with_robot(
        config(server::serve::speed::Speed::Factor(1.0)),
        None,
        Some(robot),
    )
    .unwrap();
    assert_eq!(hello_config(&server).await["robot"], robot_shape(&spec));
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_ros_robot_over_rosbridge_completes_a_mission_through_estop_and_a_dropped_link() {
    let peer = SimPeer::start(simulator(false), PeerConfig::default()).unwrap();
    let file = RobotFile::parse(&format!(
        "name: turtle\n\
         rosbridge:\n  \
           url: '{}'\n  \
           pan_topic: /head/pan\n  \
           pan_command_topic: /head/pan_cmd\n  \
           backoff: {{initial_s: 0.05, max_s: 0.5}}\n",
        peer.url()
    ))
    .unwrap();
    let robot = RealRobot {
        name: file.name.clone(),
        driver_kind: file.kind().name(),
        driver: file.connect().unwrap(),
    };
    let mut server = Server::start_with_robot(
        config(server::serve::speed::Speed::Factor(1.0)),
        None,
        Some(robot),
    )
    .unwrap();
    let mission = || async { call(&server, "GET", "/api/mission", None).await.1 };
    // Even before the mission thread's first publication, the status names this robot,
    // not yet up (a regression: it once read "simulator", ok).
    let first = mission().await;
    assert_eq!(first["robot"]["driver"], "rosbridge", "{first}");
    let start = Instant::now();
    while mission().await["robot"]["ok"] != true {
        assert!(start.elapsed() < PATIENCE, "rosbridge never came up");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    // Worlds and speeds are for the simulator.
    assert_error(
        &call(
            &server,
            "POST",
            "/api/mission/start",
            Some(r#"{"world": "pacom"}"#),
        )
        .await,
        StatusCode::BAD_REQUEST,
        "real robot",
    );
    assert_error(
        &call(
            &server,
            "POST",
            "/api/mission/start",
            Some(r#"{"speed": "10x"}"#),
        )
        .await,
        StatusCode::BAD_REQUEST,
        "real time",
    );
    let (code, body, _) = call(&server, "POST", "/api/mission/start", None).await;
    assert_eq!(code, StatusCode::OK, "{body} {}", mission().await["robot"]);
    while mission().await["figures"]["path_length_m"]
        .as_f64()
        .unwrap_or(0.0)
        < 0.3
    {
        assert!(start.elapsed() < 2 * PATIENCE, "the robot never drove");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // Emergency stop: a zero Twist at once, held until released; release leaves it paused.
    let (code, estopped, _) = call(&server, "POST", "/api/mission/estop", None).await;
    assert_eq!(code, StatusCode::OK);
    assert_eq!(
        (state(&estopped), estopped["estop"].as_bool()),
        ("estopped", Some(true))
    );
    tokio::time::sleep(Duration::from_millis(1000)).await;
    let log = peer.log();
    let last = log.twists.last().unwrap().1;
    assert_eq!(
        (last.linear_m_s, last.angular_rad_s),
        (0.0, 0.0),
        "{:?}",
        &log.twists[log.twists.len() - 3..]
    );
    assert_error(
        &call(&server, "POST", "/api/mission/resume", None).await,
        StatusCode::CONFLICT,
        "release it first",
    );
    assert_error(
        &call(&server, "POST", "/api/mission/start", None).await,
        StatusCode::CONFLICT,
        "already running",
    );
    let (_, released, _) = call(&server, "POST", "/api/mission/release", None).await;
    assert_eq!(
        (state(&released), released["estop"].as_bool()),
        ("paused", Some(false))
    );
    assert_error(
        &call(&server, "POST", "/api/mission/release", None).await,
        StatusCode::CONFLICT,
        "not engaged",
    );
    let (_, resumed, _) = call(&server, "POST", "/api/mission/resume", None).await;
    assert!(
        matches!(state(&resumed), "exploring" | "improving"),
        "{resumed}"
    );

    // The link drops and stays down a while (1.5 s, and until the test has seen the hold, so
    // that a loaded machine cannot make it miss it): faulted, then back and on to the end.
    peer.set_refusing(true);
    peer.drop_connections();
    let mut saw_fault = false;
    let down = Instant::now();
    let mut watch = MissionWatch::new();
    let end = loop {
        let v = mission().await;
        saw_fault |= state(&v) == "faulted";
        if saw_fault && down.elapsed() > Duration::from_millis(1500) {
            peer.set_refusing(false);
        }
        assert!(
            saw_fault || down.elapsed() < PATIENCE,
            "a dropped rosbridge link never held the mission in {PATIENCE:?}: {v}"
        );
        if is_over(&v) {
            break v;
        }
        // While the link is down mission time stands still: that is the hold under test.
        if saw_fault && down.elapsed() > Duration::from_millis(1500) {
            watch.check(&v);
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    assert!(saw_fault, "a dropped rosbridge link holds the mission");
    assert_eq!(state(&end), "complete", "{end}");
    let (_, _, pgm) = call(&server, "GET", "/api/map.pgm", None).await;
    let (_, _, yaml) = call(&server, "GET", "/api/map.yaml", None).await;
    // The peer's /odom is the simulator's odometry, which starts at the true start pose.
    assert_map_true_to_room(&pgm, &String::from_utf8_lossy(&yaml), Pose2::default());
    server.stop();
}
