//! The REST endpoints of the operator's goal and home (documented by `/api/openapi.json`):
//! `POST/DELETE /api/mission/goto`, `POST /api/mission/explore`, `POST /api/mission/home`,
//! `PUT /api/home`, `PUT /api/mission/pose`. Behind the token like every command.

use std::sync::Arc;

use axum::body::Bytes;
use axum::extract::State;
use axum::Json;
use serde::Deserialize;

use super::api::ask;
use super::error::ApiError;
use super::mission_thread::{Control, OperatorCommand};
use super::setup::parse_body;
use super::status::MissionStatus;
use super::AppState;

/// `{x, y, theta?}` in the map, metres and radians.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseRequest {
    x: Option<f64>,
    y: Option<f64>,
    theta: Option<f64>,
}

impl PoseRequest {
    fn xy(&self) -> Result<(f64, f64), ApiError> {
        let need = |v: Option<f64>, name: &str| {
            v.ok_or_else(|| ApiError::bad_request(format!("request body: {name} is required")))
        };
        Ok((need(self.x, "x")?, need(self.y, "y")?))
    }
}

async fn command(
    state: &AppState,
    command: OperatorCommand,
) -> Result<Json<MissionStatus>, ApiError> {
    ask(state, |reply| Control::Operator(command, reply))
        .await
        .map(Json)
}

pub async fn go_to(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    let request: PoseRequest = parse_body(&bytes)?;
    let (x, y) = request.xy()?;
    let theta = request.theta;
    command(&state, OperatorCommand::GoTo { x, y, theta }).await
}

pub async fn cancel(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    command(&state, OperatorCommand::Cancel).await
}

pub async fn explore(State(state): State<Arc<AppState>>) -> Result<Json<MissionStatus>, ApiError> {
    command(&state, OperatorCommand::Explore).await
}

pub async fn return_home(
    State(state): State<Arc<AppState>>,
) -> Result<Json<MissionStatus>, ApiError> {
    command(&state, OperatorCommand::ReturnHome).await
}

pub async fn set_home(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    command(&state, OperatorCommand::SetHome(pose_of(&bytes)?)).await
}

/// Where the robot stands on the known map, when its first scan did not find it there
/// (rviz's "2D Pose Estimate"); `theta` defaults to 0.
pub async fn set_pose(
    State(state): State<Arc<AppState>>,
    bytes: Bytes,
) -> Result<Json<MissionStatus>, ApiError> {
    command(&state, OperatorCommand::SetPose(pose_of(&bytes)?)).await
}

/// A `PoseRequest` body as a pose; `theta` defaults to 0.
fn pose_of(bytes: &Bytes) -> Result<drivers::Pose2, ApiError> {
    let request: PoseRequest = parse_body(bytes)?;
    let (x, y) = request.xy()?;
    Ok(drivers::Pose2::new(x, y, request.theta.unwrap_or(0.0)))
}
