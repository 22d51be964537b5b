//! Mission logs (docs/mcap.md): a pacom mission recorded with `run --mcap` reads back with
//! the mcap crate's own reader and replays identically; a killed server leaves a readable
//! file; a truncated, corrupt or foreign file is a clear error with status 2; a tampered
//! command is found by `replay`, which names its frame.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::cli::{mission_control, stderr_of};
use crate::support::temp_dir;

/// The pacom mission's log, recorded once for the tests of this module.
/// Where a mission's log ends: its work's end plus the return home (docs/operator.md).
fn logged_until_s(result: &serde_json::Value) -> f64 {
    result["sim_time_s"].as_f64().unwrap() + result["return_home"]["time_s"].as_f64().unwrap_or(0.0)
}

fn pacom_log() -> &'static (PathBuf, serde_json::Value) {
    static LOG: std::sync::OnceLock<(PathBuf, serde_json::Value)> = std::sync::OnceLock::new();
    LOG.get_or_init(|| {
        let dir = temp_dir("mcap-pacom");
        let mcap = dir.join("pacom.mcap");
        let out = dir.join("result.json");
        let o = mission_control(&[
            "run",
            "--world",
            "pacom",
            "--seed",
            "1",
            "--mcap",
            mcap.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr_of(&o));
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("mission log"), "{stdout}");
        assert!(stdout.contains(" 0 dropped"), "{stdout}");
        let result = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        (mcap, result)
    })
}

const FRAME_TOPICS: [&str; 4] = [
    "/frames/odometry",
    "/frames/laser",
    "/frames/camera",
    "/frames/detections",
];

