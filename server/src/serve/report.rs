//! `GET /api/mission/report`: the mission report (docs/report.md) of the current or last
//! mission, built from the last publication, so that it can be asked for mid-mission without
//! the mission thread doing anything; the picture goes through the render thread's bounded
//! queue like `/api/map.png`, and a busy or missing renderer gives a report without it.

use std::sync::Arc;

use axum::extract::State;
use axum::http::header;
use axum::response::{IntoResponse, Response};

use super::error::ApiError;
use super::live::Live;
use super::recent_events::RECENT_EVENTS;
use super::status::MissionState;
use super::AppState;
use crate::report::{
    Coverage, EventList, Figures, GoalCounts, Heading, Picture, Report, ReturnHome,
};
use engine::{GoalKind, GoalStatus};

pub async fn mission_report(State(state): State<Arc<AppState>>) -> Result<Response, ApiError> {
    let live = state.live.borrow().clone();
    if live.mission_id == 0 {
        return Err(ApiError::conflict("no mission yet: start a mission first"));
    }
    let map = super::snapshot::snapshot_of(&live);
    let picture = match state
        .render
        .render(map, crate::report::picture::request())
        .await
    {
        Ok(png) => Picture::Png(png),
        Err(e) => Picture::Unavailable(e.to_string()),
    };
    let html = crate::report::html::render(&from_live(&live, picture));
    Ok((
        [
            (header::CONTENT_TYPE, "text/html; charset=utf-8"),
            (header::CACHE_CONTROL, "no-store"),
        ],
        html,
    )
        .into_response())
}

/// The report of the mission as `live` last published it.
pub fn from_live(live: &Live, picture: Picture) -> Report {
    let status = &live.status;
    let f = &status.figures;
    let rooms = &live.export.rooms;
    let source = if status.state.is_active() {
        format!("served mission {}, so far", live.mission_id)
    } else {
        format!("served mission {}", live.mission_id)
    };
    Report {
        heading: Heading {
            world: status.world.clone(),
            strategy: status.strategy.clone(),
            planner: None,
            seed: status.seed,
            state: status.state.label().to_string(),
            source,
            robot: match status.robot.name == status.robot.driver {
                true => status.robot.name.clone(),
                false => format!("{} ({})", status.robot.name, status.robot.driver),
            },
        },
        figures: Figures {
            mission_time_s: f.sim_time_s,
            path_length_m: f.path_length_m,
            decisions: f.decisions,
            collisions: f.collisions,
            wall_time_s: None,
            improvement: None,
        },
        coverage: Coverage {
            laser: f.laser_coverage,
            camera: f.camera_coverage,
            camera_of_known: f.camera_coverage_of_known,
            free_area_m2: None,
            reachable: None,
        },
        return_home: ReturnHome {
            home_m: status.home.map(|p| [p.x, p.y]),
            // Ended: driven and taken, and (the server has no ground truth of a real robot)
            // where the engine's own estimate ended from home.
            measured: status.return_home.filter(|l| l.ended).map(|l| {
                crate::runner::return_leg::ReturnHomeReport {
                    distance_m: l.distance_m,
                    time_s: l.time_s,
                    final_error_m: l.from_home_m.unwrap_or(f64::NAN),
                    reached: l.reached,
                }
            }),
            status: Some(return_status(status)),
        },
        rooms: rooms.rooms.clone(),
        doors: rooms.doors.len(),
        objects: crate::report::rooms::place(&live.objects, rooms),
        goals: GoalCounts::new(
            live.export.goals.iter().map(|g| g.outcome),
            live.export.visits.len(),
        ),
        events: EventList {
            lines: (*live.recent_events).clone(),
            earlier: None,
            note: (live.recent_events.len() >= RECENT_EVENTS).then(|| {
                format!("the latest {RECENT_EVENTS}: the server keeps no more of a mission")
            }),
        },
        picture,
    }
}

/// The return home in words, from the operator's goal when it is home.
fn return_status(status: &super::status::MissionStatus) -> String {
    let home_goal = status
        .operator_goal
        .as_ref()
        .filter(|g| matches!(g.kind, GoalKind::Home | GoalKind::HomeAtEnd));
    match home_goal {
        Some(g) => {
            let why = if g.kind == GoalKind::HomeAtEnd {
                "at the end of the mission"
            } else {
                "on the operator's request"
            };
            let how = match g.status {
                GoalStatus::Driving => "driving home",
                GoalStatus::Reached => "reached home",
                GoalStatus::Failed => "gave up on the way home",
                GoalStatus::Cancelled => "stopped on the way home",
            };
            format!("{how}, {why}")
        }
        None if status.state == MissionState::ReturningHome => "driving home".into(),
        None => "not driven (yet)".into(),
    }
}
