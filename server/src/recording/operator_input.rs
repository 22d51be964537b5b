//! What the operator changed on a running engine, as the mission log keeps it
//! (`/engine/operator`, docs/mcap.md): the zones, the parameters, a goal, home, the
//! corrections of the map. A replay
//! applies each at the frame it first applied to on the server, so that a mission the
//! operator steered replays to the same decisions. (The weights have their channel of
//! their own, `/engine/weights`, older than this one.)

use drivers::Pose2;
use engine::map::zones::Zone;
use engine::parameters::ParameterChanges;
use engine::rooms::RoomCorrection;
use engine::Engine;
use serde::{Deserialize, Serialize};

/// One change the operator made.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum OperatorInput {
    /// The whole set of zones after an edit.
    Zones {
        zones: Vec<Zone>,
    },
    Parameters {
        changes: ParameterChanges,
    },
    GoTo {
        x: f64,
        y: f64,
        theta: Option<f64>,
    },
    CancelGoal,
    Explore,
    ReturnHome,
    SetHome {
        pose: Pose2,
    },
    /// Where the robot stands on a known map its first scan did not find it on.
    SetPose {
        pose: Pose2,
    },
    /// The operator's corrections of the map (docs/operator.md, "Correcting the map").
    DeleteObject {
        id: u64,
    },
    ConfirmObject {
        id: u64,
    },
    RelabelObject {
        id: u64,
        label: String,
    },
    /// A room correction, with the ids of the rooms it named in the segmentation the
    /// operator saw.
    CorrectRooms {
        correction: RoomCorrection,
        ids: [u16; 2],
    },
}

impl OperatorInput {
    /// Applies the change as the server did; `Err` says why the engine refused it (a log
    /// whose replay diverged, or one not written by us).
    pub fn apply(&self, engine: &mut Engine) -> Result<(), String> {
        match self {
            Self::Zones { zones } => engine.set_zones(zones.clone()).map_err(|e| e.to_string()),
            Self::Parameters { changes } => engine
                .set_parameters(changes)
                .map(|_| ())
                .map_err(|e| e.to_string()),
            Self::GoTo { x, y, theta } => engine.go_to(*x, *y, *theta).map_err(|e| e.to_string()),
            Self::CancelGoal => engine.cancel_goal().map_err(|e| e.to_string()),
            Self::Explore => engine.resume_exploration().map_err(|e| e.to_string()),
            Self::ReturnHome => engine.return_home().map_err(|e| e.to_string()),
            Self::SetHome { pose } => engine.set_home(*pose).map_err(|e| e.to_string()),
            Self::SetPose { pose } => engine.set_pose_in_map(*pose).map_err(|e| e.to_string()),
            Self::DeleteObject { id } => corrected(engine.delete_object(*id)),
            Self::ConfirmObject { id } => corrected(engine.confirm_object(*id)),
            Self::RelabelObject { id, label } => corrected(engine.relabel_object(*id, label)),
            Self::CorrectRooms { correction, ids } => {
                corrected(engine.correct_rooms(correction.clone(), *ids))
            }
        }
    }
}

fn corrected<T>(result: Result<T, engine::MapCorrectionError>) -> Result<(), String> {
    result.map(|_| ()).map_err(|e| e.to_string())
}

/// An operator's change, in force from frame `seq` (the next the engine handles) on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OperatorInputMsg {
    pub seq: u64,
    pub t_s: f64,
    pub input: OperatorInput,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inputs_round_trip_through_their_json() {
        let inputs = [
            OperatorInput::Zones { zones: Vec::new() },
            OperatorInput::Parameters {
                changes: ParameterChanges {
                    camera_coverage_goal: Some(0.9),
                    ..Default::default()
                },
            },
            OperatorInput::GoTo {
                x: 1.0,
                y: -2.0,
                theta: None,
            },
            OperatorInput::CancelGoal,
            OperatorInput::Explore,
            OperatorInput::ReturnHome,
            OperatorInput::SetHome {
                pose: Pose2::new(1.0, 2.0, 0.5),
            },
            OperatorInput::SetPose {
                pose: Pose2::new(-1.0, 2.5, 3.0),
            },
            OperatorInput::RelabelObject {
                id: 3,
                label: "chair".into(),
            },
            OperatorInput::CorrectRooms {
                correction: RoomCorrection::Split {
                    from_m: [0.0, 1.0],
                    to_m: [2.0, 1.0],
                },
                ids: [4, 4],
            },
        ];
        for input in inputs {
            let msg = OperatorInputMsg {
                seq: 7,
                t_s: 1.5,
                input,
            };
            let json = serde_json::to_string(&msg).unwrap();
            assert_eq!(
                serde_json::from_str::<OperatorInputMsg>(&json).unwrap(),
                msg
            );
        }
    }
}