#[test]
fn a_pacom_mission_log_reads_back_with_the_mcap_crate() {
    let (path, result) = pacom_log();
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().expect("a summary");
    let view: BTreeMap<&str, &str> = server::foxglove::TOPICS.iter().copied().collect();
    let mut schemas = BTreeMap::new();
    for c in summary.channels.values() {
        let s = c.schema.as_ref().expect("every channel has a schema");
        if let Some(name) = view.get(c.topic.as_str()) {
            // The Foxglove view's channels, in Foxglove's own schemas.
            assert_eq!((s.name.as_str(), s.encoding.as_str()), (*name, "protobuf"));
            assert_eq!(c.message_encoding, "protobuf", "{}", c.topic);
        } else {
            assert_eq!(s.encoding, "jsonschema", "{}", c.topic);
            assert_eq!(c.message_encoding, "json", "{}", c.topic);
            let schema: serde_json::Value = serde_json::from_slice(&s.data).unwrap();
            assert_eq!(schema["title"], s.name, "{}", c.topic);
        }
        schemas.insert(c.topic.clone(), s.name.clone());
    }
    for topic in FRAME_TOPICS
        .iter()
        .chain(&["/engine/commands", "/engine/decisions"])
        .chain(view.keys())
    {
        assert!(schemas.contains_key(*topic), "{topic} missing: {schemas:?}");
    }
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut seqs = Vec::new();
    let mut last_laser_ns = 0;
    let sim_time_ns = (logged_until_s(result) * 1e9).round() as u64;
    let mut last_map = None;
    let mut last_rooms = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        *counts.entry(m.channel.topic.clone()).or_default() += 1;
        if view.contains_key(m.channel.topic.as_str()) {
            // Logged in mission time, as the frames are.
            assert!(
                m.log_time <= sim_time_ns,
                "{}: {}",
                m.channel.topic,
                m.log_time
            );
            if m.channel.topic == "/map" {
                last_map = Some(m.data.to_vec());
            }
            if m.channel.topic == "/rooms" {
                last_rooms = Some(m.data.to_vec());
            }
            continue;
        }
        let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
        if FRAME_TOPICS.contains(&m.channel.topic.as_str()) {
            seqs.push(v["seq"].as_u64().unwrap());
            // log time is the frame's stamp, mission time in ns.
            let stamp_ns = (v["stamp_s"].as_f64().unwrap() * 1e9).round() as u64;
            assert_eq!(m.log_time, stamp_ns);
        }
        if m.channel.topic == "/frames/laser" {
            assert!(m.log_time >= last_laser_ns);
            last_laser_ns = m.log_time;
            assert!(v["ranges_m"].as_array().unwrap().len() > 100);
        }
    }
    // Every frame the engine received, numbered without a gap.
    assert_eq!(seqs, (0..seqs.len() as u64).collect::<Vec<_>>());
    // Counts against the mission's own figures.
    assert_eq!(
        counts["/engine/decisions"],
        result["decisions"].as_u64().unwrap()
    );
    let sim_time_s = logged_until_s(result);
    let scans = counts["/frames/laser"] as f64;
    // The simulated laser runs at 10 Hz (SimConfig); odometry at least as often.
    assert!(
        (scans - sim_time_s * 10.0).abs() <= 2.0,
        "{scans} scans in {sim_time_s} s"
    );
    assert!(counts["/frames/odometry"] as f64 >= scans);
    assert!(counts["/frames/camera"] > 0 && counts["/frames/detections"] > 0);
    assert!(counts["/engine/commands"] > 0);
    // The view's channels: every scan, the frames with every publication, a grid at least
    // every 30 s of mission time, the map itself a Foxglove grid of the mission's map.
    assert_eq!(counts["/scan"] as f64, scans);
    assert!((counts["/tf"] as f64 - sim_time_s * 10.0).abs() <= 2.0);
    assert!(counts["/map"] as f64 >= sim_time_s / 30.0);
    let map =
        <foxglove::schemas::Grid as foxglove::Decode>::decode(last_map.expect("a map").as_slice())
            .unwrap();
    assert!(map.column_count > 0 && !map.data.is_empty());
    // The rooms, segmented at the end, with the last publication (regression: `run --mcap`
    // logs had an empty `/rooms`): an outline for each room of the result.
    let rooms = <foxglove::schemas::SceneUpdate as foxglove::Decode>::decode(
        last_rooms.expect("rooms").as_slice(),
    )
    .unwrap();
    let outlines: usize = rooms.entities.iter().map(|e| e.lines.len()).sum();
    let detected = result["rooms"]["detected"].as_u64().unwrap() as usize;
    assert!(detected > 0);
    assert_eq!(outlines, detected, "{:?}", result["rooms"]);
    // The summary's statistics agree with the stream.
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, counts.values().sum::<u64>());
    // Attachments: the configuration, the robot, the world, the result JSON.
    let names: Vec<String> = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect();
    for name in [
        "engine_config.json",
        "robot_spec.json",
        "world.json",
        "result.json",
    ] {
        assert!(names.iter().any(|n| n == name), "{name} missing: {names:?}");
    }
    let end = summary
        .metadata_indexes
        .iter()
        .find(|m| m.name == "mission_end")
        .expect("mission_end metadata");
    let end = mcap::read::metadata(&bytes, end).unwrap();
    assert_eq!(end.metadata["dropped"], "0");
    assert_eq!(end.metadata["frames"], seqs.len().to_string());
    assert_eq!(
        end.metadata["engine.decisions"],
        result["decisions"].to_string()
    );
}

