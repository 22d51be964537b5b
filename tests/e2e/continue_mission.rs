//! "Continue tomorrow" (docs/saved-state.md): a server killed in the middle of a mission
//! leaves its last periodic save; a new server on the same state directory offers it, continues
//! it through the API, and the mission ends with the coverage of an uninterrupted run of the
//! same seed, within the seeds' spread. In the browser: the page's "Continue the saved
//! mission" button continues a mission `run --save-state` left (screenshot for
//! docs/operator.md with `UPDATE_SCREENSHOTS=1`). And `run --resume` against the same seed.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use engine::Strategy;
use serde_json::Value;
use server::saved_state::listing;
use server::serve::speed::Speed;

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_server_with, wait_for,
};
use crate::cdp::Cdp;
use crate::cli::{mission_control, stderr_of};
use crate::known_map::saved_pacom;
use crate::support::{run_builtin, temp_dir, PATIENCE};

/// Seeds 1-3 of pacom `combined` uninterrupted: (laser, camera) coverage of seed 1 and the
/// spread over the three (at least a percent, the measurement's own resolution).
fn uninterrupted() -> ((f64, f64), (f64, f64)) {
    static FIGURES: std::sync::OnceLock<((f64, f64), (f64, f64))> = std::sync::OnceLock::new();
    *FIGURES.get_or_init(measure_uninterrupted)
}

