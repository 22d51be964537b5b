//! The operator's page in a real browser: the server binary serves it, headless Chromium
//! loads it over the DevTools protocol, the test presses Start and watches the mission come
//! in through the page (connection live, camera coverage rising, the map drawn), then keeps
//! a screenshot in target/e2e-artifacts/browser.png for people to look at.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use base64::Engine as _;
use serde_json::{json, Value};

use crate::cdp::Cdp;
use crate::support::temp_dir;

pub(crate) const CHROMIUM: &str = "/usr/bin/chromium";

/// Kills its child on drop, so that a failed expectation leaves no server or browser behind.
pub(crate) struct KillOnDrop {
    name: &'static str,
    pub(crate) child: Child,
    /// What the child wrote on stderr, for failure messages.
    stderr: Arc<Mutex<String>>,
}

impl KillOnDrop {
    fn stderr_tail(&self) -> String {
        let s = self.stderr.lock().map(|s| s.clone()).unwrap_or_default();
        let start = s.len().saturating_sub(3000);
        let start = (start..s.len())
            .find(|&i| s.is_char_boundary(i))
            .unwrap_or(s.len());
        format!("{} stderr (tail):\n{}", self.name, &s[start..])
    }
}

impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Collects a pipe into `sink` on a thread, sending each line to `lines` as well.
fn drain<R: Read + Send + 'static>(
    pipe: R,
    sink: Arc<Mutex<String>>,
    lines: Option<mpsc::Sender<String>>,
) {
    std::thread::spawn(move || {
        for line in BufReader::new(pipe).lines() {
            let Ok(line) = line else { break };
            if let Ok(mut s) = sink.lock() {
                s.push_str(&line);
                s.push('\n');
            }
            if let Some(tx) = &lines {
                let _ = tx.send(line);
            }
        }
    });
}

/// Waits for the first line that starts with `prefix` (after trimming) and returns the rest.
fn wait_line(rx: &mpsc::Receiver<String>, prefix: &str, timeout: Duration) -> Option<String> {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.checked_duration_since(Instant::now())?;
        let line = rx.recv_timeout(left).ok()?;
        if let Some(rest) = line.trim().strip_prefix(prefix) {
            return Some(rest.trim().to_string());
        }
    }
}

/// `mission-control serve` on a free loopback port; returns the guard and the base URL.
pub(crate) fn start_server() -> (KillOnDrop, String) {
    start_server_with(&["--no-save"])
}

/// [`start_server`] with `extra` arguments (`--state-dir DIR` or `--no-save`).
pub(crate) fn start_server_with(extra: &[&str]) -> (KillOnDrop, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_mission-control"))
        // --idle: no mission at launch, so the page starts from `idle` and Start is the
        // test's own mission; max speed keeps it short.
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--speed",
            "max",
            "--idle",
            "--no-record",
        ])
        .args(extra)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start mission-control serve");
    let (tx, rx) = mpsc::channel();
    let out = Arc::new(Mutex::new(String::new()));
    let err = Arc::new(Mutex::new(String::new()));
    drain(child.stdout.take().expect("server stdout"), out, Some(tx));
    drain(
        child.stderr.take().expect("server stderr"),
        err.clone(),
        None,
    );
    let guard = KillOnDrop {
        name: "server",
        child,
        stderr: err,
    };
    let url = wait_line(&rx, "listening on ", crate::support::PATIENCE).unwrap_or_else(|| {
        panic!(
            "the server printed no `listening on` line\n{}",
            guard.stderr_tail()
        )
    });
    assert!(
        url.starts_with("http://127.0.0.1:"),
        "unexpected address line: {url}"
    );
    (guard, url)
}

/// Headless Chromium with its own profile; returns the guard and the DevTools WebSocket URL.
pub(crate) fn start_chromium(profile: &Path) -> (KillOnDrop, String) {
    let mut child = Command::new(CHROMIUM)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            &format!("--user-data-dir={}", profile.display()),
            "--remote-debugging-port=0",
            "--window-size=1280,800",
            "about:blank",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start chromium");
    let (tx, rx) = mpsc::channel();
    let err = Arc::new(Mutex::new(String::new()));
    drain(
        child.stderr.take().expect("chromium stderr"),
        err.clone(),
        Some(tx),
    );
    let guard = KillOnDrop {
        name: "chromium",
        child,
        stderr: err,
    };
    // Chromium prints the line once its DevTools server listens on the port it picked.
    let ws = wait_line(&rx, "DevTools listening on ", crate::support::PATIENCE)
        .unwrap_or_else(|| panic!("chromium printed no DevTools URL\n{}", guard.stderr_tail()));
    (guard, ws)
}

