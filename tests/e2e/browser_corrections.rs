//! The operator's corrections on the page in headless Chromium: a pacom mission started
//! from the page and paused; an object deleted, one confirmed and relabelled with its row's
//! buttons; the start room named, merged with the corridor and the corridor split with the
//! Rooms panel's map tools (mouse events on the canvas); each checked on the page (lists,
//! events as the operator's) and through the API. The screenshot goes to
//! target/e2e-artifacts/operator-corrections.png, and to docs/images (docs/operator.md) when
//! UPDATE_SCREENSHOTS=1.

use std::time::Duration;

use serde_json::{json, Value};

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_from_page, start_server, status,
    wait_for,
};
use crate::cdp::Cdp;
use crate::support::{temp_dir, PATIENCE};

/// Page-side helpers: the export's room id at a point (its base64 labels), and a world
/// point's position in the window.
const HELPERS: &str = r##"
window.__roomAt = (map, x, y) => {
  const g = map.grid; const res = g.resolution_m;
  const i = Math.floor((x - g.origin_m[0]) / res), j = Math.floor((y - g.origin_m[1]) / res);
  if (i < 0 || j < 0 || i >= g.width || j >= g.height) return 0;
  const b = atob(map.rooms.labels); const k = 2 * (j * g.width + i);
  return b.charCodeAt(k) | (b.charCodeAt(k + 1) << 8);
};
window.__apiMap = async () => (await fetch("/api/map")).json();
window.__onScreen = (x, y) => {
  const m = window.missionControl.map; const r = m.canvas.getBoundingClientRect();
  const [sx, sy] = m.toScreen(x, y); return [r.left + sx, r.top + sy];
};
true
"##;

async fn mouse(cdp: &mut Cdp, s: &str, kind: &str, x: f64, y: f64) {
    cdp.call(
        Some(s),
        "Input.dispatchMouseEvent",
        json!({ "type": kind, "x": x, "y": y, "button": "left", "buttons": if kind == "mousePressed" { 1 } else { 0 }, "clickCount": 1 }),
    )
    .await
    .unwrap_or_else(|e| panic!("{kind} at ({x}, {y}): {e}"));
}

/// A click on the map at the world point (x, y).
async fn click_at(cdp: &mut Cdp, s: &str, x: f64, y: f64) {
    let p = cdp
        .evaluate(s, &format!("window.__onScreen({x}, {y})"))
        .await
        .expect("the point on screen");
    let (px, py) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
    mouse(cdp, s, "mouseMoved", px, py).await;
    mouse(cdp, s, "mousePressed", px, py).await;
    mouse(cdp, s, "mouseReleased", px, py).await;
}

