//! Send the robot somewhere and bring it home from the page, in headless Chromium: the test
//! presses "Send robot", clicks and drags on the map with the mouse (DevTools input events,
//! so the page sees real pointer events), sees a goal outside the map refused with its
//! reason, checks through `/api/mission` that the robot stopped there, presses "Return
//! home" and checks it got home; screenshots in target/e2e-artifacts/ (and, with
//! `UPDATE_SCREENSHOTS=1`, in docs/operator/ for docs/operator.md).

use std::time::Duration;

use serde_json::{json, Value};

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_server, wait_for, KillOnDrop,
};
use crate::cdp::Cdp;
use crate::support::{temp_dir, PATIENCE};

/// pacom.json's start pose: home.
const HOME: (f64, f64) = (2.0, 2.0);

/// A press at (`x`, `y`) (CSS pixels), a drag to (`to_x`, `to_y`) and a release.
pub(crate) async fn mouse_drag(
    cdp: &mut Cdp,
    s: &str,
    (x, y): (f64, f64),
    (to_x, to_y): (f64, f64),
) {
    let event = |kind: &str, x: f64, y: f64, buttons: u32| json!({ "type": kind, "x": x, "y": y, "button": "left", "buttons": buttons, "clickCount": 1 });
    let steps = [
        event("mousePressed", x, y, 1),
        event("mouseMoved", (x + to_x) / 2.0, (y + to_y) / 2.0, 1),
        event("mouseMoved", to_x, to_y, 1),
        event("mouseReleased", to_x, to_y, 0),
    ];
    for step in steps {
        cdp.call(Some(s), "Input.dispatchMouseEvent", step)
            .await
            .expect("Input.dispatchMouseEvent");
    }
}

async fn eval(cdp: &mut Cdp, s: &str, expression: &str) -> Value {
    cdp.evaluate(s, expression)
        .await
        .unwrap_or_else(|e| panic!("{expression}: {e}"))
}

pub(crate) async fn click(cdp: &mut Cdp, s: &str, server: &KillOnDrop, id: &str) {
    let expression = format!(
        r##"(() => {{ const b = document.getElementById("{id}");
             if (!b || b.disabled) return false; b.click(); return true; }})()"##
    );
    wait_for(
        cdp,
        s,
        &format!("clicking #{id}"),
        &expression,
        PATIENCE,
        |v| v == &Value::Bool(true),
        server,
    )
    .await;
}

/// Where (`x`, `y`) in the map is on the screen, if the map canvas itself is there (no
/// panel over it).
pub(crate) async fn on_screen(cdp: &mut Cdp, s: &str, (x, y): (f64, f64)) -> Option<(f64, f64)> {
    let v = eval(
        cdp,
        s,
        &format!(
            r##"(() => {{ const m = window.missionControl.map; const [sx, sy] = m.toScreen({x}, {y});
                 const r = m.canvas.getBoundingClientRect(); const px = r.left + sx, py = r.top + sy;
                 return document.elementFromPoint(px, py) === m.canvas ? [px, py] : null; }})()"##
        ),
    )
    .await;
    Some((v[0].as_f64()?, v[1].as_f64()?))
}

pub(crate) async fn status(cdp: &mut Cdp, s: &str) -> Value {
    eval(
        cdp,
        s,
        r##"(async () => (await fetch("/api/mission", { cache: "no-store" })).json())()"##,
    )
    .await
}

fn distance(pose: &Value, (x, y): (f64, f64)) -> f64 {
    let px = pose["x"].as_f64().unwrap_or(f64::NAN);
    let py = pose["y"].as_f64().unwrap_or(f64::NAN);
    (px - x).hypot(py - y)
}