/// Opens `url` in a new page of the browser, with the page-error hook installed and, if given,
/// a `(width, height)` window in CSS pixels; returns the session.
pub(crate) async fn open_page(cdp: &mut Cdp, url: &str, window: Option<(u32, u32)>) -> String {
    let target = cdp
        .call(None, "Target.createTarget", json!({ "url": "about:blank" }))
        .await
        .expect("Target.createTarget")["targetId"]
        .as_str()
        .expect("a targetId")
        .to_string();
    let attached = cdp
        .call(
            None,
            "Target.attachToTarget",
            json!({ "targetId": target, "flatten": true }),
        )
        .await
        .expect("Target.attachToTarget");
    let session = attached["sessionId"]
        .as_str()
        .expect("a sessionId")
        .to_string();
    let s = Some(session.as_str());
    cdp.call(s, "Page.enable", json!({}))
        .await
        .expect("Page.enable");
    if let Some((width, height)) = window {
        cdp.call(
            s,
            "Emulation.setDeviceMetricsOverride",
            json!({ "width": width, "height": height, "deviceScaleFactor": 1, "mobile": false }),
        )
        .await
        .expect("window size");
    }
    cdp.call(
        s,
        "Page.addScriptToEvaluateOnNewDocument",
        json!({ "source": ERROR_HOOK }),
    )
    .await
    .expect("install the error hook");
    let nav = cdp
        .call(s, "Page.navigate", json!({ "url": url }))
        .await
        .expect("Page.navigate");
    assert!(nav.get("errorText").is_none(), "navigating to {url}: {nav}");
    session
}

/// Starts a mission on `world` at `speed` (the page's speed choice: `"1"`, `"10"`, `"max"`)
/// with the page's own Start button, once the page offers the world and Start is enabled.
pub(crate) async fn start_from_page(
    cdp: &mut Cdp,
    session: &str,
    server: &KillOnDrop,
    world: &str,
    speed: &str,
) {
    let expression = format!(
        r##"(() => {{ const b = document.querySelector("#start");
             const w = document.querySelector("#world");
             if (!b || b.disabled || ![...w.options].some((o) => o.value === "{world}")) return false;
             w.value = "{world}"; document.querySelector("#speed").value = "{speed}";
             b.click(); return true; }})()"##
    );
    wait_for(
        cdp,
        session,
        &format!("starting a {world} mission at speed {speed}"),
        &expression,
        crate::support::PATIENCE,
        |v| v == &Value::Bool(true),
        server,
    )
    .await;
}

/// Polls `expression` until `done` accepts its value; the last value is in the panic message.
pub(crate) async fn wait_for(
    cdp: &mut Cdp,
    session: &str,
    what: &str,
    expression: &str,
    timeout: Duration,
    mut done: impl FnMut(&Value) -> bool,
    server: &KillOnDrop,
) -> Value {
    let deadline = Instant::now() + timeout;
    let mut last = Value::Null;
    while Instant::now() < deadline {
        last = cdp
            .evaluate(session, expression)
            .await
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        if done(&last) {
            return last;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    panic!(
        "{what}: not within {timeout:?}; last seen {last}\n{}",
        server.stderr_tail()
    );
}

/// "42.3 %" as 42.3; "—" (no figure yet) as None.
fn percent(text: &Value) -> Option<f64> {
    text.as_str()?
        .trim()
        .trim_end_matches('%')
        .trim()
        .parse()
        .ok()
}

// What the page records of its own failures: uncaught errors, rejected promises and
// console.error (where the page reports the messages it had to skip). Installed before the
// page's scripts run.
pub(crate) const ERROR_HOOK: &str = r#"
window.__pageErrors = [];
addEventListener("error", (e) => window.__pageErrors.push("error: " + e.message));
addEventListener("unhandledrejection", (e) => window.__pageErrors.push("rejection: " + e.reason));
{
  const orig = console.error.bind(console);
  console.error = (...args) => { window.__pageErrors.push("console.error: " + args.map(String).join(" ")); orig(...args); };
}
"#;

const STATUS: &str = r##"JSON.stringify({
  connection: document.body ? document.body.dataset.connection : null,
  mapDrawn: document.body ? document.body.dataset.mapDrawn : null,
  state: (document.querySelector("#state") || { dataset: {} }).dataset.state,
  camera: (document.querySelector("#camera-coverage") || {}).textContent,
})"##;