#[tokio::test]
async fn the_operator_corrects_objects_and_rooms_on_the_page() {
    if !has_chromium("the_operator_corrects_objects_and_rooms_on_the_page") {
        return;
    }
    let (server, base) = start_server();
    let profile = temp_dir("chromium-corrections");
    let (chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), Some((1280, 1000))).await;
    let s = session.as_str();
    let ok = |v: &Value| v == &Value::Bool(true);
    cdp.evaluate(s, HELPERS).await.expect("helpers");
    // The page's scripts have run (the stream is live) before Start is pressed.
    wait_for(
        &mut cdp,
        s,
        "the page live",
        r##"document.body.dataset.connection === "live""##,
        PATIENCE,
        ok,
        &server,
    )
    .await;

    start_from_page(&mut cdp, s, &server, "pacom", "10").await;
    // Until two objects are listed and the start room and the corridor (past x = 7.5 m) are
    // rooms of their own.
    wait_for(
        &mut cdp,
        s,
        "objects and pacom's rooms",
        r##"(async () => { const n = document.querySelectorAll("#objects-list .object").length;
             const m = await window.__apiMap(); const at = (x, y) => m.rooms ? window.__roomAt(m, x, y) : -1;
             return JSON.stringify([n, at(2, 2), at(5, 1.5), at(7.5, 1.5),
               document.querySelector("#state").dataset.state]); })()"##,
        PATIENCE,
        |v| {
            let v = status(v);
            let n = |i: usize| v[i].as_i64().unwrap_or(0);
            n(0) >= 2 && n(1) > 0 && n(2) > 0 && n(3) > 0 && n(1) != n(2)
        },
        &server,
    )
    .await;
    cdp.evaluate(s, r##"document.querySelector("#pause").click(); true"##)
        .await
        .expect("press Pause");
    wait_for(
        &mut cdp,
        s,
        "paused, the correction tools enabled",
        r##"document.querySelector("#state").dataset.state === "paused"
            && !document.querySelector("#room-merge-tool").disabled"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    tokio::time::sleep(Duration::from_millis(500)).await;

    // ---- objects, with their rows' buttons ----
    let ids = cdp
        .evaluate(
            s,
            r##"[...document.querySelectorAll("#objects-list .object")].slice(0, 2).map((li) => Number(li.dataset.id))"##,
        )
        .await
        .expect("the first two objects");
    let (gone, kept) = (ids[0].as_u64().unwrap(), ids[1].as_u64().unwrap());
    cdp.evaluate(
        s,
        &format!(
            r##"document.querySelector('#objects-list .object[data-id="{gone}"] button[data-action="delete"]').click(); true"##
        ),
    )
    .await
    .expect("press delete");
    cdp.evaluate(
        s,
        &format!(
            r##"document.querySelector('#objects-list .object[data-id="{kept}"] button[data-action="confirm"]').click(); true"##
        ),
    )
    .await
    .expect("press confirm");
    wait_for(
        &mut cdp,
        s,
        "the deleted object gone and the confirmed one marked, on the page",
        &format!(
            r##"!document.querySelector('#objects-list .object[data-id="{gone}"]')
                && !!document.querySelector('#objects-list .object.confirmed[data-id="{kept}"]')"##
        ),
        PATIENCE,
        ok,
        &server,
    )
    .await;
    cdp.evaluate(
        s,
        &format!(
            r##"document.querySelector('#objects-list .object[data-id="{kept}"] button[data-action="relabel"]').click();
                document.querySelector("#relabel-input").value = "armchair";
                document.querySelector('#relabel-form button[type="submit"]').click(); true"##
        ),
    )
    .await
    .expect("relabel");
    wait_for(
        &mut cdp,
        s,
        "the relabelled object listed",
        &format!(
            r##"(document.querySelector('#objects-list .object[data-id="{kept}"] .label') || {{}}).textContent === "armchair"
                && getComputedStyle(document.querySelector("#relabel-form")).display === "none""##
        ),
        PATIENCE,
        ok,
        &server,
    )
    .await;
    let objects = cdp
        .evaluate(
            s,
            r##"(async () => (await window.__apiMap()).objects.map((o) => [o.id, o.label, o.confirmed]))()"##,
        )
        .await
        .expect("the API's objects");
    let objects = objects.as_array().unwrap();
    assert!(
        objects.iter().all(|o| o[0].as_u64() != Some(gone)),
        "{objects:?}"
    );
    assert!(
        objects.contains(&json!([kept, "armchair", true])),
        "{objects:?}"
    );

    // ---- rooms, with the map tools ----
    cdp.evaluate(
        s,
        r##"document.querySelector("#room-name-tool").click(); true"##,
    )
    .await
    .expect("press Name");
    click_at(&mut cdp, s, 2.0, 2.0).await;
    cdp.evaluate(
        s,
        r##"document.querySelector("#room-name-input").value = "Dock";
            document.querySelector('#room-name-form button[type="submit"]').click(); true"##,
    )
    .await
    .expect("name the room");
    wait_for(
        &mut cdp,
        s,
        "the named room listed",
        r##"[...document.querySelectorAll("#rooms-list .room-name")].some((e) => e.textContent === "Dock")
            && getComputedStyle(document.querySelector("#room-name-form")).display === "none""##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    cdp.evaluate(
        s,
        r##"document.querySelector("#room-merge-tool").click(); true"##,
    )
    .await
    .expect("press Merge");
    click_at(&mut cdp, s, 2.0, 2.0).await;
    click_at(&mut cdp, s, 5.0, 1.5).await;
    wait_for(
        &mut cdp,
        s,
        "the start room and the corridor one room, named, through the API",
        r##"(async () => { const m = await window.__apiMap(); const a = window.__roomAt(m, 2, 2);
             const room = m.rooms.rooms.find((r) => r.id === a);
             return a > 0 && a === window.__roomAt(m, 5, 1.5) && !!room && room.name === "Dock"; })()"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    cdp.evaluate(
        s,
        r##"document.querySelector("#room-split-tool").click(); true"##,
    )
    .await
    .expect("press Split");
    click_at(&mut cdp, s, 7.0, 0.2).await;
    click_at(&mut cdp, s, 7.0, 2.8).await;
    wait_for(
        &mut cdp,
        s,
        "the corridor cut at x = 7 m, through the API",
        r##"(async () => { const m = await window.__apiMap(); const at = (x, y) => window.__roomAt(m, x, y);
             return at(6.5, 1.5) > 0 && at(7.5, 1.5) > 0 && at(6.5, 1.5) !== at(7.5, 1.5)
               && at(6.5, 1.5) === at(2, 2); })()"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;

    // The page's events: each correction, the operator's.
    let events = wait_for(
        &mut cdp,
        s,
        "the six corrections in the events list, as the operator's",
        r##"JSON.stringify([...document.querySelectorAll('#events-list .ev[data-source="operator"] .ev-kind')]
              .map((e) => e.textContent).reverse())"##,
        PATIENCE,
        |v| {
            let list = status(v);
            [
                "object deleted",
                "object confirmed",
                "object relabelled",
                "room renamed",
                "rooms merged",
                "room split",
            ]
            .iter()
            .all(|k| list.as_array().is_some_and(|l| l.contains(&json!(k))))
        },
        &server,
    )
    .await;
    eprintln!("operator events: {events}");
    // For the picture: the side panel scrolled to the objects and rooms, the pointer on the
    // relabelled object's row (which shows its buttons).
    let row = cdp
        .evaluate(
            s,
            &format!(
                r##"(() => {{ document.querySelector(".panel.rooms").scrollIntoView({{ block: "end" }});
                     const r = document.querySelector('#objects-list .object[data-id="{kept}"]').getBoundingClientRect();
                     return [r.left + r.width / 2, r.top + r.height / 2]; }})()"##
            ),
        )
        .await
        .expect("the object's row");
    let (rx, ry) = (row[0].as_f64().unwrap(), row[1].as_f64().unwrap());
    mouse(&mut cdp, s, "mouseMoved", rx, ry).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    screenshot(&mut cdp, s, "operator-corrections.png", "docs/images").await;
    let errors = cdp
        .evaluate(s, "window.__pageErrors")
        .await
        .expect("page errors");
    assert_eq!(errors, json!([]), "the page reported errors");
    let _ = cdp.call(None, "Browser.close", json!({})).await;
    drop(chromium);
    drop(server);
    let _ = std::fs::remove_dir_all(&profile);
}
