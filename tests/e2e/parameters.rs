//! The operator's parameters (coverage goal, sweep policy, speed limits, perception band):
//! described with unit, range and explanation by `GET /api/parameters`, refused by name when
//! out of range, applied all or none to the running mission and shown in its status and
//! events; and on the page, in headless Chromium, a field changed by the operator that the
//! mission then reports, and a value out of range refused with the reason.

use std::time::{Duration, Instant};

use axum::http::StatusCode;
use serde_json::Value;
use server::serve::speed::Speed;
use server::serve::Server;

use crate::browser::{
    has_chromium, open_page, screenshot, start_chromium, start_from_page, start_server, wait_for,
};
use crate::cdp::Cdp;
use crate::server::{assert_error, call, config};
use crate::support::{temp_dir, PATIENCE};

async fn wait_decisions(server: &Server, at_least: u64) -> Value {
    let deadline = Instant::now() + PATIENCE;
    loop {
        let (_, m, _) = call(server, "GET", "/api/mission", None).await;
        if m["figures"]["decisions"].as_u64().unwrap_or(0) >= at_least {
            return m;
        }
        assert!(Instant::now() < deadline, "{m}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn parameters_are_described_refused_by_name_and_applied_to_the_running_mission() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    let (s, described, _) = call(&server, "GET", "/api/parameters", None).await;
    assert_eq!(s, StatusCode::OK);
    let infos = described["parameters"].as_array().unwrap();
    let names: Vec<&str> = infos.iter().map(|p| p["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "camera_coverage_goal",
            "sweep_policy",
            "max_linear_m_s",
            "max_angular_rad_s",
            "perception_min_m",
            "perception_max_m"
        ]
    );
    let speed = &infos[2];
    assert_eq!(speed["unit"], "m/s");
    // The simulated Pioneer's own limit is the range's top.
    assert_eq!(speed["max"], 0.4);
    assert!(infos
        .iter()
        .all(|p| !p["explanation"].as_str().unwrap().is_empty()));
    assert!(described["values"].is_null(), "{described}");
    let change = r#"{"max_linear_m_s": 0.25}"#;
    assert_error(
        &call(&server, "PATCH", "/api/parameters", Some(change)).await,
        StatusCode::CONFLICT,
        "no mission",
    );

    let (s, _, _) = call(
        &server,
        "POST",
        "/api/mission/start",
        Some(r#"{"world": "pacom", "seed": 1}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let before = wait_decisions(&server, 2).await["parameters"].clone();
    assert_eq!(before["max_linear_m_s"], 0.4, "{before}");
    assert_eq!(before["camera_coverage_goal"], 0.95, "{before}");
    for (body, needle) in [
        (r#"{"max_linear_m_s": 2.0}"#, "max_linear_m_s"),
        (r#"{"camera_coverage_goal": 0.2}"#, "camera_coverage_goal"),
        (r#"{"perception_min_m": 2.9}"#, "perception band"),
        (r#"{"sweep_policy": "sometimes"}"#, "sweep_policy"),
        (r#"{"speed_limit": 0.3}"#, "speed_limit"),
        ("{}", "nothing to change"),
    ] {
        assert_error(
            &call(&server, "PATCH", "/api/parameters", Some(body)).await,
            StatusCode::BAD_REQUEST,
            needle,
        );
    }
    // A refused change (one value out of range) leaves the others as they were too.
    let (_, m, _) = call(
        &server,
        "PATCH",
        "/api/parameters",
        Some(r#"{"camera_coverage_goal": 0.9, "max_angular_rad_s": 7}"#),
    )
    .await;
    assert!(
        m["error"].as_str().unwrap().contains("max_angular_rad_s"),
        "{m}"
    );
    let (_, m, _) = call(&server, "GET", "/api/mission", None).await;
    assert_eq!(m["parameters"], before, "{m}");

    let (s, m, _) = call(
        &server,
        "PATCH",
        "/api/parameters",
        Some(r#"{"max_linear_m_s": 0.25, "camera_coverage_goal": 0.9, "sweep_policy": "never"}"#),
    )
    .await;
    assert_eq!(s, StatusCode::OK, "{m}");
    let after = &m["parameters"];
    assert_eq!(after["max_linear_m_s"], 0.25, "{m}");
    assert_eq!(after["camera_coverage_goal"], 0.9, "{m}");
    assert_eq!(after["sweep_policy"], "never", "{m}");
    assert_eq!(after["perception_max_m"], before["perception_max_m"], "{m}");
    let (_, described, _) = call(&server, "GET", "/api/parameters", None).await;
    assert_eq!(&described["values"], after);

    // The robot keeps under the new limit from the next goal on: its path grows by at most
    // 0.25 m/s of mission time (plus one goal's worth at the old speed).
    let start = wait_decisions(&server, m["figures"]["decisions"].as_u64().unwrap() + 2).await;
    let later = wait_decisions(&server, start["figures"]["decisions"].as_u64().unwrap() + 4).await;
    let driven_m = later["figures"]["path_length_m"].as_f64().unwrap()
        - start["figures"]["path_length_m"].as_f64().unwrap();
    let dt_s = later["figures"]["sim_time_s"].as_f64().unwrap()
        - start["figures"]["sim_time_s"].as_f64().unwrap();
    assert!(
        driven_m <= 0.25 * dt_s + 0.05,
        "{driven_m:.2} m in {dt_s:.1} s at a 0.25 m/s limit"
    );
    server.stop();
}

#[tokio::test]
async fn the_page_changes_a_parameter_and_shows_a_refusal() {
    if !has_chromium("the_page_changes_a_parameter_and_shows_a_refusal") {
        return;
    }
    let (server, base) = start_server();
    let profile = temp_dir("chromium-parameters");
    let (_chromium, devtools) = start_chromium(&profile);
    let mut cdp = Cdp::connect(&devtools).await.expect("connect to DevTools");
    let session = open_page(&mut cdp, &format!("{base}/"), None).await;
    let s = session.as_str();
    // The panel is built from the server's descriptions, each row with its unit.
    let rows = wait_for(
        &mut cdp,
        s,
        "the parameters panel filled from the hello",
        r##"(() => { const rows = [...document.querySelectorAll("#parameters-list .param")];
             return rows.length ? rows.map((r) => [r.dataset.param, r.querySelector(".param-unit").textContent,
               r.querySelector(".param-help").textContent.length > 20]) : null; })()"##,
        PATIENCE,
        |v| v.is_array(),
        &server,
    )
    .await;
    assert_eq!(rows.as_array().unwrap().len(), 6, "{rows}");
    assert_eq!(rows[2], serde_json::json!(["max_linear_m_s", "m/s", true]));
    // Fields wait for a mission; at 10x the mission lasts long enough to change one.
    wait_for(
        &mut cdp,
        s,
        "the stream live and pacom offered",
        r##"document.body.dataset.connection === "live" && !!document.querySelector('#world option[value="pacom"]')
           && document.querySelector('#parameters-list input[name="max_linear_m_s"]').disabled"##,
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    start_from_page(&mut cdp, s, &server, "pacom", "10").await;
    let set = |value: &str| {
        format!(
            r##"(() => {{ const i = document.querySelector('#parameters-list input[name="max_linear_m_s"]');
                 if (!i || i.disabled) return false; i.value = "{value}"; i.dispatchEvent(new Event("change")); return true; }})()"##
        )
    };
    wait_for(
        &mut cdp,
        s,
        "the speed limit field enabled and changed",
        &set("0.2"),
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    wait_for(
        &mut cdp,
        s,
        "the mission's status with the new limit",
        r##"(async () => (await (await fetch("/api/mission", { cache: "no-store" })).json()).parameters?.max_linear_m_s)()"##,
        PATIENCE,
        |v| v.as_f64() == Some(0.2),
        &server,
    )
    .await;
    wait_for(
        &mut cdp,
        s,
        "the operator's change in the events list",
        r##"[...document.querySelectorAll("#events-list .ev-msg")].some((e) => e.textContent.includes("max_linear_m_s 0.4 → 0.2"))"##,
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
    cdp.evaluate(
        s,
        r##"document.querySelector(".panel.parameters").scrollIntoView(); true"##,
    )
    .await
    .unwrap();
    screenshot(&mut cdp, s, "parameters.png", "docs/operator").await;
    // Out of the robot's range: the server's reason is shown, the field goes back.
    cdp.evaluate(s, &set("3")).await.unwrap();
    wait_for(
        &mut cdp,
        s,
        "the refusal shown and the field back at 0.2",
        r##"(() => { const t = document.getElementById("toasts").textContent;
             const i = document.querySelector('#parameters-list input[name="max_linear_m_s"]');
             return t.includes("max_linear_m_s must be in") && i.value === "0.2"; })()"##,
        PATIENCE,
        |v| v == &Value::Bool(true),
        &server,
    )
    .await;
}
