//! `GET /api/map`, `/api/map.pgm` and `/api/map.yaml`: built from the last publication, so
//! the mission thread never does a request's work. The semantic map (megabytes of JSON on a
//! large floor) and the PGM are built on a blocking thread, one build of each at a time,
//! and kept for the publication they were built from: a hundred clients polling them cost
//! one build per publication (10 a second at most), and the async workers that serve the
//! e-stop stay free.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use tokio::sync::Mutex;

use super::error::ApiError;
use super::live::Live;
use super::AppState;
use crate::export::semantic_map::{MapParts, SemanticMap};

/// The last semantic map and PGM built, each with the publication it came from.
#[derive(Debug, Default)]
pub struct MapCache {
    json: BuildCache,
    pgm: BuildCache,
}

/// One kind of build, one at a time, kept for the publication it was built from.
#[derive(Debug, Default)]
struct BuildCache {
    last: Mutex<Option<Built>>,
}

#[derive(Debug)]
struct Built {
    mission_id: u64,
    version: u64,
    bytes: Bytes,
}

impl BuildCache {
    /// The bytes built from `live`, reusing the last build when it was of the same
    /// publication. The lock is held across the build: requests arriving meanwhile wait for
    /// it (asynchronously) and share it.
    async fn get(
        &self,
        live: Arc<Live>,
        build: fn(&Live) -> Result<Bytes, ApiError>,
    ) -> Result<Bytes, ApiError> {
        let mut last = self.last.lock().await;
        if let Some(b) = &*last {
            if b.mission_id == live.mission_id && b.version == live.version {
                return Ok(b.bytes.clone());
            }
        }
        let (mission_id, version) = (live.mission_id, live.version);
        let bytes = tokio::task::spawn_blocking(move || build(&live))
            .await
            .map_err(|e| ApiError::internal(format!("building the map: {e}")))??;
        *last = Some(Built {
            mission_id,
            version,
            bytes: bytes.clone(),
        });
        Ok(bytes)
    }
}

pub async fn map(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let live = published(&state)?;
    let json = state.map_cache.json.get(live, semantic_map_json).await?;
    Ok(([(header::CONTENT_TYPE, "application/json")], json).into_response())
}

pub async fn map_pgm(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let live = published(&state)?;
    let pgm = state
        .map_cache
        .pgm
        .get(live, |live| {
            Ok(Bytes::from(crate::export::map_server::pgm(
                live.grid.as_ref(),
            )))
        })
        .await?;
    Ok(([(header::CONTENT_TYPE, "image/x-portable-graymap")], pgm).into_response())
}

pub async fn map_yaml(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let live = published(&state)?;
    let yaml = crate::export::map_server::yaml(&live.grid.geometry, "map.pgm");
    Ok(([(header::CONTENT_TYPE, "application/yaml")], yaml).into_response())
}

fn published(state: &AppState) -> Result<Arc<Live>, ApiError> {
    let live = state.live.borrow().clone();
    if live.mission_id == 0 {
        return Err(ApiError::conflict("no map yet: start a mission first"));
    }
    Ok(live)
}

/// The publication as the semantic map export's JSON.
fn semantic_map_json(live: &Live) -> Result<Bytes, ApiError> {
    let e = &live.export;
    let map = SemanticMap::from_parts(&MapParts {
        world: &live.status.world,
        stamp_s: e.stamp_s,
        phase: e.phase,
        geometry: live.grid.geometry,
        occupancy: &live.grid.occupancy,
        viewed: &live.grid.view,
        rooms: &e.rooms,
        objects: &live.objects,
        trajectory: &e.trajectory,
        goals: &e.goals,
        improvement_visits: &e.visits,
        corrections: &e.corrections,
    });
    serde_json::to_vec(&map)
        .map(Bytes::from)
        .map_err(|e| ApiError::internal(format!("encoding the map: {e}")))
}
