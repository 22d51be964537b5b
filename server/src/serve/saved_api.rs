//! `GET /api/saved` (the saved missions of `serve --state-dir`, newest first) and
//! `POST /api/mission/continue` (continue one: by default the newest unfinished), for a
//! server restarted during a mission (docs/saved-state.md). A name is only ever looked up
//! among the state directory's own folders; reading the files is done off the runtime's
//! workers.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::State;
use axum::Json;
use serde::Deserialize;
use serde_json::json;

use super::api::ask;
use super::error::ApiError;
use super::mission_thread::Control;
use super::setup::{parse_body, MissionSetup};
use super::speed::{Speed, SpeedJson};
use super::status::MissionStatus;
use super::AppState;
use crate::saved_state::{self, listing};

/// `POST /api/mission/continue`'s body; both fields may be left out.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContinueRequest {
    /// The saved mission's name (`GET /api/saved`); default: the newest unfinished one.
    pub name: Option<String>,
    /// Default: the server's `--speed`.
    pub speed: Option<SpeedJson>,
}

pub async fn list(State(state): State<Arc<AppState>>) -> Result<Json<serde_json::Value>, ApiError> {
    let Some(dir) = state.config.state_dir.clone() else {
        return Ok(Json(json!({ "saving": false, "saved": [] })));
    };
    let entries = tokio::task::spawn_blocking(move || listing::list(&dir))
        .await
        .map_err(|_| ApiError::internal("listing the saved missions failed"))?;
    // Saves written, skipped because the writer was behind, and failed (with the last error).
    let saves = state.saves.as_ref().map(|c| c.to_json());
    Ok(Json(
        json!({ "saving": true, "saved": entries, "saves": saves }),
    ))
}

pub async fn continue_mission(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    let request: ContinueRequest = parse_body(&bytes)?;
    let dir = state.config.state_dir.clone().ok_or_else(|| {
        ApiError::conflict("this server does not save missions (started with --no-save)")
    })?;
    let speed = match &request.speed {
        Some(s) => s.to_speed().map_err(ApiError::bad_request)?,
        None => state.defaults.speed,
    };
    let real = state.robot.is_some();
    if real && speed != Speed::Factor(1.0) {
        return Err(ApiError::bad_request(
            "speed: a real robot runs in real time (1x only)",
        ));
    }
    let default_world = state.defaults.world.clone();
    let name = request.name.clone();
    let setup = tokio::task::spawn_blocking(move || {
        setup_to_continue(&dir, name.as_deref(), speed, real, &default_world)
    })
    .await
    .map_err(|_| ApiError::internal("reading the saved mission failed"))??;
    ask(&state, |r| Control::Start(Box::new(setup), r))
        .await
        .map(Json)
}

/// The mission that continues `name` (or the newest unfinished one) in `dir`.
fn setup_to_continue(
    dir: &std::path::Path,
    name: Option<&str>,
    speed: Speed,
    real: bool,
    default_world: &str,
) -> Result<MissionSetup, ApiError> {
    let name = match name {
        Some(n) => n.to_string(),
        None => listing::list(dir)
            .into_iter()
            .find(|e| !e.finished)
            .map(|e| e.name)
            .ok_or_else(|| ApiError {
                status: axum::http::StatusCode::NOT_FOUND,
                message: "no unfinished saved mission to continue (GET /api/saved)".into(),
            })?,
    };
    let path = listing::find(dir, &name).ok_or_else(|| ApiError {
        status: axum::http::StatusCode::NOT_FOUND,
        message: format!("name: no saved mission {name:?} (GET /api/saved)"),
    })?;
    let saved = saved_state::load(&path).map_err(|e| ApiError::bad_request(e.to_string()))?;
    if saved.finished() {
        return Err(ApiError::conflict(format!(
            "the saved mission {name:?} is finished: nothing to continue"
        )));
    }
    match (&saved.sim, real) {
        (Some(_), true) => {
            return Err(ApiError::conflict(
                "this server drives a real robot; the saved mission was simulated",
            ))
        }
        (None, false) => {
            return Err(ApiError::conflict(
                "the saved mission drove a real robot: continue it on a server with --robot",
            ))
        }
        _ => {}
    }
    let world_name = if real {
        default_world
    } else {
        saved.world.as_str()
    };
    let world = drivers::World::resolve(world_name, None)
        .map_err(|e| ApiError::bad_request(format!("the saved mission's world: {e}")))?;
    Ok(MissionSetup {
        spec: saved_state::spec::to_continue(saved, world),
        speed,
        continues: Some(name),
    })
}
