//! The mission's commands as Foxglove services (JSON request and response), through the very
//! handlers of the REST API (`serve/api.rs`): the same request bodies, the same checks, the
//! same `Control` queue to the mission thread (a full queue is an error, never a wait), and
//! for the emergency stop the latch engaged first, from the handler's own task.

use std::sync::Arc;

use ::foxglove::websocket::service::{Request, Service, ServiceSchema};
use axum::body::Bytes;
use axum::extract::State;

use crate::serve::api;
use crate::serve::error::ApiError;
use crate::serve::status::MissionStatus;
use crate::serve::AppState;

/// The services' request and response encoding.
pub const ENCODING: &str = "json";

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    Start,
    Stop,
    Pause,
    Resume,
    Estop,
    Release,
}

impl Command {
    pub const ALL: [Command; 6] = [
        Command::Start,
        Command::Stop,
        Command::Pause,
        Command::Resume,
        Command::Estop,
        Command::Release,
    ];

    /// The service's name: the REST route's last part (`/api/mission/NAME`).
    pub fn name(self) -> &'static str {
        match self {
            Command::Start => "start",
            Command::Stop => "stop",
            Command::Pause => "pause",
            Command::Resume => "resume",
            Command::Estop => "estop",
            Command::Release => "release",
        }
    }

    /// The Foxglove service's name: `/mission/NAME`.
    pub fn service_name(self) -> String {
        format!("/mission/{}", self.name())
    }

    /// Whether the command can set the robot moving: those are offered only when the
    /// operator asks (`--foxglove-commands`), since the protocol cannot tell who calls
    /// (docs/security.md, "Foxglove"); stopping and holding are always offered.
    pub fn moves_robot(self) -> bool {
        matches!(self, Command::Start | Command::Resume | Command::Release)
    }
}

/// The services offered: the stopping ones, and with `moving` those that move the robot.
pub fn services(state: &Arc<AppState>, moving: bool) -> Vec<Service> {
    Command::ALL
        .into_iter()
        .filter(|c| moving || !c.moves_robot())
        .map(|command| {
            let state = state.clone();
            let schema = ServiceSchema::new(format!("mission_control.{}", command.name()));
            Service::builder(command.service_name(), schema).async_handler_fn(
                move |request: Request| {
                    let state = state.clone();
                    async move { call(state, command, request.into_payload()).await }
                },
            )
        })
        .collect()
}

/// Runs `command` as its REST handler does; the answer is the mission's status as JSON, an
/// error the REST error's status and message.
pub async fn call(
    state: Arc<AppState>,
    command: Command,
    payload: Bytes,
) -> Result<Vec<u8>, String> {
    let state = State(state);
    let result = match command {
        Command::Start => api::start(state, payload).await,
        Command::Stop => api::stop(state).await,
        Command::Pause => api::pause(state).await,
        Command::Resume => api::resume(state).await,
        Command::Estop => api::estop(state).await,
        Command::Release => api::release(state).await,
    };
    answer(result.map(|json| json.0))
}

fn answer(result: Result<MissionStatus, ApiError>) -> Result<Vec<u8>, String> {
    match result {
        Ok(status) => serde_json::to_vec(&status).map_err(|e| e.to_string()),
        Err(e) => Err(format!("{}: {}", e.status.as_u16(), e.message)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_stopping_commands_are_offered_by_default() {
        let stopping: Vec<_> = Command::ALL
            .into_iter()
            .filter(|c| !c.moves_robot())
            .map(Command::name)
            .collect();
        assert_eq!(stopping, ["stop", "pause", "estop"]);
        let refused = answer(Err(ApiError::unavailable("busy")));
        assert_eq!(refused, Err("503: busy".to_string()));
    }
}
