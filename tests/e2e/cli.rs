//! The `mission-control` binary: a whole run, its result JSON, and clear errors with exit
//! status 2 for bad input.

use std::path::Path;
use std::process::{Command, Output};

use crate::support::{shared_map, temp_dir};

pub(crate) fn mission_control(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .args(args)
        .output()
        .expect("run mission-control")
}

pub(crate) fn stderr_of(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit status 2, one line of error that contains each of `needles`, and no panic.
pub(crate) fn assert_usage_error(args: &[&str], needles: &[&str]) {
    let o = mission_control(args);
    let err = stderr_of(&o);
    assert_eq!(o.status.code(), Some(2), "args {args:?}: stderr {err}");
    assert!(!err.contains("panicked"), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "expected one line, got {err:?}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {err:?} should mention {n:?}");
    }
}

#[test]
fn run_writes_the_result_json_and_prints_a_summary() {
    let dir = temp_dir("cli-run");
    let out = dir.join("result.json");
    let o = mission_control(&[
        "run",
        "--world",
        "pacom",
        "--strategy",
        "combined",
        "--seed",
        "1",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    // The summary, then the return home (docs/operator.md).
    assert_eq!(stdout.lines().count(), 2, "{stdout}");
    assert!(
        stdout
            .lines()
            .nth(1)
            .is_some_and(|l| l.starts_with("return home: ")),
        "{stdout}"
    );
    assert!(
        stdout.contains("pacom combined seed 1: complete"),
        "{stdout}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("result")).expect("json");
    for key in [
        "world",
        "strategy",
        "planner",
        "lambdas",
        "seed",
        "outcome",
        "sim_time_s",
        "path_length_m",
        "decisions",
        "collisions",
        "laser_coverage",
        "camera_coverage",
        "wall_time_s",
        "decision_ms",
        "series",
        "goals",
    ] {
        assert!(v.get(key).is_some(), "result JSON lacks {key}");
    }
    assert_eq!(v["planner"], "tour", "the default planner");
    for key in ["median", "p95", "max"] {
        assert!(v["decision_ms"][key].as_f64().is_some());
    }
    let goal = &v["goals"][0];
    for key in ["s_obj", "s_map", "s_dist", "pose"] {
        assert!(goal.get(key).is_some(), "goal lacks {key}: {goal}");
    }
    assert_eq!(v["lambdas"]["lambda_dist"], 0.6);
    let sample = &v["series"][0];
    for key in ["t", "distance_m", "laser_coverage", "camera_coverage"] {
        assert!(sample.get(key).is_some());
    }
}

#[test]
fn worlds_lists_the_built_in_worlds() {
    let o = mission_control(&["worlds"]);
    assert!(o.status.success());
    let s = String::from_utf8_lossy(&o.stdout);
    for w in ["pacom", "office", "house"] {
        assert!(s.contains(w), "{s}");
    }
}

#[test]
fn weight_overrides_make_a_custom_strategy() {
    let dir = temp_dir("cli-custom");
    let out = dir.join("r.json");
    let o = mission_control(&[
        "run",
        "--world",
        "pacom",
        "--lambda-dist",
        "0.3",
        "--max-sim-time",
        "30",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).expect("result")).expect("json");
    assert_eq!(v["strategy"], "custom");
    assert_eq!(v["lambdas"]["lambda_dist"], 0.3);
    assert_eq!(v["outcome"], "timeout");
}

#[test]
fn bad_flags_are_clear_errors_with_status_2() {
    assert_usage_error(&["run", "--strategy", "greedy"], &["--strategy", "greedy"]);
    assert_usage_error(&["run", "--lambda-obj", "-1"], &["lambda_obj", "-1"]);
    assert_usage_error(&["run", "--lambda-map", "NaN"], &["lambda_map", "NaN"]);
    assert_usage_error(
        &[
            "run",
            "--lambda-obj",
            "0",
            "--lambda-map",
            "0",
            "--strategy",
            "combined",
        ],
        &["both 0"],
    );
    assert_usage_error(&["run", "--max-sim-time", "0"], &["--max-sim-time"]);
    assert_usage_error(&["run", "--max-sim-time", "inf"], &["--max-sim-time"]);
    assert_usage_error(&["run", "--world", "atlantis"], &["atlantis"]);
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p.to_str().expect("utf-8 path").to_string()
}

/// Regression (issue 16): `replay-log` exited 1 on bad input, and one non-UTF-8 byte failed
/// the whole log with no line number. Bad input is exit 2 with one line naming the file and
/// line; a log with one bad line replays, the line skipped and counted.
#[test]
fn replay_log_bad_input_exits_2_and_a_bad_line_is_skipped() {
    let dir = temp_dir("replay-bad-input");
    assert_usage_error(
        &["replay-log", "/nonexistent/intel.log"],
        &["/nonexistent/intel.log", "cannot read"],
    );
    assert_usage_error(
        &["replay-log", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    let bad = write(
        &dir,
        "bad.log",
        "FLASER 2 1 x\nFLASER 1 1 1e18 0 0 0 0 0 1\n",
    );
    assert_usage_error(
        &["replay-log", &bad],
        &["bad.log", "no usable FLASER line", "line 1"],
    );
    let empty = write(&dir, "empty.log", "ODOM 1 2 3\n");
    assert_usage_error(&["replay-log", &empty], &["empty.log", "no FLASER lines"]);

    // A small room scanned from three poses, one line corrupted by a non-UTF-8 byte.
    let ranges = vec!["2.0"; 181].join(" ");
    let line = |x: f64, t: f64| format!("FLASER 181 {ranges} {x} 0 0 {x} 0 0 {t} host {t}\n");
    let mut bytes = line(0.0, 1.0).into_bytes();
    bytes.extend_from_slice(b"FLASER 1 2.0 0 \xff 0 0 0 0 1.5\n");
    bytes.extend_from_slice(line(0.1, 2.0).as_bytes());
    bytes.extend_from_slice(line(0.2, 3.0).as_bytes());
    let log = dir.join("one-bad-line.log");
    std::fs::write(&log, bytes).expect("write");
    let o = mission_control(&[
        "replay-log",
        log.to_str().expect("utf-8"),
        "--odometry-noise",
        "none",
    ]);
    let err = stderr_of(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        err.contains("skipped 1 bad FLASER line") && err.contains("line 2: not UTF-8"),
        "{err}"
    );
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("report JSON");
    assert_eq!(report["scans"], 3);
    assert_eq!(report["skipped_lines"], 1);
    assert_eq!(report["skipped"][0]["line"], 2);
}

#[test]
fn bad_world_files_are_clear_errors_with_status_2() {
    let dir = temp_dir("cli-worlds");
    let box_walls = r#"[[[0,0],[4,0],[4,4],[0,4],[0,0]]]"#;
    let malformed = write(&dir, "malformed.json", "{\"name\": \"x\", \"walls\": [");
    assert_usage_error(&["run", "--world", &malformed], &["malformed.json"]);
    let in_wall = write(
        &dir,
        "in_wall.json",
        &format!(
            r#"{{"name":"w","walls":{box_walls},"objects":[],"start":{{"x":0.0,"y":2.0,"theta":0}}}}"#
        ),
    );
    assert_usage_error(&["run", "--world", &in_wall], &["in_wall.json", "start"]);
    let outside = write(
        &dir,
        "outside.json",
        &format!(
            r#"{{"name":"w","walls":{box_walls},"objects":[],"start":{{"x":9.0,"y":9.0,"theta":0}}}}"#
        ),
    );
    assert_usage_error(&["run", "--world", &outside], &["outside.json"]);
    let huge = write(
        &dir,
        "huge.json",
        &format!(
            r#"{{"name":"w","walls":{box_walls},"objects":[],"start":{{"x":1e999,"y":2.0,"theta":0}}}}"#
        ),
    );
    assert_usage_error(&["run", "--world", &huge], &["huge.json"]);
    let missing = dir.join("nowhere.json");
    assert_usage_error(
        &["run", "--world", missing.to_str().expect("utf-8")],
        &["nowhere.json"],
    );
    // A map whose image is shorter than its header says.
    std::fs::write(dir.join("short.pgm"), b"P5\n10 10\n255\n\xfe\xfe\xfe").expect("write");
    let yaml = write(
        &dir,
        "short.yaml",
        "image: short.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    assert_usage_error(&["run", "--world", &yaml], &["short"]);
}

#[test]
fn a_map_server_yaml_is_a_world() {
    let yaml = shared_map("lse_arena.yaml");
    let o = mission_control(&[
        "run",
        "--world",
        yaml.to_str().expect("utf-8"),
        "--max-sim-time",
        "20",
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
}

/// `--map-out` writes the semantic map: a grid whose layers decode to its size, the objects
/// with their ellipses, rooms whose labels decode and name existing rooms, a trajectory.
#[test]
fn map_out_writes_the_semantic_map() {
    use base64::Engine as _;
    let dir = temp_dir("cli-map");
    let map_path = dir.join("map.json");
    let o = mission_control(&[
        "run",
        "--world",
        "house",
        "--seed",
        "2",
        "--map-out",
        map_path.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let text = std::fs::read_to_string(&map_path).expect("map written");
    let m: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(m["format"], "mission-control/semantic-map");
    assert_eq!(m["version"], 1);
    assert_eq!(m["phase"], "finished");
    let g = &m["grid"];
    let cells = (g["width"].as_u64().unwrap() * g["height"].as_u64().unwrap()) as usize;
    let b64 = |v: &serde_json::Value| {
        base64::engine::general_purpose::STANDARD
            .decode(v.as_str().expect("base64 string"))
            .expect("valid base64")
    };
    let occupancy = b64(&g["occupancy"]);
    assert_eq!(occupancy.len(), cells);
    assert!(occupancy.iter().all(|v| [0, 100, 255].contains(v)));
    assert!(occupancy.iter().filter(|&&v| v == 0).count() > cells / 4);
    assert_eq!(b64(&g["viewed"]).len(), cells);
    let objects = m["objects"].as_array().expect("objects");
    assert!(objects.len() >= 9, "{} objects", objects.len());
    for o in objects {
        let e = &o["ellipse"];
        assert!(e["semi_major_m"].as_f64().unwrap() >= e["semi_minor_m"].as_f64().unwrap());
        assert_eq!(e["confidence"], 0.95);
        assert!(o["hits"].as_u64().unwrap() >= 3);
        // Kept after the phase: confirmed, so far more likely an object than not.
        let p = o["existence_probability"]
            .as_f64()
            .expect("existence_probability");
        assert!((0.5..=1.0).contains(&p), "{p}");
    }
    let rooms = m["rooms"]["rooms"].as_array().expect("rooms");
    assert!(rooms.len() >= 4, "{} rooms", rooms.len());
    let labels = b64(&m["rooms"]["labels"]);
    assert_eq!(labels.len(), 2 * cells);
    let max_label = labels
        .chunks(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .max()
        .unwrap();
    assert_eq!(max_label as usize, rooms.len());
    assert!(!m["rooms"]["doors"].as_array().unwrap().is_empty());
    assert!(m["trajectory"].as_array().unwrap().len() > 100);
    assert!(!m["improvement_visits"].as_array().unwrap().is_empty());
}

#[test]
fn no_improvement_skips_the_phase() {
    let dir = temp_dir("cli-noimp");
    let out = dir.join("result.json");
    let o = mission_control(&[
        "run",
        "--no-improvement",
        "--out",
        out.to_str().expect("utf-8 path"),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(r["improvement"]["visits"], 0);
    assert_eq!(r["improvement"]["sim_time_s"], 0.0);
    assert_eq!(
        r["objects"]["tracks"],
        r["objects"]["before_improvement"]["tracks"]
    );
}

#[test]
fn baselines_refuse_score_weights() {
    assert_usage_error(
        &["run", "--strategy", "explore-lite", "--lambda-dist", "0.3"],
        &["--lambda-*", "explore-lite"],
    );
}

#[test]
fn serve_refuses_unsafe_or_bad_settings() {
    assert_usage_error(
        &["serve", "--addr", "0.0.0.0:0"],
        &["--addr 0.0.0.0:0", "--token"],
    );
    assert_usage_error(&["serve", "--addr", "localhost"], &["--addr", "localhost"]);
    assert_usage_error(&["serve", "--speed", "warp"], &["--speed", "warp"]);
    assert_usage_error(&["serve", "--world", "atlantis"], &["atlantis"]);
    assert_usage_error(&["serve", "--planner", "greedy"], &["--planner", "greedy"]);
    // A robot file is checked, and named, before anything connects.
    assert_usage_error(
        &["serve", "--robot", "/nonexistent/robot.yaml"],
        &["--robot /nonexistent/robot.yaml", "No such file"],
    );
    let dir = crate::support::temp_dir("cli-robot");
    let bad = dir.join("robot.yaml");
    std::fs::write(
        &bad,
        "hardware:\n  base: {link: {type: serial, path: /dev/ttyS0, baud: 9600}, model: p9}\n",
    )
    .unwrap();
    let bad = bad.to_str().unwrap();
    assert_usage_error(&["serve", "--robot", bad], &["hardware.base.model", "p9"]);
}

/// SIGTERM: the robot is stopped first, then the server exits cleanly.
#[test]
fn serve_shuts_down_cleanly_on_sigterm() {
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--speed",
            "10x",
            "--no-record",
            "--no-save",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start the server");
    let stdout = child.stdout.take().expect("stdout");
    let mut first = String::new();
    BufReader::new(stdout)
        .read_line(&mut first)
        .expect("read the first line");
    assert!(
        first.starts_with("listening on http://127.0.0.1:"),
        "{first:?}"
    );
    std::thread::sleep(std::time::Duration::from_millis(500));
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break s;
        }
        // A clean exit takes well under a second; the patience only catches a hang.
        assert!(
            start.elapsed() < crate::support::PATIENCE,
            "the server did not exit within {:?} of SIGTERM",
            crate::support::PATIENCE
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().expect("stderr"), &mut err)
        .expect("stderr");
    assert!(status.success(), "exit {status:?}: {err}");
    assert!(err.contains("stopping the robot"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