#[test]
fn replay_reproduces_the_pacom_mission() {
    let (path, result) = pacom_log();
    let o = mission_control(&["replay", path.to_str().unwrap(), "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr_of(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(report["divergence"].is_null(), "{report}");
    assert!(report["frames"].as_u64().unwrap() > 1000);
    assert_eq!(report["decisions"], result["decisions"]);
    assert!(
        report["figures_compared"].as_u64().unwrap() >= 9,
        "{report}"
    );
    // The recorded result JSON is the run's own, timings aside.
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let index = summary
        .attachment_indexes
        .iter()
        .find(|a| a.name == "result.json")
        .unwrap();
    let attached = mcap::read::attachment(&bytes, index).unwrap();
    let mut attached: serde_json::Value = serde_json::from_slice(&attached.data).unwrap();
    let mut result = result.clone();
    for v in [&mut attached, &mut result] {
        v["wall_time_s"] = serde_json::Value::Null;
        v["decision_ms"] = serde_json::Value::Null;
    }
    assert_eq!(attached, result);
    // mcap-info agrees.
    let o = mission_control(&["mcap-info", path.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["complete"], true);
    assert_eq!(info["frames"], report["frames"]);
    assert_eq!(info["dropped"], 0);
    assert!((info["duration_s"].as_f64().unwrap() - logged_until_s(&result)).abs() < 0.2);
}

/// Rewrites `from` into `to` with every JSON message passed through `edit` (topic, JSON);
/// the Foxglove view's (protobuf) messages are copied as they are.
fn rewrite(from: &Path, to: &Path, mut edit: impl FnMut(&str, &mut serde_json::Value)) {
    let bytes = std::fs::read(from).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut w =
        mcap::Writer::new(std::io::BufWriter::new(std::fs::File::create(to).unwrap())).unwrap();
    for index in &summary.metadata_indexes {
        w.write_metadata(&mcap::read::metadata(&bytes, index).unwrap())
            .unwrap();
    }
    for index in &summary.attachment_indexes {
        w.attach(&mcap::read::attachment(&bytes, index).unwrap())
            .unwrap();
    }
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let mut m = m.unwrap();
        if m.channel.message_encoding == "json" {
            let mut v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            edit(&m.channel.topic, &mut v);
            m.data = serde_json::to_vec(&v).unwrap().into();
        }
        w.write(&m).unwrap();
    }
    w.finish().unwrap();
}

#[test]
fn replay_finds_a_changed_command_and_names_its_frame() {
    let (path, _) = pacom_log();
    let dir = temp_dir("mcap-tamper");
    let tampered = dir.join("tampered.mcap");
    let mut n = 0;
    let mut changed_seq = None;
    rewrite(path, &tampered, |topic, v| {
        if topic == "/engine/commands" {
            n += 1;
            if n == 200 {
                changed_seq = v["seq"].as_u64();
                v["commands"] = serde_json::json!([{"type": "velocity", "linear_m_s": 0.123, "angular_rad_s": 0.0}]);
            }
        }
    });
    let seq = changed_seq.expect("200 command messages");
    let o = mission_control(&["replay", tampered.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr_of(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("diverges at frame {seq} ")),
        "{stdout}"
    );
    assert!(stdout.contains("0.123"), "{stdout}");
    assert!(stderr_of(&o).contains("tampered.mcap"));
}

/// Exit status 2, one line naming the file, no panic.
fn assert_bad_file(args: &[&str], file: &Path, needle: &str) {
    let o = mission_control(args);
    let err = stderr_of(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        err.lines().filter(|l| !l.trim().is_empty()).count(),
        1,
        "{err}"
    );
    assert!(err.contains(&file.display().to_string()), "{err}");
    assert!(
        err.contains(needle),
        "{args:?}: {err:?} should say {needle:?}"
    );
}

#[test]
fn truncated_corrupt_and_foreign_files_are_clear_errors() {
    let (path, _) = pacom_log();
    let dir = temp_dir("mcap-bad");
    let good = std::fs::read(path).unwrap();
    let p = |name: &str| dir.join(name);

    let truncated = p("truncated.mcap");
    std::fs::write(&truncated, &good[..good.len() / 2]).unwrap();
    assert_bad_file(
        &["replay", truncated.to_str().unwrap()],
        &truncated,
        "cut off",
    );
    // mcap-info reads what it holds; replay --partial replays it.
    let o = mission_control(&["mcap-info", truncated.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["complete"], false);
    assert!(
        info["chunks"].as_u64().unwrap() > 1 && info["frames"].as_u64().unwrap() > 100,
        "{info}"
    );
    let o = mission_control(&["replay", "--partial", truncated.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr_of(&o));

    let corrupt = p("corrupt.mcap");
    let mut bytes = good.clone();
    let mid = bytes.len() / 3;
    for b in &mut bytes[mid..mid + 64] {
        *b ^= 0x5a;
    }
    std::fs::write(&corrupt, &bytes).unwrap();
    assert_bad_file(&["replay", corrupt.to_str().unwrap()], &corrupt, "");

    let random = p("random.mcap");
    let noise: Vec<u8> = (0..100_000u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    std::fs::write(&random, &noise).unwrap();
    assert_bad_file(
        &["replay", random.to_str().unwrap()],
        &random,
        "not a readable MCAP file",
    );
    assert_bad_file(
        &["mcap-info", random.to_str().unwrap()],
        &random,
        "not a readable MCAP file",
    );

    let empty = p("empty.mcap");
    std::fs::write(&empty, b"").unwrap();
    assert_bad_file(
        &["replay", empty.to_str().unwrap()],
        &empty,
        "not a readable MCAP file",
    );
    let missing = p("missing.mcap");
    assert_bad_file(&["replay", missing.to_str().unwrap()], &missing, "");

    // A well-formed MCAP file of somebody else's.
    let foreign = p("foreign.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&foreign).unwrap(),
    ))
    .unwrap();
    let schema = w
        .add_schema("std_msgs/String", "ros1msg", b"string data")
        .unwrap();
    let channel = w
        .add_channel(schema, "/chatter", "ros1", &BTreeMap::new())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: channel,
            sequence: 0,
            log_time: 1,
            publish_time: 1,
        },
        b"\x05\x00\x00\x00hello",
    )
    .unwrap();
    w.finish().unwrap();
    drop(w);
    assert_bad_file(
        &["replay", foreign.to_str().unwrap()],
        &foreign,
        "not a mission log",
    );
    let o = mission_control(&["mcap-info", foreign.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("/chatter"));

    // One of ours whose engine configuration is not one.
    let bad_config = p("bad-config.mcap");
    {
        let bytes = std::fs::read(path).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let mut w = mcap::Writer::new(std::io::BufWriter::new(
            std::fs::File::create(&bad_config).unwrap(),
        ))
        .unwrap();
        for index in &summary.metadata_indexes {
            w.write_metadata(&mcap::read::metadata(&bytes, index).unwrap())
                .unwrap();
        }
        for index in &summary.attachment_indexes {
            let mut a = mcap::read::attachment(&bytes, index).unwrap();
            if a.name == "engine_config.json" {
                a.data = br#"{"candidates": "many"}"#.to_vec().into();
            }
            w.attach(&a).unwrap();
        }
        for m in mcap::MessageStream::new(&bytes).unwrap().take(50) {
            w.write(&m.unwrap()).unwrap();
        }
        w.finish().unwrap();
    }
    assert_bad_file(
        &["replay", bad_config.to_str().unwrap()],
        &bad_config,
        "engine_config.json",
    );
}

#[test]
fn a_server_killed_mid_mission_leaves_a_readable_log() {
    use std::io::{BufRead, BufReader};
    let dir = temp_dir("mcap-kill");
    let mut child = Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--speed",
            "20x",
            "--record",
            dir.to_str().unwrap(),
            "--no-save",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the server");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("listening on"), "{first:?}");
    // A few chunks (one a second at least), far from the end of the mission (400 s at 20x).
    std::thread::sleep(Duration::from_secs(3));
    let killed = Command::new("kill")
        .args(["-KILL", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < crate::support::PATIENCE);
        std::thread::sleep(Duration::from_millis(20));
    }
    let files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    let name = files[0].file_name().unwrap().to_string_lossy().into_owned();
    assert!(name.contains("-mission-1-pacom.mcap"), "{name}");
    let o = mission_control(&["mcap-info", files[0].to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(info["complete"], false, "{info}");
    assert!(info["frames"].as_u64().unwrap() > 0, "{info}");
    assert!(info["chunks"].as_u64().unwrap() >= 1, "{info}");
    // What it holds replays identically as far as it goes.
    let o = mission_control(&["replay", "--partial", files[0].to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        stderr_of(&o)
    );
}

async fn mission_until(
    server: &server::serve::Server,
    done: impl Fn(&serde_json::Value) -> bool,
) -> serde_json::Value {
    let deadline = Instant::now() + crate::support::PATIENCE;
    loop {
        let (_, status, _) = crate::server::call(server, "GET", "/api/mission", None).await;
        if done(&status) {
            return status;
        }
        assert!(Instant::now() < deadline, "timed out: {status}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// `serve --record`: the mission's log is listed and served, behind the token, by name only,
/// and replays identically.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn served_missions_are_recorded_listed_and_downloaded() {
    use axum::http::StatusCode;
    use server::serve::speed::Speed;
    let dir = temp_dir("mcap-served");
    // Not `max`: a writer behind a mission at full speed drops (and counts) what it cannot
    // take, which is its design but not what this test is about (at 30x it did on a loaded
    // machine).
    let mut cfg = crate::server::config(Speed::Factor(15.0));
    cfg.record_dir = Some(dir.clone());
    cfg.token = Some("a-long-enough-test-token".into());
    let mut server = server::serve::Server::start(cfg, None).unwrap();
    let auth = [("authorization", "Bearer a-long-enough-test-token")];
    let call = |method: &'static str, uri: String| {
        let server = &server;
        async move { crate::server::call_with(server, method, &uri, None, &auth).await }
    };
    // Another producer's channel (the Foxglove view's), through the server's sink.
    let context = foxglove::Context::new();
    assert!(context.add_sink(server.state.recording_sink.clone()));
    let events = context
        .channel_builder("/test/events")
        .build::<foxglove::schemas::Log>();
    let (s, _, _) = call("POST", "/api/mission/start".into()).await;
    assert_eq!(s, StatusCode::OK);
    let log = |message: &str| foxglove::schemas::Log {
        message: message.into(),
        ..foxglove::schemas::Log::default()
    };
    events.log_with_time(&log("during the mission"), 1_000_000);
    // A few seconds of mission, then stop: the log closes with the mission.
    let deadline = Instant::now() + crate::support::PATIENCE;
    loop {
        let (_, status, _) = call("GET", "/api/mission".into()).await;
        if status["figures"]["decisions"].as_u64().unwrap_or(0) >= 3 {
            assert!(
                status["recording"]["written"].as_u64().unwrap() > 0,
                "{status}"
            );
            break;
        }
        assert!(Instant::now() < deadline, "{status}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    // The operator changes the weights mid-mission: the log says from which frame, so the
    // replay below makes the later decisions with them too.
    let (s, patched, _) = crate::server::call_with(
        &server,
        "PATCH",
        "/api/mission",
        Some(r#"{"lambda_dist": 0.77}"#),
        &auth,
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{patched}");
    // So do a parameter and a zone (regression: zone edits were not in the log, and a
    // replay of a mission whose zones changed diverged).
    for (method, uri, body) in [
        (
            "PATCH",
            "/api/parameters",
            r#"{"camera_coverage_goal": 0.9}"#,
        ),
        (
            "POST",
            "/api/zones",
            r#"{"kind": "keep_out", "polygon": [[-3, -3], [-2, -3], [-2, -2]]}"#,
        ),
    ] {
        let (s, body, _) = crate::server::call_with(&server, method, uri, Some(body), &auth).await;
        assert_eq!(s, StatusCode::OK, "{uri}: {body}");
    }
    let deadline = Instant::now() + crate::support::PATIENCE;
    loop {
        let (_, status, _) = call("GET", "/api/mission".into()).await;
        if status["figures"]["decisions"].as_u64().unwrap_or(0) >= 6 {
            break;
        }
        assert!(Instant::now() < deadline, "{status}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(
        call("POST", "/api/mission/stop".into()).await.0,
        StatusCode::OK
    );
    let deadline = Instant::now() + crate::support::PATIENCE;
    let listing = loop {
        let (s, listing, _) = call("GET", "/api/recordings".into()).await;
        assert_eq!(s, StatusCode::OK);
        if listing["recordings"][0]["complete"] == true {
            break listing;
        }
        assert!(Instant::now() < deadline, "{listing}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    };
    let entries = listing["recordings"].as_array().unwrap();
    assert_eq!(entries.len(), 1, "{listing}");
    let name = entries[0]["name"].as_str().unwrap().to_string();
    assert!(name.ends_with("-mission-1-pacom.mcap"), "{name}");
    assert!(
        entries[0]["duration_s"].as_f64().unwrap() > 1.0,
        "{listing}"
    );
    let (s, _, bytes) = call("GET", format!("/api/recordings/{name}")).await;
    assert_eq!(s, StatusCode::OK);
    let on_disk = std::fs::read(dir.join(&name)).unwrap();
    assert_eq!(
        bytes.len() as u64,
        entries[0]["size_bytes"].as_u64().unwrap()
    );
    assert_eq!(bytes, on_disk);
    let foreign: Vec<String> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/test/events")
        .map(|m| {
            assert_eq!(m.channel.schema.as_ref().unwrap().name, "foxglove.Log");
            <foxglove::schemas::Log as foxglove::Decode>::decode(m.data.as_ref())
                .unwrap()
                .message
        })
        .collect();
    let (_, after, _) = call("GET", "/api/mission".into()).await;
    let recording = &after["recording"];
    assert_eq!(recording["dropped"], 0, "{recording}");
    assert_eq!(foreign, ["during the mission"], "{recording}");
    // The server's own Foxglove channels (foxglove/recorded.rs), in mission time.
    let stream: Vec<_> = mcap::MessageStream::new(&bytes)
        .unwrap()
        .map(|m| m.unwrap())
        .collect();
    let duration_ns = (entries[0]["duration_s"].as_f64().unwrap() * 1e9) as u64;
    for topic in [
        "/map",
        "/tf",
        "/robot/pose",
        "/scan",
        "/events",
        "/decision",
        "/mission/status",
    ] {
        let of: Vec<_> = stream.iter().filter(|m| m.channel.topic == topic).collect();
        assert!(!of.is_empty(), "{topic} is not in the served mission's log");
        assert!(of.iter().all(|m| m.log_time <= duration_ns + 1_000_000_000));
    }
    // Fed by the mission thread after every step (regression: fed from the publication by a
    // thread of their own, a mission at `max` speed could end before it logged one scan):
    // a scan for every laser frame of the log.
    let count = |topic: &str| stream.iter().filter(|m| m.channel.topic == topic).count();
    assert_eq!(count("/scan"), count("/frames/laser"), "{listing}");
    // The server's own events are in it too, beside the engine's.
    let events_logged: Vec<String> = stream
        .iter()
        .filter(|m| m.channel.topic == "/events")
        .map(|m| {
            <foxglove::schemas::Log as foxglove::Decode>::decode(m.data.as_ref())
                .unwrap()
                .name
        })
        .collect();
    for name in [
        "mission-control/mission_started",
        "mission-control/goal_reached",
        "mission-control/mission_stopped",
        "mission-control/parameters_changed",
    ] {
        assert!(
            events_logged.iter().any(|n| n == name),
            "{name}: {events_logged:?}"
        );
    }
    // Between missions the sink records nothing (and does not fail).
    events.log_with_time(&log("after the mission"), 2_000_000);
    // Without the token, nothing; names are plain file names of the directory.
    let (s, _, _) = crate::server::call(&server, "GET", "/api/recordings", None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let (s, _, _) =
        crate::server::call(&server, "GET", &format!("/api/recordings/{name}"), None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    std::fs::write(dir.parent().unwrap().join("outside.mcap"), b"secret").unwrap();
    std::os::unix::fs::symlink(
        dir.parent().unwrap().join("outside.mcap"),
        dir.join("link.mcap"),
    )
    .unwrap();
    for (uri, status) in [
        ("/api/recordings/..%2Foutside.mcap", StatusCode::BAD_REQUEST),
        ("/api/recordings/%2Fetc%2Fpasswd", StatusCode::BAD_REQUEST),
        ("/api/recordings/.hidden.mcap", StatusCode::BAD_REQUEST),
        ("/api/recordings/none.mcap", StatusCode::NOT_FOUND),
        ("/api/recordings/link.mcap", StatusCode::NOT_FOUND),
    ] {
        let (s, body, _) = call("GET", uri.into()).await;
        assert_eq!(s, status, "{uri}: {body}");
        assert!(body["error"].is_string(), "{uri}: {body}");
    }
    server.stop();
    // The served mission replays identically, the weights changed at their frame: the engine
    // is the same whatever drives it.
    let weights: Vec<serde_json::Value> = mcap::MessageStream::new(&on_disk)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/engine/weights")
        .map(|m| serde_json::from_slice(&m.data).unwrap())
        .collect();
    assert_eq!(weights.len(), 1, "{weights:?}");
    assert_eq!(weights[0]["weights"]["lambda_dist"], 0.77);
    let inputs: Vec<String> = mcap::MessageStream::new(&on_disk)
        .unwrap()
        .map(|m| m.unwrap())
        .filter(|m| m.channel.topic == "/engine/operator")
        .map(|m| {
            let v: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            v["input"]["kind"].as_str().unwrap().to_string()
        })
        .collect();
    assert_eq!(inputs, ["parameters", "zones"]);
    let o = mission_control(&["replay", dir.join(&name).to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        stderr_of(&o)
    );
}

/// `serve --replay`: the recorded pacom mission on the page again, through the same engine,
/// with pause and resume, to the same end.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn serve_replay_shows_the_recorded_mission_again() {
    use axum::http::StatusCode;
    use server::serve::speed::Speed;
    let (path, result) = pacom_log();
    let mut cfg = crate::server::config(Speed::Factor(20.0));
    cfg.replay = Some(path.clone());
    let mut server = server::serve::Server::start(cfg, None).unwrap();
    let (s, status, _) = crate::server::call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"speed": 20}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{status}");
    assert!(
        status["world"]
            .as_str()
            .unwrap()
            .starts_with("replay of pacom.mcap"),
        "{status}"
    );
    mission_until(&server, |s| {
        s["figures"]["decisions"].as_u64().unwrap_or(0) >= 1
    })
    .await;
    let (s, paused, _) = crate::server::call(&server, "POST", "/api/mission/pause", None).await;
    assert_eq!(
        (s, paused["state"].as_str()),
        (StatusCode::OK, Some("paused"))
    );
    let t = paused["figures"]["sim_time_s"].as_f64().unwrap();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (_, still, _) = crate::server::call(&server, "GET", "/api/mission", None).await;
    assert_eq!(
        still["figures"]["sim_time_s"].as_f64().unwrap(),
        t,
        "time stands still while paused"
    );
    let (s, _, _) = crate::server::call(
        &server,
        "PATCH",
        "/api/mission",
        Some(r#"{"speed": "max"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    assert_eq!(
        crate::server::call(&server, "POST", "/api/mission/resume", None)
            .await
            .0,
        StatusCode::OK
    );
    let end = mission_until(&server, |s| {
        s["state"] == "complete" || s["state"] == "failed"
    })
    .await;
    assert_eq!(end["state"], "complete", "{end}");
    assert_eq!(end["figures"]["decisions"], result["decisions"], "{end}");
    assert!(
        (end["figures"]["sim_time_s"].as_f64().unwrap() - logged_until_s(result)).abs() < 0.1,
        "{end}"
    );
    // The map it published is the replayed engine's.
    assert_eq!(
        crate::server::call(&server, "GET", "/api/map", None)
            .await
            .0,
        StatusCode::OK
    );
    server.stop();
}
