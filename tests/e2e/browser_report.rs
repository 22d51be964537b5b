//! What the page shows at the end of a mission, in headless Chromium: the state in words,
//! the objects list without blank thumbnails (a crop, or the label's icon), the map's labels
//! placed without overlapping (read from the page's placed boxes, zoomed in and crowded
//! out), the legend's fold remembered across a reload, and the Report link serving the
//! mission report, printed to PDF by the browser. The report's screenshot goes to
//! target/e2e-artifacts/report.png, and to docs/operator/report.png (docs/operator.md) with
//! UPDATE_SCREENSHOTS=1.

use serde_json::{json, Value};

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_from_page, start_server, status,
    wait_for,
};
use crate::cdp::Cdp;
use crate::support::{temp_dir, PATIENCE};

/// The page's placed label boxes, and any two of them that overlap.
const LABELS: &str = r##"(() => { const m = window.missionControl.map;
  const boxes = m.placedLabels;
  const overlapping = [];
  for (let i = 0; i < boxes.length; i++) for (let j = i + 1; j < boxes.length; j++) {
    const a = boxes[i].box, b = boxes[j].box;
    if (a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom)
      overlapping.push([boxes[i].text, boxes[j].text]);
  }
  return JSON.stringify({ rooms: boxes.filter((b) => b.kind === "room").length,
    objects: boxes.filter((b) => b.kind === "object").length, hidden: m.hiddenLabels,
    overlapping, roomsKnown: m.rooms.rooms.length, objectsKnown: m.objects.length,
    scale: m.view.scale }); })()"##;