/// A screenshot of the page as `name` in target/e2e-artifacts, and in `docs_dir` (relative to
/// the repository) too when `UPDATE_SCREENSHOTS` is set: the docs' pictures are the tests'.
pub(crate) async fn screenshot(cdp: &mut Cdp, s: &str, name: &str, docs_dir: &str) {
    let shot = cdp
        .call(
            Some(s),
            "Page.captureScreenshot",
            json!({ "format": "png" }),
        )
        .await
        .expect("Page.captureScreenshot");
    let png = base64::engine::general_purpose::STANDARD
        .decode(shot["data"].as_str().expect("screenshot data"))
        .expect("base64");
    assert!(
        png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 8 * 1024,
        "{name}"
    );
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let mut dirs = vec![root.join("target/e2e-artifacts")];
    if std::env::var_os("UPDATE_SCREENSHOTS").is_some() {
        dirs.push(root.join(docs_dir));
    }
    for dir in dirs {
        std::fs::create_dir_all(&dir).expect("create the screenshot folder");
        std::fs::write(dir.join(name), &png).expect("write the screenshot");
    }
}

/// Whether headless Chromium is installed; without it `test` is skipped, and under CI fails.
pub(crate) fn has_chromium(test: &str) -> bool {
    if Path::new(CHROMIUM).exists() {
        return true;
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "{CHROMIUM} is missing: run scripts/setup.sh (it installs Debian's chromium)"
    );
    eprintln!("SKIPPED {test}: no {CHROMIUM} (scripts/setup.sh installs it)");
    false
}

pub(crate) fn status(v: &Value) -> Value {
    v.as_str()
        .and_then(|s| serde_json::from_str(s).ok())
        .unwrap_or(Value::Null)
}

