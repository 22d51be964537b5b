//! The operator's corrections of the map, on the mission thread: each goes to the engine
//! (which checks it and records it as the operator's), is logged as the operator's event,
//! and a room correction has the rooms segmented again at once. Room corrections arrive
//! already resolved against the published rooms (serve/corrections.rs): the thread does no
//! segmentation work for a request.

use super::super::error::ApiError;
use super::super::messages::EventKind;
use super::MissionThread;
use crate::recording::operator_input::OperatorInput;
use engine::objects::corrections::CorrectionError;
use engine::rooms::{RoomCorrection, RoomCorrectionError};
use engine::{Correction, CorrectionRecord, MapCorrectionError};

/// A correction the operator asks for; object ids as the engine numbers them.
#[derive(Debug, Clone, PartialEq)]
pub enum CorrectionCommand {
    DeleteObject(u64),
    ConfirmObject(u64),
    RelabelObject(u64, String),
    /// Resolved against mission `mission_id`'s published rooms, in which `ids` were named.
    Rooms {
        mission_id: u64,
        correction: RoomCorrection,
        ids: [u16; 2],
    },
}

/// 404 for what is not there, 400 for a bad field, 422 for what the map cannot take.
pub fn correction_error(e: &MapCorrectionError) -> ApiError {
    let message = e.to_string();
    match e {
        MapCorrectionError::Object(CorrectionError::UnknownObject(_))
        | MapCorrectionError::Room(RoomCorrectionError::UnknownRoom(_)) => ApiError {
            status: axum::http::StatusCode::NOT_FOUND,
            message,
        },
        MapCorrectionError::Object(CorrectionError::BadLabel(_))
        | MapCorrectionError::Room(
            RoomCorrectionError::BadName(_)
            | RoomCorrectionError::BadPoint { .. }
            | RoomCorrectionError::BadLength(_),
        ) => ApiError::bad_request(message),
        _ => ApiError::unprocessable(message),
    }
}

/// The correction as the operator's event line.
fn event_line(record: &CorrectionRecord) -> (EventKind, String) {
    let p = |q: &[f64; 2]| format!("({:.2}, {:.2})", q[0], q[1]);
    match &record.correction {
        Correction::ObjectDeleted { id, label } => (
            EventKind::ObjectDeleted,
            format!("operator: deleted {label} (object {id}); the same sightings will not bring it back"),
        ),
        Correction::ObjectConfirmed { id, label } => (
            EventKind::ObjectConfirmed,
            format!("operator: confirmed {label} (object {id})"),
        ),
        Correction::ObjectRelabelled { id, from, to } => (
            EventKind::ObjectRelabelled,
            format!("operator: object {id} relabelled from {from} to {to}"),
        ),
        Correction::RoomRenamed { room, name, .. } => (
            EventKind::RoomRenamed,
            format!("operator: room {room} named {name}"),
        ),
        Correction::RoomsMerged { rooms, .. } => (
            EventKind::RoomsMerged,
            format!("operator: rooms {} and {} merged", rooms[0], rooms[1]),
        ),
        Correction::RoomSplit { room, from_m, to_m } => (
            EventKind::RoomSplit,
            format!("operator: room {room} split along {} - {} m", p(from_m), p(to_m)),
        ),
    }
}

impl MissionThread {
    pub(super) fn correct(
        &mut self,
        command: CorrectionCommand,
    ) -> Result<CorrectionRecord, ApiError> {
        let m = self
            .mission
            .as_mut()
            .ok_or_else(|| ApiError::conflict("no mission: start one first"))?;
        let engine = &mut m.engine;
        let rooms_changed = matches!(command, CorrectionCommand::Rooms { .. });
        let (record, input) = match command {
            CorrectionCommand::DeleteObject(id) => {
                (engine.delete_object(id), OperatorInput::DeleteObject { id })
            }
            CorrectionCommand::ConfirmObject(id) => (
                engine.confirm_object(id),
                OperatorInput::ConfirmObject { id },
            ),
            CorrectionCommand::RelabelObject(id, label) => (
                engine.relabel_object(id, &label),
                OperatorInput::RelabelObject { id, label },
            ),
            CorrectionCommand::Rooms {
                mission_id,
                correction,
                ids,
            } => {
                if mission_id != m.id {
                    return Err(ApiError::conflict(
                        "another mission started meanwhile: look at its rooms first",
                    ));
                }
                let input = OperatorInput::CorrectRooms {
                    correction: correction.clone(),
                    ids,
                };
                (engine.correct_rooms(correction, ids), input)
            }
        };
        let record = record.map_err(|e| correction_error(&e))?;
        // So that a replay of the log makes the same correction at the same frame.
        m.record_operator_input(input);
        if rooms_changed {
            // Segmented again at the next publication, the mission over or not.
            m.last_rooms = None;
            m.final_rooms_submitted = false;
        }
        let (kind, message) = event_line(&record);
        self.event(kind, message);
        self.publish(true);
        Ok(record)
    }
}