fn measure_uninterrupted() -> ((f64, f64), (f64, f64)) {
    let runs: Vec<_> = (1..=3)
        .map(|seed| run_builtin("pacom", Strategy::Combined, seed))
        .collect();
    let spread = |f: fn(&server::runner::MissionResult) -> f64| {
        let v: Vec<f64> = runs.iter().map(f).collect();
        let (lo, hi) = v
            .iter()
            .fold((1.0_f64, 0.0_f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
        (hi - lo).max(0.01)
    };
    (
        (runs[0].laser_coverage, runs[0].camera_coverage),
        (spread(|r| r.laser_coverage), spread(|r| r.camera_coverage)),
    )
}

fn assert_within_spread(what: &str, (laser, camera): (f64, f64)) {
    let ((l1, c1), (dl, dc)) = uninterrupted();
    assert!(
        (laser - l1).abs() <= dl,
        "{what}: laser coverage {laser:.3} against {l1:.3} uninterrupted (spread {dl:.3})"
    );
    assert!(
        (camera - c1).abs() <= dc,
        "{what}: camera coverage {camera:.3} against {c1:.3} uninterrupted (spread {dc:.3})"
    );
}

/// Waits until `dir` holds a saved mission at least `t_s` into the mission.
fn wait_for_save(dir: &Path, t_s: f64) -> listing::SavedEntry {
    let deadline = Instant::now() + PATIENCE;
    loop {
        if let Some(e) = listing::list(dir).into_iter().find(|e| e.saved_at_s >= t_s) {
            return e;
        }
        assert!(
            Instant::now() < deadline,
            "no save past {t_s} s in {}",
            dir.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_server_killed_mid_mission_is_continued_after_a_restart_to_the_same_coverage() {
    use std::io::{BufRead, BufReader};
    let dir = temp_dir("continue-kill");
    // 20x: pacom's 400 s mission takes 20 s, a save every 30 s of it every 1.5 s.
    let mut child = Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--speed",
            "20x",
            "--no-record",
        ])
        .args(["--no-foxglove", "--state-dir", dir.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the server");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    assert!(first.starts_with("listening on"), "{first:?}");
    let before = wait_for_save(&dir, 120.0);
    // A crash: no stop, no save at shutdown.
    let killed = Command::new("kill")
        .args(["-KILL", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(start.elapsed() < PATIENCE);
        std::thread::sleep(Duration::from_millis(20));
    }
    let saved = listing::list(&dir);
    assert_eq!(saved.len(), 1, "{saved:?}");
    assert!(
        !saved[0].finished && saved[0].reason == "periodic",
        "{saved:?}"
    );
    assert!(saved[0].saved_at_s >= before.saved_at_s);
    assert!(
        saved[0].saved_at_s < 380.0,
        "killed before the end: {saved:?}"
    );

    // The restarted server, on the same directory.
    let mut cfg = crate::server::config(Speed::Max);
    cfg.state_dir = Some(dir.clone());
    let mut server = server::serve::Server::start(cfg, None).unwrap();
    let (code, listed, _) = crate::server::call(&server, "GET", "/api/saved", None).await;
    assert_eq!(code, 200, "{listed}");
    assert_eq!(
        listed["saved"][0]["name"],
        saved[0].name.as_str(),
        "{listed}"
    );
    // A name that is not one of its own is refused.
    let (code, body, _) = crate::server::call(
        &server,
        "POST",
        "/api/mission/continue",
        Some(r#"{"name": "../etc"}"#),
    )
    .await;
    assert_eq!(code, 404, "{body}");
    let (code, status, _) =
        crate::server::call(&server, "POST", "/api/mission/continue", None).await;
    assert_eq!(code, 200, "{status}");
    let t0 = status["figures"]["sim_time_s"].as_f64().unwrap();
    assert!((t0 - saved[0].saved_at_s).abs() < 0.1, "{status}");
    assert_eq!(status["world"], "pacom");
    // A second continue while it runs: refused.
    let (code, _, _) = crate::server::call(&server, "POST", "/api/mission/continue", None).await;
    assert_eq!(code, 409);
    let end = until(&server, |s| {
        s["state"] == "complete" || s["state"] == "stalled"
    })
    .await;
    assert_eq!(end["state"], "complete", "{end}");
    let f = &end["figures"];
    assert_within_spread(
        "continued after a kill",
        (
            f["laser_coverage"].as_f64().unwrap(),
            f["camera_coverage"].as_f64().unwrap(),
        ),
    );
    // Its last save says it is over: nothing left to offer.
    let deadline = Instant::now() + PATIENCE;
    while !listing::list(&dir).first().is_some_and(|e| e.finished) {
        assert!(Instant::now() < deadline, "{:?}", listing::list(&dir));
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let (code, _, _) = crate::server::call(&server, "POST", "/api/mission/continue", None).await;
    assert_eq!(code, 404);
    let (_, listed, _) = crate::server::call(&server, "GET", "/api/saved", None).await;
    assert!(
        listed["saves"]["written"].as_u64().unwrap() >= 1,
        "the last save: {listed}"
    );
    assert_eq!(listed["saves"]["failed"], 0, "{listed}");
    server.stop();
}

async fn until(server: &server::serve::Server, done: impl Fn(&Value) -> bool) -> Value {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let (_, status, _) = crate::server::call(server, "GET", "/api/mission", None).await;
        if done(&status) {
            return status;
        }
        assert!(Instant::now() < deadline, "timed out: {status}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[test]
fn run_resume_continues_a_saved_run_to_the_same_coverage() {
    let dir = temp_dir("continue-run").join("pacom-120");
    let d = dir.to_str().unwrap();
    let o = mission_control(&[
        "run",
        "--world",
        "pacom",
        "--max-sim-time",
        "120",
        "--save-state",
        d,
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let out = dir.with_extension("json");
    let o = mission_control(&["run", "--resume", d, "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let result: Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(result["outcome"], "complete", "{result}");
    assert!(result["sim_time_s"].as_f64().unwrap() > 120.0);
    assert_within_spread(
        "run --resume",
        (
            result["laser_coverage"].as_f64().unwrap(),
            result["camera_coverage"].as_f64().unwrap(),
        ),
    );
    // A cut-off state: a usage error naming the file.
    std::fs::write(dir.join("state.json"), b"{\"format\": ").unwrap();
    let o = mission_control(&["run", "--resume", d]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr_of(&o));
    assert!(stderr_of(&o).contains("state.json"), "{}", stderr_of(&o));
}

#[tokio::test]
async fn the_page_continues_a_saved_mission() {
    if !has_chromium("the_page_continues_a_saved_mission") {
        return;
    }
    let state_dir = temp_dir("continue-page");
    saved_pacom(&state_dir);
    let (server, base) = start_server_with(&["--state-dir", state_dir.to_str().unwrap()]);
    let profile = temp_dir("chromium-continue");
    let (_chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), Some((1400, 900))).await;
    let s = session.as_str();
    wait_for(
        &mut cdp,
        s,
        "the continue button offered",
        r##"(() => { const b = document.getElementById("continue");
             return !!b && !b.hidden && b.title.includes("pacom-150") && document.body.dataset.connection === "live"; })()"##,
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    screenshot(&mut cdp, s, "continue.png", "docs/operator").await;
    cdp.evaluate(s, r##"document.getElementById("continue").click(); true"##)
        .await
        .expect("click");
    // The mission goes on from 150 s and finishes; the button is gone meanwhile.
    let end = wait_for(
        &mut cdp,
        s,
        "the continued mission complete",
        r##"(async () => { const m = await (await fetch("/api/mission", { cache: "no-store" })).json();
             return { state: m.state, t: m.figures.sim_time_s, hidden: document.getElementById("continue").hidden }; })()"##,
        PATIENCE,
        |v| v["state"] == "complete",
        &server,
    )
    .await;
    assert!(end["t"].as_f64().unwrap() > 150.0, "{end}");
    wait_for(
        &mut cdp,
        s,
        "no button once the saved mission is finished",
        r##"document.getElementById("continue").hidden"##,
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    screenshot(&mut cdp, s, "continued.png", "docs/operator").await;
}
