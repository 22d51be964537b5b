//! The stream's messages (docs/websocket.md): JSON text messages and binary map tiles.

use serde::Serialize;

use super::page_config::PageConfig;
use super::status::MissionStatus;
use crate::export::semantic_map::ObjectExport;
use crate::runner::SeriesSample;
use engine::rooms::{Door, Room};
use engine::{CandidateSource, Dominant};

pub const PROTOCOL: u32 = 1;

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GridMsg {
    pub resolution_m: f64,
    pub origin_m: [f64; 2],
    pub width: usize,
    pub height: usize,
    pub tile_size: usize,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseMsg {
    pub t: f64,
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub pan_rad: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateMsg {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub s_obj: f64,
    pub s_map: f64,
    pub s_dist: f64,
    pub score: f64,
    pub dominant: Dominant,
    pub source: CandidateSource,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DecisionMsg {
    pub t: f64,
    pub seq: u64,
    pub candidates: Vec<CandidateMsg>,
    pub chosen: Option<usize>,
    pub goal: Option<PoseXy>,
    pub frontiers: Vec<Vec<[f64; 2]>>,
    /// The global tour's stops in order (region centroids, metres); empty for `--planner paper`.
    pub tour: Vec<[f64; 2]>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PoseXy {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct RoomsMsg {
    pub rooms: Vec<Room>,
    pub doors: Vec<Door>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    MissionStarted,
    PhaseChanged,
    GoalReached,
    GoalAbandoned,
    /// A goal turned out to lie too close to an obstacle.
    GoalInvalidated,
    /// No goals in an area any more (a goal there failed).
    AreaBlacklisted,
    /// No paths through a gap any more (it closed in front of the robot).
    PassageClosed,
    /// The operator's exploration boundary or keep-out zones changed.
    ZonesChanged,
    SweepStarted,
    SweepDone,
    ObjectFound,
    /// Two tracks of one object fused.
    ObjectsMerged,
    ObjectRemoved,
    /// The improvement phase set off for / finished a viewing position.
    VisitStarted,
    VisitDone,
    ExplorationEnded,
    MissionPaused,
    MissionResumed,
    MissionStopped,
    MissionFinished,
    /// A run of failed scan matches began (odometry is trusted meanwhile).
    LocalizationFailed,
    /// The robot was found on the known map by its first scan / was not: the mission waits
    /// for the operator to say where it is (`PUT /api/mission/pose`).
    Located,
    NotLocated,
    /// The operator said where the robot stands on the known map.
    PoseSet,
    /// The emergency stop was engaged / released.
    EstopEngaged,
    EstopReleased,
    /// A robot link went down or a sensor silent: the mission waits for it.
    RobotFault,
    /// Every link is up again: the mission goes on.
    RobotRecovered,
    /// A device reports what the operator must know, the robot still running: a low
    /// battery, firmware fault flags.
    RobotWarning,
    Resync,
    /// The operator sent the robot to a point or home: exploration waits.
    OperatorGoalSet,
    /// The operator's goal (or home) was reached / given up on the way.
    OperatorGoalReached,
    OperatorGoalFailed,
    /// The operator stopped the robot short of its goal.
    OperatorGoalCancelled,
    /// The operator cleared the goal: exploration goes on.
    ExplorationResumed,
    /// An exploration goal given up for the operator's.
    GoalInterrupted,
    /// The operator set the dock.
    HomeSet,
    /// The mission's work is done: the robot drives home (or cannot).
    ReturningHome,
    /// The operator changed parameters (`PATCH /api/parameters`).
    ParametersChanged,
    /// The operator's corrections of the map (docs/operator.md, "Correcting the map").
    ObjectDeleted,
    ObjectConfirmed,
    ObjectRelabelled,
    RoomRenamed,
    RoomsMerged,
    RoomSplit,
}

/// Who an event comes from: the operator's commands and corrections, the engine's findings
/// and decisions, or the server's own (robot links, the stream).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventSource {
    Operator,
    Engine,
    Server,
}

impl EventKind {
    pub fn source(self) -> EventSource {
        use EventKind as K;
        match self {
            K::MissionStarted
            | K::MissionPaused
            | K::MissionResumed
            | K::MissionStopped
            | K::EstopEngaged
            | K::EstopReleased
            | K::ZonesChanged
            | K::OperatorGoalSet
            | K::OperatorGoalCancelled
            | K::ExplorationResumed
            | K::HomeSet
            | K::ObjectDeleted
            | K::ObjectConfirmed
            | K::ObjectRelabelled
            | K::RoomRenamed
            | K::RoomsMerged
            | K::RoomSplit
            | K::ParametersChanged
            | K::PoseSet => EventSource::Operator,
            K::RobotFault | K::RobotRecovered | K::RobotWarning | K::Resync => EventSource::Server,
            _ => EventSource::Engine,
        }
    }
}

/// One line of the mission's events; written `{t, kind, source, message}`, the source
/// following from the kind.
#[derive(Debug, Clone, PartialEq)]
pub struct EventMsg {
    pub t: f64,
    pub kind: EventKind,
    pub message: String,
}

impl Serialize for EventMsg {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut s = serializer.serialize_struct("EventMsg", 4)?;
        s.serialize_field("t", &self.t)?;
        s.serialize_field("kind", &self.kind)?;
        s.serialize_field("source", &self.kind.source())?;
        s.serialize_field("message", &self.message)?;
        s.end()
    }
}

/// Every text message, tagged by `type`.
#[derive(Debug, Clone, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Message<'a> {
    Hello {
        protocol: u32,
        server: &'a str,
        config: &'a PageConfig,
    },
    Snapshot {
        mission: &'a MissionStatus,
        grid: GridMsg,
        pose: Option<PoseMsg>,
        trail: &'a [[f64; 2]],
        decision: Option<&'a DecisionMsg>,
        path: &'a [[f64; 2]],
        objects: &'a [ObjectExport],
        rooms: &'a RoomsMsg,
        series: &'a [SeriesSample],
        /// The mission's latest events, oldest first, up to this publication.
        events: &'a [EventMsg],
    },
    SnapshotDone,
    Grid(GridMsg),
    Pose(PoseMsg),
    Trail {
        points: &'a [[f64; 2]],
    },
    /// The whole trail again: an optimisation of the map moved it (replaces the trail).
    TrailMoved {
        points: &'a [[f64; 2]],
    },
    Decision(&'a DecisionMsg),
    Path {
        points: &'a [[f64; 2]],
    },
    Objects {
        objects: &'a [ObjectExport],
    },
    Rooms(&'a RoomsMsg),
    Mission(&'a MissionStatus),
    Event(&'a EventMsg),
    Pong,
}

impl Message<'_> {
    pub fn to_json(&self) -> String {
        // Serialising these plain structs cannot fail (no maps with non-string keys, no
        // custom serialisers that error); an empty object would still be valid JSON.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_string())
    }
}

/// Layer byte of a binary tile frame.
pub const LAYER_OCCUPANCY: u8 = 0;
pub const LAYER_VIEW: u8 = 1;
pub const TILE_HEADER_BYTES: usize = 12;

/// One tile of one layer as a binary frame: the 12-byte header, then the cells, bottom row
/// first. `cells` is the whole layer, `width` cells per row.
pub fn tile_frame(
    layer: u8,
    cells: &[u8],
    width: usize,
    tile_size: usize,
    tx: usize,
    ty: usize,
) -> Vec<u8> {
    let height = cells.len() / width.max(1);
    let (x0, y0) = (tx * tile_size, ty * tile_size);
    let w = tile_size.min(width.saturating_sub(x0));
    let h = tile_size.min(height.saturating_sub(y0));
    let mut out = Vec::with_capacity(TILE_HEADER_BYTES + w * h);
    out.push(layer);
    out.push(0);
    for v in [tx, ty, w, h] {
        out.extend_from_slice(&(v as u16).to_le_bytes());
    }
    out.extend_from_slice(&[0, 0]);
    for row in y0..y0 + h {
        out.extend_from_slice(&cells[row * width + x0..row * width + x0 + w]);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tile_frames_carry_their_cells_bottom_row_first() {
        // 3 x 2 layer, tiles of 2: tile (1, 0) is the right column.
        let cells = [1, 2, 3, 4, 5, 6];
        let f = tile_frame(LAYER_VIEW, &cells, 3, 2, 1, 0);
        assert_eq!(
            &f[..TILE_HEADER_BYTES],
            &[1, 0, 1, 0, 0, 0, 1, 0, 2, 0, 0, 0]
        );
        assert_eq!(&f[TILE_HEADER_BYTES..], &[3, 6]);
        let f = tile_frame(LAYER_OCCUPANCY, &cells, 3, 2, 0, 0);
        assert_eq!(&f[TILE_HEADER_BYTES..], &[1, 2, 4, 5]);
    }

    #[test]
    fn events_say_whose_they_are() {
        let event = |kind| EventMsg {
            t: 1.5,
            kind,
            message: "m".into(),
        };
        let json = serde_json::to_string(&event(EventKind::ObjectDeleted)).unwrap();
        assert_eq!(
            json,
            r#"{"t":1.5,"kind":"object_deleted","source":"operator","message":"m"}"#
        );
        let json = serde_json::to_string(&event(EventKind::ObjectFound)).unwrap();
        assert!(json.contains(r#""source":"engine""#), "{json}");
        let json = serde_json::to_string(&event(EventKind::RobotFault)).unwrap();
        assert!(json.contains(r#""source":"server""#), "{json}");
    }

    #[test]
    fn messages_are_tagged_json() {
        let json = Message::Pong.to_json();
        assert_eq!(json, r#"{"type":"pong"}"#);
        let config = PageConfig::new(&drivers::RobotSpec::default());
        let json = Message::Hello {
            protocol: PROTOCOL,
            server: "x",
            config: &config,
        }
        .to_json();
        assert!(json.contains(r#""type":"hello""#) && json.contains(r#""protocol":1"#));
    }
}
