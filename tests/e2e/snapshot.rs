//! PNG snapshots end to end: `run --png` draws the mission's final map, and
//! `GET /api/map.png` the live one, with 400s for bad parameters and a queue under load.

use std::time::{Duration, Instant};

use axum::http::StatusCode;
use renderer::{Image, Scene, View, ViewTransform};
use serde_json::Value;
use server::serve::speed::Speed;
use server::serve::Server;
use server::snapshot::scene::{OBJECT_OUTLINE, UNKNOWN};

use crate::cli::{assert_usage_error, mission_control, stderr_of};
use crate::server::{assert_error, call, call_with, config, sim_time_s, wait_for_sim_time};
use crate::support::{temp_dir, PATIENCE};

/// The pixel position of a world point in an image of `view` at `size`.
fn to_px(view: ([f64; 2], [f64; 2]), size: (u32, u32), p: [f64; 2]) -> (u32, u32) {
    let scene = Scene {
        view: View::Rect {
            min_m: view.0,
            max_m: view.1,
        },
        ..Scene::default()
    };
    let v = ViewTransform::for_scene(&scene, size.0, size.1).unwrap();
    let q = v.to_px(p);
    (q[0] as u32, q[1] as u32)
}

#[test]
fn run_png_draws_the_final_map_with_objects_where_the_map_has_them() {
    let dir = temp_dir("snapshot-run");
    let (png, map) = (dir.join("map.png"), dir.join("map.json"));
    // A fixed rectangle around pacom, so the test knows where each metre lands.
    let view = ([-1.0, -1.0], [17.0, 12.0]);
    let o = mission_control(&[
        "run",
        "--world",
        "pacom",
        "--png",
        png.to_str().unwrap(),
        "--png-width",
        "900",
        "--png-layers",
        "occupancy,viewmap,objects",
        "--png-view",
        "-1,-1,17,12",
        "--map-out",
        map.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr_of(&o));
    let image = Image::decode_png(&std::fs::read(&png).unwrap()).unwrap();
    // Height from the rectangle's shape: 900 * 13 / 18.
    assert_eq!((image.width, image.height), (900, 650));
    let size = (image.width, image.height);
    let map: Value = serde_json::from_slice(&std::fs::read(&map).unwrap()).unwrap();
    let objects = map["objects"].as_array().unwrap();
    assert!(objects.len() >= 8, "{} objects", objects.len());
    for o in objects {
        let mean = [
            o["mean"][0].as_f64().unwrap(),
            o["mean"][1].as_f64().unwrap(),
        ];
        let (x, y) = to_px(view, size, mean);
        let p = image.pixel(x, y).unwrap();
        // The object's dot under its translucent ellipse: deep pink, whatever the floor.
        let [r, g, b, _] = p;
        assert!(
            r > 140 && g < 90 && b > 40 && b < 140,
            "{} at {mean:?}: pixel {p:?}, expected the object colour (outline {:?})",
            o["label"],
            OBJECT_OUTLINE.0
        );
    }
    // Outside the building: unknown. At the start pose, floor seen by the camera: white
    // under the green tint.
    assert_eq!(image.pixel(5, 5).unwrap(), UNKNOWN.0);
    let start = map["trajectory"][0].clone();
    let (x, y) = to_px(
        view,
        size,
        [start["x"].as_f64().unwrap(), start["y"].as_f64().unwrap()],
    );
    let [r, g, b, _] = image.pixel(x, y).unwrap();
    assert!(g > r + 20 && g > b && g > 200, "start cell {r} {g} {b}");
}

#[test]
fn run_png_rejects_bad_snapshot_flags_before_the_mission() {
    for (flag, value, needle) in [
        (
            "--png-width",
            "0",
            "--png-width: expected a whole number of pixels from 1 to 8192",
        ),
        ("--png-width", "9000", "got '9000'"),
        ("--png-height", "0", "--png-height"),
        (
            "--png-layers",
            "occupancy,walls",
            "--png-layers: unknown layer 'walls'",
        ),
        (
            "--png-view",
            "0,0,-1,5",
            "--png-view: expected x_min,y_min,x_max,y_max",
        ),
    ] {
        assert_usage_error(&["run", "--png", "/tmp/never.png", flag, value], &[needle]);
    }
}

#[test]
fn run_png_without_a_graphics_adapter_says_what_to_install_before_the_mission() {
    // No compiled-in Metal on Linux: the same as a machine with no driver at all.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_mission-control"))
        .args(["run", "--png", "/tmp/never.png"])
        .env("WGPU_BACKEND", "metal")
        .output()
        .unwrap();
    let err = stderr_of(&o);
    assert!(!o.status.success(), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(
        err.contains("no graphics adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
    // It failed before running the mission: no summary line.
    assert!(
        o.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

/// Waits until the live map has some floor in it.
async fn wait_for_map(server: &Server) {
    wait_for_sim_time(server, 3.0, "3 s of mission, for a map with floor in it").await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn map_png_renders_the_live_map_and_answers_bad_requests_with_400() {
    let mut server = Server::start(config(Speed::Factor(20.0)), None).unwrap();
    assert_error(
        &call(&server, "GET", "/api/map.png", None).await,
        StatusCode::CONFLICT,
        "no map yet",
    );
    let (s, _, _) = call(&server, "POST", "/api/mission/start", None).await;
    assert_eq!(s, StatusCode::OK);
    wait_for_map(&server).await;

    let (s, _, body) = call(&server, "GET", "/api/map.png?width=320&height=200", None).await;
    assert_eq!(s, StatusCode::OK);
    let image = Image::decode_png(&body).unwrap();
    assert_eq!((image.width, image.height), (320, 200));
    // The explored area is in the picture: free floor (white, or tinted where seen) and
    // unknown around it.
    let colours: std::collections::HashSet<[u8; 4]> = image
        .rgba
        .chunks_exact(4)
        .map(|p| [p[0], p[1], p[2], p[3]])
        .collect();
    assert!(colours.contains(&UNKNOWN.0));
    assert!(colours.len() > 20, "{} colours", colours.len());
    // Height from the explored area when not given.
    let (s, _, body) = call(
        &server,
        "GET",
        "/api/map.png?width=200&layers=occupancy",
        None,
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let image = Image::decode_png(&body).unwrap();
    assert_eq!(image.width, 200);
    assert!(
        (20..=800).contains(&image.height),
        "height {}",
        image.height
    );

    for (query, needle) in [
        (
            "width=0",
            "width: expected a whole number of pixels from 1 to 8192, got '0'",
        ),
        ("width=abc", "width: "),
        ("height=100000", "height: "),
        ("width=-3", "got '-3'"),
        ("layers=occupancy,walls", "layers: unknown layer 'walls'"),
        ("layers=", "unknown layer ''"),
        ("view=1,2,3", "view: "),
        ("zoom=2", "unknown parameter 'zoom'"),
        ("width=%ZZ", "got '%ZZ'"),
    ] {
        assert_error(
            &call(&server, "GET", &format!("/api/map.png?{query}"), None).await,
            StatusCode::BAD_REQUEST,
            needle,
        );
    }
    // A rectangle with nothing in it is still a picture of that rectangle (all unknown).
    let (s, _, body) = call(
        &server,
        "GET",
        "/api/map.png?width=50&view=500,500,510,510&layers=occupancy",
        None,
    )
    .await;
    assert_eq!(s, StatusCode::OK);
    let image = Image::decode_png(&body).unwrap();
    assert!(image.rgba.chunks_exact(4).all(|p| p == UNKNOWN.0));

    // A burst: every request is answered, with the picture or "busy", never a crash; the
    // mission goes on.
    let t0 = sim_time_s(&server).await;
    let burst = (0..24).map(|_| call(&server, "GET", "/api/map.png?width=600", None));
    let answers = futures_util::future::join_all(burst).await;
    let ok = answers.iter().filter(|a| a.0 == StatusCode::OK).count();
    for a in &answers {
        if a.0 != StatusCode::OK {
            assert_error(a, StatusCode::SERVICE_UNAVAILABLE, "busy");
        }
    }
    assert!(ok >= 8, "{ok} of 24 rendered");
    // The mission kept going: its time moves on (a mission stuck behind the renders would
    // not; how soon it moves depends on the machine, so the test waits for it).
    wait_for_sim_time(&server, t0, "the mission to go on after the burst").await;
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn map_png_takes_the_token_in_the_query() {
    let mut cfg = config(Speed::Factor(20.0));
    cfg.token = Some("s3cret".into());
    let mut server = Server::start(cfg, None).unwrap();
    let auth = [("authorization", "Bearer s3cret")];
    let (s, _, _) = call_with(&server, "POST", "/api/mission/start", None, &auth).await;
    assert_eq!(s, StatusCode::OK);
    let (s, _, _) = call(&server, "GET", "/api/map.png?width=64", None).await;
    assert_eq!(s, StatusCode::UNAUTHORIZED);
    let deadline = Instant::now() + PATIENCE;
    loop {
        let (s, _, body) = call(&server, "GET", "/api/map.png?width=64&token=s3cret", None).await;
        if s == StatusCode::OK {
            assert_eq!(Image::decode_png(&body).unwrap().width, 64);
            break;
        }
        assert_eq!(s, StatusCode::CONFLICT, "before the first publication only");
        assert!(
            Instant::now() < deadline,
            "no map to render after {PATIENCE:?} of mission"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    server.stop();
}
