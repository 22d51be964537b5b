//! Zones on the operator's page in headless Chromium: a mission started from the page, a
//! keep-out drawn on the map with mouse events (four clicks, a double-click), seen in the
//! zones list, in the mission's status and drawn on the canvas; a boundary added through the
//! API shows up on the page through the stream; the keep-out removed with its button. The
//! screenshot goes to target/e2e-artifacts/zones.png, and to docs/images/operator-zones.png
//! (docs/operator.md) when UPDATE_SCREENSHOTS=1.

use std::time::Duration;

use serde_json::{json, Value};

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_from_page, start_server, status,
    wait_for,
};
use crate::cdp::Cdp;
use crate::support::{temp_dir, PATIENCE};

async fn mouse(cdp: &mut Cdp, s: &str, kind: &str, x: f64, y: f64, clicks: u32) {
    cdp.call(
        Some(s),
        "Input.dispatchMouseEvent",
        json!({ "type": kind, "x": x, "y": y, "button": "left", "buttons": if kind == "mousePressed" { 1 } else { 0 }, "clickCount": clicks }),
    )
    .await
    .unwrap_or_else(|e| panic!("{kind} at ({x}, {y}): {e}"));
}

#[tokio::test]
async fn a_zone_drawn_on_the_page_is_listed_drawn_and_in_effect() {
    if !has_chromium("a_zone_drawn_on_the_page_is_listed_drawn_and_in_effect") {
        return;
    }
    let (server, base) = start_server();
    let profile = temp_dir("chromium-zones");
    let (chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), Some((1280, 800))).await;
    let s = session.as_str();
    let ok = |v: &Value| v == &Value::Bool(true);

    // Start a mission at 1x from the page (the server's default is max speed: too short to
    // draw in), on office, and wait for the map.
    start_from_page(&mut cdp, s, &server, "office", "1").await;
    wait_for(
        &mut cdp,
        s,
        "the map drawn and Draw zone enabled",
        r##"document.body.dataset.mapDrawn === "1"
            && document.querySelector("#state").dataset.state === "exploring"
            && !document.querySelector("#zone-draw").disabled"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    // Let the first scans in so that the fitted view settles, then keep it still.
    tokio::time::sleep(Duration::from_secs(2)).await;
    cdp.evaluate(
        s,
        r##"document.querySelector("#zone-kind").value = "keep_out";
                        document.querySelector("#zone-draw").click(); true"##,
    )
    .await
    .expect("press Draw zone");
    let rect = cdp
        .evaluate(
            s,
            r##"(() => { const r = document.querySelector("#map").getBoundingClientRect();
                 return [r.left, r.top, r.width, r.height]; })()"##,
        )
        .await
        .expect("the canvas's box");
    let [left, top, width, height] = [0, 1, 2, 3].map(|i| rect[i].as_f64().expect("a number"));
    let corners = [(0.62, 0.30), (0.78, 0.30), (0.78, 0.50), (0.62, 0.50)];
    let at = |(fx, fy): (f64, f64)| (left + fx * width, top + fy * height);
    for (i, &c) in corners.iter().enumerate() {
        let (x, y) = at(c);
        mouse(&mut cdp, s, "mouseMoved", x, y, 0).await;
        mouse(&mut cdp, s, "mousePressed", x, y, 1).await;
        mouse(&mut cdp, s, "mouseReleased", x, y, 1).await;
        if i + 1 == corners.len() {
            // The double-click on the last corner closes the zone.
            mouse(&mut cdp, s, "mousePressed", x, y, 2).await;
            mouse(&mut cdp, s, "mouseReleased", x, y, 2).await;
        }
    }
    // Listed on the page, from the server's answer and then from the stream's status.
    let listed = wait_for(
        &mut cdp,
        s,
        "the drawn zone listed",
        r##"JSON.stringify([...document.querySelectorAll("#zones-list .zone-item")]
              .map((li) => [li.dataset.zoneId, li.dataset.kind]))"##,
        PATIENCE,
        |v| status(v) == json!([["1", "keep_out"]]),
        &server,
    )
    .await;
    eprintln!("zones listed: {listed}");
    // The server has it: a 4-corner keep-out, where the clicks were.
    let api = cdp
        .evaluate(
            s,
            r##"(async () => { const r = await fetch("/api/zones"); return await r.json(); })()"##,
        )
        .await
        .expect("GET /api/zones from the page");
    assert_eq!(api["zones"][0]["kind"], "keep_out", "{api}");
    assert_eq!(
        api["zones"][0]["polygon"].as_array().map(Vec::len),
        Some(4),
        "{api}"
    );
    // Drawn: the canvas is reddish at the zone's centre (the hatching's translucent fill).
    let centre = at((0.70, 0.40));
    let pixel = cdp
        .evaluate(
            s,
            &format!(
                r##"(() => {{ const c = document.querySelector("#map"); const r = c.getBoundingClientRect();
                     const dpr = window.devicePixelRatio || 1;
                     const d = c.getContext("2d").getImageData(Math.round(({x} - r.left) * dpr), Math.round(({y} - r.top) * dpr), 1, 1).data;
                     return [d[0], d[1], d[2]]; }})()"##,
                x = centre.0,
                y = centre.1
            ),
        )
        .await
        .expect("read the canvas");
    let [r, g, b] = [0, 1, 2].map(|i| pixel[i].as_i64().unwrap_or(0));
    assert!(
        r > g + 20 && r > b + 20,
        "not red at the zone's centre: {pixel}"
    );

    // A boundary through the API reaches the page through the stream.
    let added = cdp
        .evaluate(
            s,
            r##"(async () => { const r = await fetch("/api/zones", { method: "POST",
                 headers: { "Content-Type": "application/json" },
                 body: JSON.stringify({ kind: "boundary", polygon: [[0, 0], [13, 0], [13, 10], [0, 10]] }) });
                 return r.status; })()"##,
        )
        .await
        .expect("POST a boundary");
    assert_eq!(added, json!(200));
    wait_for(
        &mut cdp,
        s,
        "the boundary listed",
        r##"JSON.stringify([...document.querySelectorAll("#zones-list .zone-item")].map((li) => li.dataset.kind))"##,
        PATIENCE,
        |v| status(v) == json!(["keep_out", "boundary"]),
        &server,
    )
    .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    screenshot(&mut cdp, s, "operator-zones.png", "docs/images").await;

    // Removed with its button: the list and the server agree.
    cdp.evaluate(
        s,
        r##"document.querySelector('#zones-list .zone-item[data-kind="keep_out"] button').click(); true"##,
    )
    .await
    .expect("press Remove");
    wait_for(
        &mut cdp,
        s,
        "the keep-out removed",
        r##"JSON.stringify([...document.querySelectorAll("#zones-list .zone-item")].map((li) => li.dataset.kind))"##,
        PATIENCE,
        |v| status(v) == json!(["boundary"]),
        &server,
    )
    .await;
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