#[tokio::test]
async fn the_page_sends_the_robot_by_clicking_and_brings_it_home() {
    if !has_chromium("the_page_sends_the_robot_by_clicking_and_brings_it_home") {
        return;
    }
    let (server, base) = start_server();
    let profile = temp_dir("chromium-operator");
    let (chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), None).await;
    let s = session.as_str();
    wait_for(
        &mut cdp,
        s,
        "the stream going live and the world list loaded",
        r##"!!document.body && document.body.dataset.connection === "live" && !!document.querySelector('#world option[value="pacom"]')
           && !!document.querySelector("#strategy").value"##,
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    // 10x: slow enough to click on the way, fast enough to be short.
    eval(&mut cdp, s, r##"document.querySelector("#speed").value = "10"; document.querySelector("#world").value = "pacom"; true"##).await;
    click(&mut cdp, s, &server, "start").await;
    // Once the robot has driven off and mapped some, its own trail holds goals it can reach.
    let trail = wait_for(
        &mut cdp,
        s,
        "the robot 2.5 m from home",
        r##"(() => { const m = window.missionControl.map; const p = m.pose;
             if (!p || Math.hypot(p.x - 2, p.y - 2) < 2.5) return null; return m.trail; })()"##,
        PATIENCE,
        |v| v.is_array(),
        &server,
    )
    .await;

    // Outside the map: refused, and the page says why.
    let outside = eval(
        &mut cdp,
        s,
        r##"(() => { const m = window.missionControl.map; const r = m.canvas.getBoundingClientRect();
             for (const [fx, fy] of [[0.97, 0.5], [0.5, 0.97], [0.97, 0.9], [0.6, 0.95]]) {
               const px = r.left + fx * r.width, py = r.top + fy * r.height;
               const [x, y] = m.toWorld(px - r.left, py - r.top); const g = m.geom;
               const inside = g && x >= g.ox && y >= g.oy && x <= g.ox + g.width * g.res && y <= g.oy + g.height * g.res;
               if (!inside && document.elementFromPoint(px, py) === m.canvas) return [px, py]; }
             return null; })()"##,
    )
    .await;
    if let (Some(px), Some(py)) = (outside[0].as_f64(), outside[1].as_f64()) {
        click(&mut cdp, s, &server, "goto-mode").await;
        mouse_drag(&mut cdp, s, (px, py), (px, py)).await;
        wait_for(
            &mut cdp,
            s,
            "the refusal shown",
            r##"document.querySelector("#goto-status").textContent"##,
            PATIENCE,
            |v| {
                v.as_str().is_some_and(|t| {
                    t.starts_with("refused: the goal (") && t.contains("outside the map")
                })
            },
            &server,
        )
        .await;
    }

    // Send the robot to a point of its trail 1 m or more from it and from home, facing +x
    // (a drag to the right); a point too close to a wall is refused with its reason and
    // the next one is tried.
    let robot = status(&mut cdp, s).await["pose"].clone();
    let mut points: Vec<(f64, f64)> = trail
        .as_array()
        .map(|t| {
            t.iter()
                .filter_map(|p| Some((p[0].as_f64()?, p[1].as_f64()?)))
                .collect()
        })
        .unwrap_or_default();
    // The farthest from the robot first: a drive long enough to watch (and to photograph).
    points.sort_by(|a, b| distance(&robot, *b).total_cmp(&distance(&robot, *a)));
    // Candidates 0.5 m apart: a refused one's neighbours would be refused too.
    let mut spread: Vec<(f64, f64)> = Vec::new();
    for p in points {
        let xy = json!({"x": p.0, "y": p.1});
        if spread.iter().all(|&q| distance(&xy, q) >= 0.5) {
            spread.push(p);
        }
    }
    let mut goal = None;
    for &p in spread.iter().take(12) {
        if distance(&robot, p) < 1.0 || distance(&json!({"x": HOME.0, "y": HOME.1}), p) < 1.0 {
            continue;
        }
        let Some((px, py)) = on_screen(&mut cdp, s, p).await else {
            continue;
        };
        click(&mut cdp, s, &server, "goto-mode").await;
        mouse_drag(&mut cdp, s, (px, py), (px + 40.0, py)).await;
        let answer = wait_for(
            &mut cdp,
            s,
            "the goal's answer",
            r##"document.querySelector("#goto-status").dataset.kind"##,
            PATIENCE,
            |v| v == "ok" || v == "refused",
            &server,
        )
        .await;
        if answer == "ok" {
            // Where the page put it (the click's pixel, in metres).
            goal = Some(p);
            break;
        }
    }
    let goal = goal.expect("a point of the trail accepted as a goal");
    let driving = status(&mut cdp, s).await;
    assert_eq!(driving["operator_goal"]["kind"], "point", "{driving}");
    let sent_to = (
        driving["operator_goal"]["x"].as_f64().unwrap_or(f64::NAN),
        driving["operator_goal"]["y"].as_f64().unwrap_or(f64::NAN),
    );
    assert!(
        distance(&json!({"x": goal.0, "y": goal.1}), sent_to) < 0.1,
        "{driving}"
    );
    let theta = driving["operator_goal"]["theta"]
        .as_f64()
        .unwrap_or(f64::NAN);
    assert!(
        theta.abs() < 0.1,
        "a drag to the right is heading 0: {theta}"
    );
    screenshot(&mut cdp, s, "goto-driving.png", "docs/operator").await;
    wait_for(
        &mut cdp,
        s,
        "the robot at the goal",
        r##"(async () => (await (await fetch("/api/mission", { cache: "no-store" })).json()).operator_goal?.status)()"##,
        PATIENCE,
        |v| v == "reached",
        &server,
    )
    .await;
    let there = status(&mut cdp, s).await;
    assert_eq!(there["state"], "operator_goal", "{there}");
    let off_m = distance(&there["pose"], sent_to);
    assert!(off_m < 0.2, "stopped {off_m} m from the goal: {there}");
    let events = eval(
        &mut cdp,
        s,
        r##"document.querySelector("#events-list").textContent"##,
    )
    .await;
    assert!(
        events
            .as_str()
            .is_some_and(|t| t.contains("operator: go to")),
        "the operator's command in the events: {events}"
    );

    // Return home from the page.
    click(&mut cdp, s, &server, "return-home").await;
    wait_for(
        &mut cdp,
        s,
        "the robot home",
        r##"(async () => { const m = await (await fetch("/api/mission", { cache: "no-store" })).json();
             return m.operator_goal && m.operator_goal.kind === "home" ? m.operator_goal.status : null; })()"##,
        PATIENCE,
        |v| v == "reached",
        &server,
    )
    .await;
    let home = status(&mut cdp, s).await;
    let home_m = distance(&home["pose"], HOME);
    assert!(home_m < 0.2, "ended {home_m} m from home: {home}");
    screenshot(&mut cdp, s, "goto-home.png", "docs/operator").await;

    // Resume exploration from the page.
    click(&mut cdp, s, &server, "explore").await;
    wait_for(
        &mut cdp,
        s,
        "exploring again",
        r##"document.querySelector("#state").dataset.state"##,
        PATIENCE,
        |v| v != "operator_goal",
        &server,
    )
    .await;
    let errors = eval(&mut cdp, s, "window.__pageErrors").await;
    assert_eq!(errors, json!([]), "the page reported errors");
    let _ = cdp.call(None, "Browser.close", json!({})).await;
    tokio::time::sleep(Duration::from_millis(200)).await;
    drop(chromium);
    drop(server);
    let _ = std::fs::remove_dir_all(&profile);
}