#[tokio::test]
async fn the_page_declutters_its_labels_folds_its_legend_and_links_the_report() {
    if !has_chromium("the_page_declutters_its_labels_folds_its_legend_and_links_the_report") {
        return;
    }
    let (server, base) = start_server();
    let profile = temp_dir("chromium-report");
    let (chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), Some((1280, 800))).await;
    let s = session.as_str();
    let ok = |v: &Value| v == &Value::Bool(true);

    // The page's script running (Start is clickable before it is: the button is in the HTML).
    wait_for(
        &mut cdp,
        s,
        "the stream going live",
        r##"!!document.body && document.body.dataset.connection === "live" && !!window.missionControl"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    start_from_page(&mut cdp, s, &server, "pacom", "max").await;
    // The state in words, its wire name in data-state.
    let state = wait_for(
        &mut cdp,
        s,
        "the mission complete, its rooms and objects on the page",
        r##"(() => { const el = document.querySelector("#state"); const m = window.missionControl.map;
             return JSON.stringify({ state: el.dataset.state, text: el.textContent,
               rooms: m.rooms.rooms.length, objects: m.objects.length }); })()"##,
        PATIENCE,
        |v| {
            let st = status(v);
            st["state"] == "complete"
                && st["rooms"].as_u64() > Some(0)
                && st["objects"].as_u64() > Some(5)
        },
        &server,
    )
    .await;
    assert_eq!(status(&state)["text"], "Complete", "{state}");

    // No blank thumbnails: each object shows its crop or its label's icon.
    let thumbs = cdp
        .evaluate(
            s,
            r##"JSON.stringify([...document.querySelectorAll("#objects-list .object")].map((li) => {
                 const t = li.firstElementChild;
                 return t.tagName === "CANVAS" ? "crop" : t.querySelector("svg") ? "icon" : t.className; }))"##,
        )
        .await
        .expect("read the thumbnails");
    let thumbs = status(&thumbs);
    let kinds = thumbs.as_array().expect("a list");
    assert!(!kinds.is_empty(), "{thumbs}");
    assert!(
        kinds.iter().all(|k| k == "crop" || k == "icon"),
        "pacom's labels all have icons: {thumbs}"
    );

    // Labels at the fitted view: rooms first, none overlapping.
    let fitted = wait_for(
        &mut cdp,
        s,
        "labels placed at the fitted view",
        LABELS,
        PATIENCE,
        |v| status(v)["rooms"].as_u64() > Some(0),
        &server,
    )
    .await;
    let fitted = status(&fitted);
    eprintln!("labels at the fitted view: {fitted}");
    assert_eq!(fitted["overlapping"], json!([]), "{fitted}");
    assert!(fitted["objects"].as_u64() > Some(0), "{fitted}");
    screenshot(&mut cdp, s, "labels.png", "docs/operator").await;
    // Zoomed far out, the labels crowd: some are left out, still none overlapping.
    cdp.evaluate(
        s,
        r##"(() => { const m = window.missionControl.map; m.view.scale = 6; m.userMoved = true;
             m.dirty = true; return true; })()"##,
    )
    .await
    .expect("zoom out");
    let crowded = wait_for(
        &mut cdp,
        s,
        "labels placed zoomed out",
        LABELS,
        PATIENCE,
        |v| status(v)["scale"] == 6.0 && status(v)["hidden"].as_u64() > Some(0),
        &server,
    )
    .await;
    let crowded = status(&crowded);
    eprintln!("labels zoomed out: {crowded}");
    assert_eq!(crowded["overlapping"], json!([]), "{crowded}");
    let all = crowded["roomsKnown"].as_u64().unwrap() + crowded["objectsKnown"].as_u64().unwrap();
    let shown = crowded["rooms"].as_u64().unwrap() + crowded["objects"].as_u64().unwrap();
    assert_eq!(
        shown + crowded["hidden"].as_u64().unwrap(),
        all,
        "{crowded}"
    );
    assert!(
        crowded["rooms"].as_u64() > Some(0),
        "rooms before objects: {crowded}"
    );

    // The legend folds, and stays folded after a reload.
    cdp.evaluate(
        s,
        r##"document.querySelector("#legend summary").click(); true"##,
    )
    .await
    .expect("fold the legend");
    // The toggle event comes after the click.
    wait_for(
        &mut cdp,
        s,
        "the legend folded and remembered",
        r##"document.querySelector("#legend").open === false
            && localStorage.getItem("mission-control.legend-open") === "0""##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    cdp.call(Some(s), "Page.reload", json!({}))
        .await
        .expect("reload");
    wait_for(
        &mut cdp,
        s,
        "the legend still folded after the reload",
        r##"!!document.body && document.body.dataset.connection === "live" && !!window.missionControl && document.querySelector("#legend").open === false"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;

    // The Report link: the mission report, with the rooms the page shows.
    let link = wait_for(
        &mut cdp,
        s,
        "the Report link's page",
        r##"(async () => { const a = document.querySelector("#download-report");
             const r = await fetch(a.href); const text = await r.text();
             return JSON.stringify({ status: r.status, type: r.headers.get("content-type"),
               download: a.getAttribute("download"), text: a.textContent,
               rooms: (text.match(/<tr data-room=/g) || []).length,
               pageRooms: window.missionControl.map.rooms.rooms.length,
               complete: text.includes('class="state">Complete<') }); })()"##,
        PATIENCE,
        |v| status(v)["pageRooms"].as_u64() > Some(0),
        &server,
    )
    .await;
    let link = status(&link);
    assert_eq!(link["status"], 200, "{link}");
    assert_eq!(link["type"], "text/html; charset=utf-8", "{link}");
    assert_eq!(
        (&link["download"], &link["text"]),
        (&json!("report.html"), &json!("Report"))
    );
    assert_eq!(link["rooms"], link["pageRooms"], "{link}");
    assert_eq!(link["complete"], true, "{link}");
    let errors = cdp
        .evaluate(s, "window.__pageErrors")
        .await
        .expect("errors");
    assert_eq!(errors, json!([]), "the page reported errors");

    // The report itself in the browser: its screenshot for the docs, and a PDF.
    let report = open_page(
        &mut cdp,
        &format!("{base}/api/mission/report"),
        Some((1100, 1500)),
    )
    .await;
    let r = report.as_str();
    wait_for(
        &mut cdp,
        r,
        "the report loaded with its picture",
        r##"!!document.querySelector("img.map") && document.querySelector("img.map").complete
            && document.querySelector("img.map").naturalWidth > 0"##,
        PATIENCE,
        ok,
        &server,
    )
    .await;
    screenshot(&mut cdp, r, "report.png", "docs/operator").await;
    let pdf = cdp
        .call(
            Some(r),
            "Page.printToPDF",
            json!({ "printBackground": true }),
        )
        .await
        .expect("Page.printToPDF");
    let pdf = base64::Engine::decode(
        &base64::engine::general_purpose::STANDARD,
        pdf["data"].as_str().expect("PDF data"),
    )
    .expect("base64");
    assert!(
        pdf.starts_with(b"%PDF-") && pdf.len() > 20 * 1024,
        "{} bytes",
        pdf.len()
    );

    let _ = cdp.call(None, "Browser.close", json!({})).await;
    drop(chromium);
    drop(server);
    let _ = std::fs::remove_dir_all(&profile);
}
