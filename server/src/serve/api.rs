//! The REST endpoints (documented by `/api/openapi.json`).

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::{State, WebSocketUpgrade};
use axum::http::header;
use axum::response::{IntoResponse, Response};
use axum::Json;
use drivers::World;
use serde_json::json;
use tokio::sync::oneshot;

use super::error::ApiError;
use super::mission_thread::{Control, Reply};
use super::setup::{parse_body, PatchRequest, StartRequest};
use super::status::MissionStatus;
use super::AppState;

pub async fn health() -> Json<serde_json::Value> {
    Json(json!({ "status": "ok", "version": env!("CARGO_PKG_VERSION") }))
}

/// The built-in worlds, computed once (rasterising each world's free area takes
/// milliseconds: a flood of these must not cost that per request).
pub async fn worlds() -> Json<serde_json::Value> {
    static LIST: std::sync::OnceLock<serde_json::Value> = std::sync::OnceLock::new();
    let list = LIST.get_or_init(|| {
        let list: Vec<_> = World::builtin_names()
            .iter()
            .filter_map(|name| match World::builtin(name) {
                Some(Ok(w)) => Some(json!({
                    "name": name,
                    "free_area_m2": w.free_area_m2(0.05),
                    "objects": w.objects.len(),
                    "rooms": w.rooms.len(),
                })),
                _ => None,
            })
            .collect();
        json!(list)
    });
    Json(list.clone())
}

pub async fn mission(State(state): State<Arc<AppState>>) -> Json<MissionStatus> {
    let live = state.live.borrow().clone();
    Json((*live.status).clone())
}

/// Sends a command to the mission thread and waits for its answer.
pub(super) async fn ask<T>(
    state: &AppState,
    make: impl FnOnce(Reply<T>) -> Control,
) -> Result<T, ApiError> {
    let (tx, rx) = oneshot::channel();
    state
        .controls
        .try_send(make(tx))
        .map_err(|_| ApiError::unavailable("the mission is busy: try again"))?;
    rx.await
        .map_err(|_| ApiError::unavailable("the mission thread has stopped"))?
}

pub async fn start(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    let request: StartRequest = parse_body(&bytes)?;
    let mut setup = request.to_setup(&state.defaults, state.robot.as_deref())?;
    if let Some(known) = &request.known_map {
        super::known_map::start_on(&state, &request, known, &mut setup).await?;
    }
    ask(&state, |r| Control::Start(Box::new(setup), r))
        .await
        .map(Json)
}

pub async fn stop(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    ask(&state, Control::Stop).await.map(Json)
}

pub async fn pause(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    ask(&state, Control::Pause).await.map(Json)
}

pub async fn resume(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    ask(&state, Control::Resume).await.map(Json)
}

/// Engages the latch first, and stops a real robot from here through its driver's stop
/// handle, so that the robot stops even if the mission thread is busy or its command queue
/// full (the simulator is stopped at the thread's next step); then waits for the thread's
/// answer.
pub async fn estop(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    state.estop.engage_and_stop(state.stop_handle.as_ref());
    match ask(&state, Control::Estop).await {
        Ok(status) => Ok(Json(status)),
        // Engaged all the same: the thread reads the latch on its next turn.
        Err(_) => {
            let mut status = (*state.live.borrow().status).clone();
            status.estop = true;
            Ok(Json(status))
        }
    }
}

pub async fn release(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    ask(&state, Control::Release).await.map(Json)
}

pub async fn patch(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    let request: PatchRequest = parse_body(&bytes)?;
    let current = state.live.borrow().status.weights;
    let weights = request.weights(current)?;
    let speed = request.speed()?;
    if weights.is_none() && speed.is_none() {
        return Err(ApiError::bad_request(
            "request body: nothing to change (expected lambda_obj, lambda_map, lambda_dist or speed)",
        ));
    }
    ask(&state, |reply| Control::Patch {
        weights,
        speed,
        reply,
    })
    .await
    .map(Json)
}

pub async fn ws(State(state): State<Arc<AppState>>, upgrade: WebSocketUpgrade) -> Response {
    // Clients send pings only: a frame (or a message) over 64 KiB is refused before it is
    // buffered, so a thousand connections cannot each hold the 16 MiB default.
    upgrade
        .max_message_size(64 * 1024)
        .max_frame_size(64 * 1024)
        .on_upgrade(move |socket| super::ws::serve_client(socket, state))
}

pub async fn openapi() -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        super::openapi::DOCUMENT,
    )
        .into_response()
}

pub async fn at_connection_limit() -> ApiError {
    ApiError::unavailable(
        "the server is at its connection limit: only POST /api/mission/estop is served now; try again",
    )
}

pub async fn not_found() -> ApiError {
    ApiError {
        status: axum::http::StatusCode::NOT_FOUND,
        message: "no such endpoint (see /api/openapi.json)".into(),
    }
}
