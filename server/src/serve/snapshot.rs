//! `GET /api/map.png`: the live map as a PNG. It is drawn from the last publication, so the
//! mission thread is never asked and never waits; the render thread queues the requests.

use std::sync::Arc;

use axum::extract::rejection::QueryRejection;
use axum::extract::{Query, State};
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::live::Live;
use super::AppState;
use crate::snapshot::request::SnapshotRequest;
use crate::snapshot::service::ServiceError;
use crate::snapshot::{GoalKind, MapSnapshot};

pub async fn map_png(
    State(state): State<Arc<AppState>>,
    query: Result<Query<Vec<(String, String)>>, QueryRejection>,
) -> Result<Response, ApiError> {
    // A malformed query string gets our JSON error, like every other bad request.
    let Query(query) =
        query.map_err(|e| ApiError::bad_request(format!("query: {}", e.body_text())))?;
    // The token may come in the query (see auth.rs): it is not a snapshot parameter.
    let pairs = query
        .iter()
        .filter(|(k, _)| k != "token")
        .map(|(k, v)| (k.as_str(), v.as_str()));
    let request = SnapshotRequest::from_query(pairs).map_err(ApiError::bad_request)?;
    let live = state.live.borrow().clone();
    if live.mission_id == 0 {
        return Err(ApiError::conflict("no map yet: start a mission first"));
    }
    let map = snapshot_of(&live);
    let png = state
        .render
        .render(map, request)
        .await
        .map_err(|e| match e {
            ServiceError::NothingToDraw(msg) => ApiError::conflict(msg),
            ServiceError::Busy | ServiceError::Stopped | ServiceError::Render(_) => {
                ApiError::unavailable(e.to_string())
            }
        })?;
    Ok((
        [
            (header::CONTENT_TYPE, "image/png"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        png,
    )
        .into_response())
}

/// The publication as the snapshot's map.
pub(super) fn snapshot_of(live: &Live) -> MapSnapshot {
    let decision = live.decision.as_deref();
    MapSnapshot {
        geometry: live.grid.geometry,
        occupancy: live.grid.occupancy.clone(),
        viewed: live.grid.view.clone(),
        rooms: live.rooms.rooms.clone(),
        doors: live.rooms.doors.clone(),
        trajectory: (*live.trail).clone(),
        path: (*live.path).clone(),
        candidates: decision
            .map(|d| {
                d.candidates
                    .iter()
                    .map(|c| {
                        (
                            drivers::Pose2::new(c.x, c.y, c.theta),
                            GoalKind::from(c.dominant),
                        )
                    })
                    .collect()
            })
            .unwrap_or_default(),
        goals: (*live.goals).clone(),
        robot: live
            .pose
            .as_ref()
            .map(|p| drivers::Pose2::new(p.x, p.y, p.theta)),
        objects: (*live.objects).clone(),
        zones: live
            .status
            .zones
            .zones
            .iter()
            .map(|z| engine::map::zones::Zone {
                id: z.id.unwrap_or(0),
                kind: z.kind,
                vertices_in_map: z.polygon.clone(),
            })
            .collect(),
    }
}
