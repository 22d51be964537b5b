//! `POST /api/mission/start` with `known_map`: a new mission on the map of a saved one
//! (`GET /api/saved`), the robot told where it stands in it or found there by its first scan
//! (`engine::PoseOnMap`). The name is only looked up among the state directory's own
//! folders, and the files are read off the runtime's workers.

use serde::Deserialize;

use super::error::ApiError;
use super::setup::{MissionSetup, StartRequest};
use super::AppState;
use crate::saved_state::{self, listing};

/// `known_map` of a start request.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnownMapRequest {
    /// The saved mission whose map to start on (`GET /api/saved`).
    pub name: String,
    /// Where the robot stands in that map; left out, its first scan is matched against the
    /// map, and the mission waits for `PUT /api/mission/pose` when no place or two fit.
    pub pose: Option<MapPose>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapPose {
    pub x: f64,
    pub y: f64,
    #[serde(default)]
    pub theta: f64,
}

/// Makes `setup` (checked from `request`) start on the known map `request.known_map` names.
pub async fn start_on(
    state: &AppState,
    request: &StartRequest,
    known: &KnownMapRequest,
    setup: &mut MissionSetup,
) -> Result<(), ApiError> {
    let dir = state.config.state_dir.clone().ok_or_else(|| {
        ApiError::conflict(
            "known_map: this server keeps no saved missions (started with --no-save)",
        )
    })?;
    let name = known.name.clone();
    let saved = tokio::task::spawn_blocking(move || {
        let path = listing::find(&dir, &name).ok_or_else(|| ApiError {
            status: axum::http::StatusCode::NOT_FOUND,
            message: format!("known_map.name: no saved mission {name:?} (GET /api/saved)"),
        })?;
        saved_state::load(&path)
            .map_err(|e| ApiError::bad_request(format!("known_map.name {name:?}: {e}")))
    })
    .await
    .map_err(|_| ApiError::internal("reading the saved mission failed"))??;
    let name = &known.name;
    match (&saved.sim, state.robot.is_some()) {
        (Some(_), true) => {
            return Err(ApiError::conflict(format!(
                "known_map: {name:?} is a simulated building's map; this server drives a real robot"
            )))
        }
        (None, false) => {
            return Err(ApiError::conflict(format!(
                "known_map: {name:?} is a real building's map; this server drives the simulator"
            )))
        }
        _ => {}
    }
    if state.robot.is_none() {
        // The simulated robot drives in the building the map is of.
        if let Some(w) = request.world.as_deref().filter(|w| *w != saved.world) {
            return Err(ApiError::bad_request(format!(
                "world: the known map {name:?} is of {:?}, not {w:?}",
                saved.world
            )));
        }
        setup.spec.world = drivers::World::resolve(&saved.world, None)
            .map_err(|e| ApiError::bad_request(format!("known_map: its world: {e}")))?;
    }
    let at = match known.pose {
        Some(p) => {
            let pose = drivers::Pose2::new(p.x, p.y, p.theta);
            let max = engine::explorer::MAX_POSE_COORD_M;
            if !pose.is_finite() || p.x.abs() > max || p.y.abs() > max {
                return Err(ApiError::bad_request(format!(
                    "known_map.pose: ({}, {}, {}) is not finite or too far out",
                    p.x, p.y, p.theta
                )));
            }
            engine::PoseOnMap::Told(pose)
        }
        None => engine::PoseOnMap::Locate,
    };
    let zones = request.zones.is_some().then(|| setup.spec.zones.clone());
    saved_state::spec::on_known_map(saved, &mut setup.spec, at)
        .map_err(|e| ApiError::bad_request(format!("known_map: {e}")))?;
    // The request's own zones, when it gave some, in place of the map's.
    if let Some(zones) = zones {
        setup.spec.zones = zones;
    }
    Ok(())
}
