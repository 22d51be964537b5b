//! The operator's zones over the API (docs/operator.md): their JSON, `GET`/`PUT /api/zones`,
//! `POST /api/zones` (one more) and `DELETE /api/zones/{id}`; the mission thread applies each
//! edit to the engine (in effect at its next decision), and the status says what coverage is
//! relative to and, on the simulator, whether the true footprint ever overlapped a keep-out.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::{Path, State};
use axum::Json;
use engine::map::zones::{Zone, ZoneKind};
use serde::{Deserialize, Serialize};

use super::api_ask as ask;
use super::error::ApiError;
use super::mission_thread::Control;
use super::setup::parse_body;
use super::AppState;

/// One zone as the API, the mission request, the zones file and the stream write it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneJson {
    /// Given by the server when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub id: Option<u32>,
    /// `keep_out` or `boundary`.
    pub kind: ZoneKind,
    /// Corners in order, not repeating the first: `[[x, y], ...]`, metres, map frame.
    pub polygon: Vec<[f64; 2]>,
}

/// The body of `PUT /api/zones` and the `--zones` file: `{"zones": [...]}`.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZonesBody {
    pub zones: Vec<ZoneJson>,
}

/// The body of `POST /api/zones`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddZone {
    pub kind: Option<ZoneKind>,
    pub polygon: Option<Vec<[f64; 2]>>,
}

impl From<&Zone> for ZoneJson {
    fn from(z: &Zone) -> Self {
        Self {
            id: Some(z.id),
            kind: z.kind,
            polygon: z.vertices_in_map.clone(),
        }
    }
}

/// The engine's zones from JSON ones, ids given to those without (after the largest one),
/// checked as a set: the error names `zones[i]` and the field.
pub fn to_zones(list: &[ZoneJson]) -> Result<Vec<Zone>, String> {
    let mut next = list.iter().filter_map(|z| z.id).max().unwrap_or(0);
    let zones: Vec<Zone> = list
        .iter()
        .map(|z| Zone {
            id: z.id.unwrap_or_else(|| {
                next = next.saturating_add(1);
                next
            }),
            kind: z.kind,
            vertices_in_map: z.polygon.clone(),
        })
        .collect();
    engine::map::zones::validate(&zones).map_err(|e| e.to_string())?;
    Ok(zones)
}

/// What the status says of the zones.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct ZonesStatus {
    pub zones: Vec<ZoneJson>,
    /// `boundary` when a boundary is set (the coverage figures are of the true floor inside
    /// it), else `world`.
    pub coverage_region: &'static str,
    /// Simulator only: steps at which the true footprint overlapped a keep-out polygon.
    pub keep_out_entries: Option<u64>,
}

/// A change the mission thread applies to the engine's zones.
#[derive(Debug, Clone)]
pub enum ZoneEdit {
    Replace(Vec<Zone>),
    Add {
        kind: ZoneKind,
        polygon: Vec<[f64; 2]>,
    },
    Remove(u32),
}

impl ZoneEdit {
    /// The zones after the edit of `current`, or why not (404 for an unknown id).
    pub fn apply(self, current: &[Zone]) -> Result<Vec<Zone>, ApiError> {
        match self {
            Self::Replace(zones) => Ok(zones),
            Self::Add { kind, polygon } => {
                let id = current
                    .iter()
                    .map(|z| z.id)
                    .max()
                    .unwrap_or(0)
                    .saturating_add(1);
                let mut zones = current.to_vec();
                zones.push(Zone {
                    id,
                    kind,
                    vertices_in_map: polygon,
                });
                Ok(zones)
            }
            Self::Remove(id) => {
                if !current.iter().any(|z| z.id == id) {
                    return Err(ApiError {
                        status: axum::http::StatusCode::NOT_FOUND,
                        message: format!("id: no zone {id}"),
                    });
                }
                Ok(current.iter().filter(|z| z.id != id).cloned().collect())
            }
        }
    }
}

/// `GET /api/zones`: the zones in effect (none without a mission).
pub async fn get_zones(State(state): State<Arc<AppState>>) -> Json<ZonesBody> {
    let live = state.live.borrow().clone();
    Json(ZonesBody {
        zones: live.status.zones.zones.clone(),
    })
}

