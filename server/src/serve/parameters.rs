//! The operator's parameters (`engine::parameters`): `GET /api/parameters` describes them
//! (unit, range, explanation) with the values in force, `PATCH /api/parameters` changes some
//! of them on the running mission, from its next decision on. Each change is an event of the
//! operator's and goes into the mission's log, for a replay to apply at the same frame.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::State;
use axum::Json;
use engine::parameters::{ParameterChanges, ParameterInfo, Parameters};
use serde::Serialize;

use super::api::ask;
use super::error::ApiError;
use super::messages::EventKind;
use super::mission_thread::Control;
use super::served::Mission;
use super::setup::parse_body;
use super::status::MissionStatus;
use super::AppState;
use crate::recording::operator_input::OperatorInput;

/// `GET /api/parameters`.
#[derive(Debug, Serialize)]
pub struct ParametersReply {
    pub parameters: Vec<ParameterInfo>,
    /// In force on the current (or last) mission; `null` before the first.
    pub values: Option<Parameters>,
}

pub async fn get_parameters(State(state): State<Arc<AppState>>) -> Json<ParametersReply> {
    let values = state.live.borrow().status.parameters;
    Json(ParametersReply {
        parameters: state.page_config.parameters.clone(),
        values,
    })
}

pub async fn patch_parameters(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    let changes: ParameterChanges = parse_body(&bytes)?;
    if changes.is_empty() {
        return Err(ApiError::bad_request(
            "request body: nothing to change (see GET /api/parameters for the names)",
        ));
    }
    ask(&state, |reply| Control::Parameters(changes, reply))
        .await
        .map(Json)
}

impl Mission {
    /// Applies the operator's `changes` (all or none), logs them, and says what changed.
    pub(super) fn set_parameters(
        &mut self,
        changes: &ParameterChanges,
    ) -> Result<Option<(EventKind, String)>, ApiError> {
        let before = self.engine.parameters();
        let after = self
            .engine
            .set_parameters(changes)
            .map_err(|e| ApiError::bad_request(format!("request body: {e}")))?;
        self.record_operator_input(OperatorInput::Parameters { changes: *changes });
        Ok(Some((
            EventKind::ParametersChanged,
            format!("operator: {}", describe(&before, &after)),
        )))
    }
}

/// The changed values, `name old → new`, or that nothing changed.
fn describe(before: &Parameters, after: &Parameters) -> String {
    let number = |name: &str, unit: &str, a: f64, b: f64| {
        (a != b).then(|| format!("{name} {a} → {b}{unit}"))
    };
    let sweep = (before.sweep_policy != after.sweep_policy).then(|| {
        let name = |p| {
            serde_json::to_value(p)
                .ok()
                .and_then(|v| v.as_str().map(str::to_owned))
        };
        format!(
            "sweep_policy {} → {}",
            name(before.sweep_policy).unwrap_or_default(),
            name(after.sweep_policy).unwrap_or_default()
        )
    });
    let parts: Vec<String> = [
        number(
            "camera_coverage_goal",
            "",
            before.camera_coverage_goal,
            after.camera_coverage_goal,
        ),
        sweep,
        number(
            "max_linear_m_s",
            " m/s",
            before.max_linear_m_s,
            after.max_linear_m_s,
        ),
        number(
            "max_angular_rad_s",
            " rad/s",
            before.max_angular_rad_s,
            after.max_angular_rad_s,
        ),
        number(
            "perception_min_m",
            " m",
            before.perception_min_m,
            after.perception_min_m,
        ),
        number(
            "perception_max_m",
            " m",
            before.perception_max_m,
            after.perception_max_m,
        ),
    ]
    .into_iter()
    .flatten()
    .collect();
    if parts.is_empty() {
        "parameters set, none changed".into()
    } else {
        format!("parameters {}, from the next decision", parts.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::SweepPolicy;

    #[test]
    fn the_event_names_each_changed_value_with_its_unit() {
        let before = Parameters {
            camera_coverage_goal: 0.95,
            sweep_policy: SweepPolicy::Auto,
            max_linear_m_s: 0.4,
            max_angular_rad_s: 1.0,
            perception_min_m: 0.5,
            perception_max_m: 3.0,
        };
        let after = Parameters {
            max_linear_m_s: 0.25,
            sweep_policy: SweepPolicy::Never,
            ..before
        };
        assert_eq!(
            describe(&before, &after),
            "parameters sweep_policy auto → never, max_linear_m_s 0.4 → 0.25 m/s, from the next decision"
        );
        assert_eq!(describe(&before, &before), "parameters set, none changed");
    }
}
