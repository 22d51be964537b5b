//! The operator's corrections of the map, as input to the engine: delete, confirm or relabel
//! an object (`objects/corrections.rs`), rename, merge or split rooms
//! (`rooms/corrections.rs`, applied to every later segmentation, [`Engine::rooms`] and the
//! server's alike). Each is an event and an entry of [`Engine::corrections`], the operator's
//! record that the exports carry.

use serde::Serialize;

use super::{Engine, EngineEvent, TrackRemoval};
use crate::objects::corrections::CorrectionError;
use crate::objects::TrackId;
use crate::rooms::{RoomCorrection, RoomCorrectionError, RoomCorrections, RoomMap};

/// Corrections recorded at most; past them the engine refuses more (bounded memory).
pub const MAX_CORRECTIONS: usize = 1024;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapCorrectionError {
    #[error(transparent)]
    Object(#[from] CorrectionError),
    #[error(transparent)]
    Room(#[from] RoomCorrectionError),
    #[error("{MAX_CORRECTIONS} corrections already: no more are kept")]
    TooMany,
}

/// One of the operator's corrections, as recorded.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Correction {
    ObjectDeleted {
        id: TrackId,
        label: String,
    },
    ObjectConfirmed {
        id: TrackId,
        label: String,
    },
    ObjectRelabelled {
        id: TrackId,
        from: String,
        to: String,
    },
    /// `room`: its id in the segmentation the operator saw; `at_m`: the seed that names it
    /// from then on.
    RoomRenamed {
        room: u16,
        at_m: [f64; 2],
        name: String,
    },
    RoomsMerged {
        rooms: [u16; 2],
        a_m: [f64; 2],
        b_m: [f64; 2],
    },
    RoomSplit {
        room: u16,
        from_m: [f64; 2],
        to_m: [f64; 2],
    },
}

/// A correction and when (engine time) it was made. Always the operator's.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrectionRecord {
    pub t_s: f64,
    #[serde(flatten)]
    pub correction: Correction,
}

/// The operator's corrections kept by the engine.
#[derive(Debug, Clone, Default)]
pub(super) struct Corrections {
    pub(super) rooms: RoomCorrections,
    pub(super) log: Vec<CorrectionRecord>,
}

impl Engine {
    /// Every correction so far, in order.
    pub fn corrections(&self) -> &[CorrectionRecord] {
        &self.corrections.log
    }

    /// The room corrections every segmentation gets (`rooms::segment_rooms_corrected`).
    pub fn room_corrections(&self) -> &RoomCorrections {
        &self.corrections.rooms
    }

    fn record_correction(&mut self, correction: Correction) -> CorrectionRecord {
        let record = CorrectionRecord {
            t_s: self.now.now_s,
            correction,
        };
        self.corrections.log.push(record.clone());
        self.events
            .push(EngineEvent::MapCorrected(Box::new(record.clone())));
        record
    }

    fn check_room_for_more(&self) -> Result<(), MapCorrectionError> {
        if self.corrections.log.len() >= MAX_CORRECTIONS {
            return Err(MapCorrectionError::TooMany);
        }
        Ok(())
    }

    /// Deletes object `id` (a false one): gone from the map, and not started again from the
    /// same evidence (`objects/corrections.rs`).
    pub fn delete_object(&mut self, id: TrackId) -> Result<CorrectionRecord, MapCorrectionError> {
        self.check_room_for_more()?;
        let label = self.map.objects.delete_by_operator(id)?;
        self.events.push(EngineEvent::TrackRemoved {
            t_s: self.now.now_s,
            id,
            reason: TrackRemoval::Operator,
        });
        Ok(self.record_correction(Correction::ObjectDeleted { id, label }))
    }

    /// Confirms object `id`: never disproved, never visited by the improvement phase.
    pub fn confirm_object(&mut self, id: TrackId) -> Result<CorrectionRecord, MapCorrectionError> {
        self.check_room_for_more()?;
        let label = self.map.objects.confirm(id)?;
        Ok(self.record_correction(Correction::ObjectConfirmed { id, label }))
    }

    /// Gives object `id` the label `label` (and confirms it); its ellipse stays.
    pub fn relabel_object(
        &mut self,
        id: TrackId,
        label: &str,
    ) -> Result<CorrectionRecord, MapCorrectionError> {
        self.check_room_for_more()?;
        let from = self.map.objects.relabel(id, label)?;
        let to = self
            .map
            .objects
            .get(id)
            .map_or_else(String::new, |t| t.label.clone());
        Ok(self.record_correction(Correction::ObjectRelabelled { id, from, to }))
    }

    /// Keeps a room correction made against the segmentation the operator saw, in which
    /// `ids` were the rooms named (one, or the two merged), and applies it to every later
    /// segmentation.
    pub fn correct_rooms(
        &mut self,
        correction: RoomCorrection,
        ids: [u16; 2],
    ) -> Result<CorrectionRecord, MapCorrectionError> {
        self.check_room_for_more()?;
        self.corrections.rooms.push(correction.clone())?;
        let record = match correction {
            RoomCorrection::Rename { at_m, name } => Correction::RoomRenamed {
                room: ids[0],
                at_m,
                name,
            },
            RoomCorrection::Merge { a_m, b_m } => Correction::RoomsMerged {
                rooms: ids,
                a_m,
                b_m,
            },
            RoomCorrection::Split { from_m, to_m } => Correction::RoomSplit {
                room: ids[0],
                from_m,
                to_m,
            },
        };
        Ok(self.record_correction(record))
    }

    /// Calls room `id` of `rooms` (the segmentation the operator saw) `name`.
    pub fn rename_room(
        &mut self,
        rooms: &RoomMap,
        id: u16,
        name: &str,
    ) -> Result<CorrectionRecord, MapCorrectionError> {
        self.correct_rooms(RoomCorrection::rename(rooms, id, name)?, [id, id])
    }

    /// Makes rooms `a` and `b` of `rooms` one.
    pub fn merge_rooms(
        &mut self,
        rooms: &RoomMap,
        a: u16,
        b: u16,
    ) -> Result<CorrectionRecord, MapCorrectionError> {
        self.correct_rooms(RoomCorrection::merge(rooms, a, b)?, [a, b])
    }

    /// Cuts room `id` of `rooms` along the segment `from_m`-`to_m` (map frame, metres).
    pub fn split_room(
        &mut self,
        rooms: &RoomMap,
        id: u16,
        from_m: [f64; 2],
        to_m: [f64; 2],
    ) -> Result<CorrectionRecord, MapCorrectionError> {
        self.correct_rooms(RoomCorrection::split(rooms, id, from_m, to_m)?, [id, id])
    }
}