/// `PUT /api/zones`: replaces every zone.
pub async fn put_zones(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<ZonesBody>, ApiError> {
    let body: ZonesBody = parse_body(&bytes)?;
    let zones = to_zones(&body.zones).map_err(ApiError::bad_request)?;
    edit(&state, ZoneEdit::Replace(zones)).await
}

/// `POST /api/zones`: one more zone; the answer lists them all, the new one last.
pub async fn post_zone(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<ZonesBody>, ApiError> {
    let body: AddZone = parse_body(&bytes)?;
    let kind = body
        .kind
        .ok_or_else(|| ApiError::bad_request("kind: missing (keep_out or boundary)"))?;
    let polygon = body
        .polygon
        .ok_or_else(|| ApiError::bad_request("polygon: missing ([[x, y], ...], metres)"))?;
    edit(&state, ZoneEdit::Add { kind, polygon }).await
}

/// `DELETE /api/zones/{id}`.
pub async fn delete_zone(
    State(state): State<Arc<AppState>>,
    Path(id): Path<String>,
) -> Result<Json<ZonesBody>, ApiError> {
    let id: u32 = id
        .parse()
        .map_err(|_| ApiError::bad_request(format!("id: {id:?} is not a zone id")))?;
    edit(&state, ZoneEdit::Remove(id)).await
}

async fn edit(state: &AppState, edit: ZoneEdit) -> Result<Json<ZonesBody>, ApiError> {
    let zones = ask(state, |reply| Control::Zones(edit, reply)).await?;
    Ok(Json(ZonesBody {
        zones: zones.iter().map(ZoneJson::from).collect(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_given_after_the_largest_and_errors_name_the_zone() {
        let body: ZonesBody = serde_json::from_str(
            r#"{"zones": [{"kind": "keep_out", "polygon": [[0,0],[1,0],[1,1]]},
                           {"id": 7, "kind": "boundary", "polygon": [[0,0],[5,0],[5,5],[0,5]]}]}"#,
        )
        .unwrap();
        let zones = to_zones(&body.zones).unwrap();
        assert_eq!((zones[0].id, zones[1].id), (8, 7));
        let bad: ZonesBody = serde_json::from_str(
            r#"{"zones": [{"kind": "keep_out", "polygon": [[0,0],[1,0],[1,1]]},
                           {"kind": "keep_out", "polygon": [[0,0],[1,0]]}]}"#,
        )
        .unwrap();
        let e = to_zones(&bad.zones).unwrap_err();
        assert!(e.starts_with("zones[1].polygon"), "{e}");
        let removed = ZoneEdit::Remove(3).apply(&zones).unwrap_err();
        assert_eq!(removed.status, axum::http::StatusCode::NOT_FOUND);
        let added = ZoneEdit::Add {
            kind: ZoneKind::KeepOut,
            polygon: vec![[2.0, 2.0], [3.0, 2.0], [3.0, 3.0]],
        }
        .apply(&zones)
        .unwrap();
        assert_eq!(added.last().map(|z| z.id), Some(9));
    }
}

/// The zones' part of a served mission: the keep-outs watched against the simulator's true
/// pose, and the truth inside the boundary (the coverage figures' region).
#[derive(Debug, Clone, Default)]
pub(super) struct MissionZones {
    pub(super) watch: Option<crate::runner::zones::KeepOutWatch>,
    /// The boundary the bounded truth was built for, and the truth inside it.
    pub(super) bounded: Option<(Zone, drivers::TruthGrid)>,
}

impl super::served::Mission {
    /// Applies `edit` to the engine's zones (checked there as a set), from its next decision.
    pub(super) fn edit_zones(&mut self, edit: ZoneEdit) -> Result<Vec<Zone>, ApiError> {
        let zones = edit.apply(self.engine.zones())?;
        self.engine
            .set_zones(zones.clone())
            .map_err(|e| ApiError::bad_request(e.to_string()))?;
        self.setup.spec.zones = zones.clone();
        self.record_operator_input(crate::recording::operator_input::OperatorInput::Zones {
            zones: zones.clone(),
        });
        self.refresh_zones();
        // Measured again at the next publication, against the new region.
        self.last_coverage = None;
        Ok(zones)
    }

    /// The watch and the bounded truth for the engine's zones as they are now.
    pub(super) fn refresh_zones(&mut self) {
        let zones = self.engine.zones();
        let radius_m = drivers::RobotDriver::spec(self.drive.driver()).radius_m;
        let has_keep_out = zones.iter().any(|z| z.kind == ZoneKind::KeepOut);
        self.zones.watch = match (has_keep_out, self.zones.watch.take()) {
            (false, _) => None,
            // The count so far stays: an entry is an entry, whichever zones came later.
            (true, Some(mut w)) => {
                w.replace_zones(zones, radius_m);
                Some(w)
            }
            (true, None) => Some(crate::runner::zones::KeepOutWatch::new(zones, radius_m)),
        };
        let boundary = crate::runner::zones::boundary(zones).cloned();
        self.zones.bounded = match (boundary, self.drive.truth()) {
            (Some(b), Some(truth)) => {
                let inside = crate::runner::zones::bounded_truth(truth, &b);
                Some((b, inside))
            }
            _ => None,
        };
    }

    /// The truth the coverage figures are measured against: inside the boundary, if any.
    pub(super) fn coverage_truth(&self) -> Option<&drivers::TruthGrid> {
        match &self.zones.bounded {
            Some((_, inside)) => Some(inside),
            None => self.drive.truth(),
        }
    }

    pub(super) fn zones_status(&self) -> ZonesStatus {
        let zones = self.engine.zones();
        ZonesStatus {
            zones: zones.iter().map(ZoneJson::from).collect(),
            coverage_region: if crate::runner::zones::boundary(zones).is_some() {
                "boundary"
            } else {
                "world"
            },
            keep_out_entries: match (&self.zones.watch, self.drive.truth()) {
                (Some(w), Some(_)) => Some(w.entries()),
                (None, Some(_)) => Some(0),
                _ => None,
            },
        }
    }
}
