//! The operator's corrections over the API (docs/operator.md, "Correcting the map"):
//! `DELETE /api/objects/{id}`, `POST /api/objects/{id}/confirm`, `PUT /api/objects/{id}/label`,
//! `PUT /api/rooms/{id}/name`, `POST /api/rooms/merge`, `POST /api/rooms/{id}/split`, and
//! `GET /api/corrections` (every correction so far). Behind the token like every command.
//!
//! A room correction names rooms by the ids of the last published segmentation; it is
//! resolved against that segmentation here (seeds, and the check that a split line divides
//! its room: work over the whole map), on a blocking thread, one at a time, and the mission
//! thread only keeps the result.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::Json;
use engine::rooms::{RoomCorrection, RoomMap};
use engine::CorrectionRecord;
use serde::{Deserialize, Serialize};

use super::api_ask as ask;
use super::error::ApiError;
use super::mission_thread::{correction_error, Control, CorrectionCommand};
use super::setup::parse_body;
use super::AppState;

/// Room corrections resolved at once: the rest wait their turn (bounded CPU).
static RESOLVING: tokio::sync::Semaphore = tokio::sync::Semaphore::const_new(1);

fn object_id(id: &str) -> Result<u64, ApiError> {
    id.parse()
        .map_err(|_| ApiError::bad_request(format!("id: {id:?} is not an object id")))
}

fn room_id(id: &str) -> Result<u16, ApiError> {
    id.parse()
        .ok()
        .filter(|&n| n > 0)
        .ok_or_else(|| ApiError::bad_request(format!("id: {id:?} is not a room id")))
}

async fn object(
    state: &AppState,
    command: CorrectionCommand,
) -> Result<Json<CorrectionRecord>, ApiError> {
    ask(state, |reply| Control::Correct(command, reply))
        .await
        .map(Json)
}

pub async fn delete_object(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<CorrectionRecord>, ApiError> {
    object(&state, CorrectionCommand::DeleteObject(object_id(&id)?)).await
}

pub async fn confirm_object(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<CorrectionRecord>, ApiError> {
    object(&state, CorrectionCommand::ConfirmObject(object_id(&id)?)).await
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LabelBody {
    label: Option<String>,
}

pub async fn relabel_object(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> Result<Json<CorrectionRecord>, ApiError> {
    let id = object_id(&id)?;
    let body: LabelBody = parse_body(&bytes)?;
    let label = body
        .label
        .ok_or_else(|| ApiError::bad_request("request body: label is required"))?;
    object(&state, CorrectionCommand::RelabelObject(id, label)).await
}

/// Resolves a room correction against the last published rooms, then has the mission
/// thread keep it.
async fn rooms(
    state: &AppState,
    ids: [u16; 2],
    resolve: impl FnOnce(&RoomMap) -> Result<RoomCorrection, engine::rooms::RoomCorrectionError>
        + Send
        + 'static,
) -> Result<Json<CorrectionRecord>, ApiError> {
    let live = state.live.borrow().clone();
    if live.mission_id == 0 {
        return Err(ApiError::conflict("no mission: start one first"));
    }
    let _turn = RESOLVING
        .acquire()
        .await
        .map_err(|_| ApiError::unavailable("the server is shutting down"))?;
    let map = live.export.rooms.clone();
    let correction = tokio::task::spawn_blocking(move || resolve(&map))
        .await
        .map_err(|_| ApiError::internal("resolving the room correction failed"))?
        .map_err(|e| correction_error(&e.into()))?;
    let command = CorrectionCommand::Rooms {
        mission_id: live.mission_id,
        correction,
        ids,
    };
    ask(state, |reply| Control::Correct(command, reply))
        .await
        .map(Json)
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NameBody {
    name: Option<String>,
}

pub async fn rename_room(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> Result<Json<CorrectionRecord>, ApiError> {
    let id = room_id(&id)?;
    let body: NameBody = parse_body(&bytes)?;
    let name = body
        .name
        .ok_or_else(|| ApiError::bad_request("request body: name is required"))?;
    rooms(&state, [id, id], move |map| {
        RoomCorrection::rename(map, id, &name)
    })
    .await
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MergeBody {
    a: Option<u16>,
    b: Option<u16>,
}

pub async fn merge_rooms(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<CorrectionRecord>, ApiError> {
    let body: MergeBody = parse_body(&bytes)?;
    let need = |v: Option<u16>, name: &str| {
        v.ok_or_else(|| ApiError::bad_request(format!("request body: {name} is required")))
    };
    let (a, b) = (need(body.a, "a")?, need(body.b, "b")?);
    rooms(&state, [a, b], move |map| RoomCorrection::merge(map, a, b)).await
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SplitBody {
    from: Option<[f64; 2]>,
    to: Option<[f64; 2]>,
}

pub async fn split_room(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
    bytes: Bytes,
) -> Result<Json<CorrectionRecord>, ApiError> {
    let id = room_id(&id)?;
    let body: SplitBody = parse_body(&bytes)?;
    let need = |v: Option<[f64; 2]>, name: &str| {
        v.ok_or_else(|| ApiError::bad_request(format!("request body: {name} is required")))
    };
    let (from, to) = (need(body.from, "from")?, need(body.to, "to")?);
    rooms(&state, [id, id], move |map| {
        RoomCorrection::split(map, id, from, to)
    })
    .await
}

/// `GET /api/corrections`.
#[derive(Debug, Clone, Serialize)]
pub struct CorrectionsBody {
    pub corrections: Vec<CorrectionRecord>,
}

pub async fn list(State(state): State<Arc<AppState>>) -> Json<CorrectionsBody> {
    let live = state.live.borrow().clone();
    Json(CorrectionsBody {
        corrections: live.export.corrections.to_vec(),
    })
}