#[tokio::test]
async fn the_page_shows_a_mission_started_from_it() {
    if !has_chromium("the_page_shows_a_mission_started_from_it") {
        return;
    }
    let (server, base) = start_server();
    let profile = temp_dir("chromium-profile");
    let (mut chromium, devtools) = start_chromium(&profile);

    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let targets = cdp
        .call(None, "Target.getTargets", json!({}))
        .await
        .expect("Target.getTargets");
    let page = targets["targetInfos"]
        .as_array()
        .and_then(|t| t.iter().find(|t| t["type"] == "page"))
        .and_then(|t| t["targetId"].as_str())
        .map(str::to_string);
    let target_id = match page {
        Some(id) => id,
        None => cdp
            .call(None, "Target.createTarget", json!({ "url": "about:blank" }))
            .await
            .expect("Target.createTarget")["targetId"]
            .as_str()
            .expect("createTarget gives a targetId")
            .to_string(),
    };
    let attached = cdp
        .call(
            None,
            "Target.attachToTarget",
            json!({ "targetId": target_id, "flatten": true }),
        )
        .await
        .expect("Target.attachToTarget");
    let session = attached["sessionId"]
        .as_str()
        .expect("attachToTarget gives a sessionId")
        .to_string();
    let s = session.as_str();

    cdp.call(Some(s), "Page.enable", json!({}))
        .await
        .expect("Page.enable");
    cdp.call(
        Some(s),
        "Page.addScriptToEvaluateOnNewDocument",
        json!({ "source": ERROR_HOOK }),
    )
    .await
    .expect("install the error hook");
    let nav = cdp
        .call(
            Some(s),
            "Page.navigate",
            json!({ "url": format!("{base}/") }),
        )
        .await
        .expect("Page.navigate");
    assert!(
        nav.get("errorText").is_none(),
        "navigating to {base}/: {nav}"
    );

    wait_for(
        &mut cdp,
        s,
        "the page's stream going live",
        STATUS,
        crate::support::PATIENCE,
        |v| status(v)["connection"] == "live",
        &server,
    )
    .await;

    // The strategies and the candidates' ring colours are the server's: the engine's
    // presets, the PNG snapshots' colours (in the legend as the page draws them).
    let css = |c: renderer::Rgba| {
        let [r, g, b, _] = c.0;
        format!("rgb({r}, {g}, {b})")
    };
    let want = json!({
        "strategies": engine::Strategy::PRESETS.map(|s| s.name()),
        "selected": "combined",
        "vision": css(server::snapshot::scene::VISION),
        "frontier": css(server::snapshot::scene::FRONTIER_GOAL),
    });
    let got = wait_for(
        &mut cdp,
        s,
        "the page taking the server's presets and palette",
        r##"JSON.stringify({
              strategies: [...document.querySelectorAll("#strategy option")].map((o) => o.value),
              selected: document.querySelector("#strategy").value,
              vision: getComputedStyle(document.querySelector('[data-dominant="vision"]')).borderTopColor,
              frontier: getComputedStyle(document.querySelector('[data-dominant="frontier"]')).borderTopColor,
            })"##,
        crate::support::PATIENCE,
        |v| status(v) == want,
        &server,
    )
    .await;
    eprintln!("page config: {}", status(&got));

    // Start is enabled once the page knows the mission is idle.
    wait_for(
        &mut cdp,
        s,
        "clicking Start",
        r##"(() => { const b = document.querySelector("#start");
                    if (!b || b.disabled) return false; b.click(); return true; })()"##,
        crate::support::PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;

    // The camera coverage must be above 5 % and have risen since an earlier read: a figure
    // that moves, not a stale one. Reads are 100 ms apart; even at max speed a mission
    // sends several figures on its way.
    let mut lowest: Option<f64> = None;
    let last = wait_for(
        &mut cdp,
        s,
        "camera coverage rising above 5 % with the map drawn",
        STATUS,
        crate::support::PATIENCE,
        |v| {
            let st = status(v);
            let Some(c) = percent(&st["camera"]) else {
                return false;
            };
            let rose = lowest.is_some_and(|low| c > low);
            lowest = Some(lowest.map_or(c, |low| low.min(c)));
            rose && c > 5.0 && st["mapDrawn"] == "1"
        },
        &server,
    )
    .await;
    eprintln!("page status when done: {}", status(&last));

    // The page's PNG download is a real snapshot of the live map: a PNG of the width asked for.
    let png_link = cdp
        .evaluate(
            s,
            r##"(async () => { const a = document.querySelector("#download-png");
                 const r = await fetch(a.href); const img = await createImageBitmap(await r.blob());
                 return [r.status, r.headers.get("content-type"), img.width, img.height]; })()"##,
        )
        .await
        .expect("fetch the page's PNG link");
    assert_eq!(png_link[0], 200, "{png_link}");
    assert_eq!(png_link[1], "image/png", "{png_link}");
    assert_eq!(png_link[2], 2048, "{png_link}");
    assert!(png_link[3].as_u64().is_some_and(|h| h > 100), "{png_link}");

    // The page's E-STOP button holds the mission until its Release button is pressed;
    // released, the mission waits paused for the operator.
    for (what, expression) in [
        (
            "clicking E-STOP and seeing the mission held",
            r##"(() => { const b = document.querySelector("#estop");
                 if (!b.disabled) b.click();
                 // At max speed the mission may be over already; the stop holds all the same.
                 const st = document.querySelector("#state").dataset.state;
                 return ["estopped", "complete", "stalled"].includes(st)
                   && document.body.dataset.estop === "true"
                   && !document.querySelector("#release").hidden; })()"##,
        ),
        (
            "clicking Release and seeing the mission paused",
            r##"(() => { const b = document.querySelector("#release");
                 if (!b.hidden && !b.disabled) b.click();
                 const st = document.querySelector("#state").dataset.state;
                 return ["paused", "complete", "stalled"].includes(st)
                   && document.body.dataset.estop === "false"
                   && document.querySelector("#release").hidden
                   && !document.querySelector("#estop").disabled; })()"##,
        ),
    ] {
        wait_for(
            &mut cdp,
            s,
            what,
            expression,
            crate::support::PATIENCE,
            |v| v == &Value::Bool(true),
            &server,
        )
        .await;
    }

    let shot = cdp
        .call(
            Some(s),
            "Page.captureScreenshot",
            json!({ "format": "png" }),
        )
        .await
        .expect("Page.captureScreenshot");
    let png = base64::engine::general_purpose::STANDARD
        .decode(shot["data"].as_str().expect("screenshot data"))
        .expect("screenshot is base64");
    let dir = PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../target/e2e-artifacts"
    ));
    std::fs::create_dir_all(&dir).expect("create target/e2e-artifacts");
    let path = dir.join("browser.png");
    std::fs::write(&path, &png).expect("write the screenshot");
    assert!(
        png.starts_with(b"\x89PNG\r\n\x1a\n"),
        "the screenshot is not a PNG"
    );
    // A blank or failed page compresses to almost nothing; the map and panels do not.
    assert!(
        png.len() > 8 * 1024,
        "screenshot {} is only {} bytes",
        path.display(),
        png.len()
    );

    let errors = cdp
        .evaluate(s, "window.__pageErrors")
        .await
        .expect("read the page's errors");
    assert_eq!(
        errors,
        json!([]),
        "the page reported errors (screenshot: {})",
        path.display()
    );

    // The browser may close the socket before it answers: the guard kills it either way.
    let _ = cdp.call(None, "Browser.close", json!({})).await;
    let deadline = Instant::now() + Duration::from_secs(5);
    while Instant::now() < deadline {
        if matches!(chromium.child.try_wait(), Ok(Some(_))) {
            break;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    drop(chromium);
    drop(server);
    let _ = std::fs::remove_dir_all(&profile);
}
