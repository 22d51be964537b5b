//! The operator's marks as a `foxglove.SceneUpdate` on `/operator`: the zones (keep-outs red,
//! the boundary blue, each outline labelled), home (a green arrow) and the operator's goal
//! (a blue arrow, labelled with its status), as the page draws them.

use ::foxglove::schemas::line_primitive::Type as LineType;
use ::foxglove::schemas::{
    ArrowPrimitive, LinePrimitive, SceneEntity, SceneUpdate, TextPrimitive, Timestamp,
};

use super::geometry::{colour, point, pose_2d};
use drivers::Pose2;
use engine::map::zones::{Zone, ZoneKind};
use engine::{GoalStatus, OperatorGoal};

/// What the operator put on the map, as the engine holds it now.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OperatorMarks {
    pub zones: Vec<Zone>,
    pub home: Option<Pose2>,
    pub goal: Option<OperatorGoal>,
}

impl OperatorMarks {
    pub fn of(engine: &engine::Engine) -> Self {
        Self {
            zones: engine.zones().to_vec(),
            home: engine.home(),
            goal: engine.operator_goal(),
        }
    }
}

const KEEP_OUT: [u8; 3] = [255, 77, 77];
const BOUNDARY: [u8; 3] = [80, 140, 255];
const HOME: [u8; 3] = [74, 222, 128];
const GOAL: [u8; 3] = [56, 189, 248];

/// One entity, replaced as a whole (zones come and go by id).
pub fn operator_update(marks: &OperatorMarks, timestamp: Timestamp) -> SceneUpdate {
    let mut lines = Vec::with_capacity(marks.zones.len());
    let mut texts = Vec::with_capacity(marks.zones.len() + 2);
    for zone in &marks.zones {
        let (rgb, name) = match zone.kind {
            ZoneKind::KeepOut => (KEEP_OUT, "keep-out"),
            ZoneKind::Boundary => (BOUNDARY, "boundary"),
        };
        lines.push(LinePrimitive {
            r#type: LineType::LineLoop as i32,
            pose: Some(pose_2d(0.0, 0.0, 0.0, 0.0)),
            thickness: 3.0,
            scale_invariant: true,
            points: zone
                .vertices_in_map
                .iter()
                .map(|&[x, y]| point(x, y, 0.06))
                .collect(),
            color: Some(colour(rgb, 0.95)),
            ..LinePrimitive::default()
        });
        if let Some(&[x, y]) = zone.vertices_in_map.first() {
            texts.push(label(x, y, rgb, format!("{name} {}", zone.id)));
        }
    }
    let mut arrows = Vec::with_capacity(2);
    if let Some(home) = marks.home {
        arrows.push(arrow(home.x, home.y, home.theta, HOME));
        texts.push(label(home.x, home.y, HOME, "home".into()));
    }
    if let Some(goal) = marks.goal {
        arrows.push(arrow(goal.x, goal.y, goal.theta.unwrap_or(0.0), GOAL));
        let status = match goal.status {
            GoalStatus::Driving => "driving",
            GoalStatus::Reached => "reached",
            GoalStatus::Failed => "failed",
            GoalStatus::Cancelled => "cancelled",
        };
        texts.push(label(
            goal.x,
            goal.y,
            GOAL,
            format!("operator's goal ({status})"),
        ));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp),
            frame_id: "map".into(),
            id: "operator".into(),
            lines,
            arrows,
            texts,
            ..SceneEntity::default()
        }],
    }
}

fn label(x: f64, y: f64, rgb: [u8; 3], text: String) -> TextPrimitive {
    TextPrimitive {
        pose: Some(pose_2d(x, y, 0.35, 0.0)),
        billboard: true,
        font_size: 12.0,
        scale_invariant: true,
        color: Some(colour(rgb, 1.0)),
        text,
    }
}

fn arrow(x: f64, y: f64, yaw_rad: f64, rgb: [u8; 3]) -> ArrowPrimitive {
    ArrowPrimitive {
        pose: Some(pose_2d(x, y, 0.05, yaw_rad)),
        shaft_length: 0.35,
        shaft_diameter: 0.06,
        head_length: 0.15,
        head_diameter: 0.16,
        color: Some(colour(rgb, 1.0)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_zone_is_an_outline_and_home_and_goal_are_arrows() {
        let marks = OperatorMarks {
            zones: vec![
                Zone {
                    id: 1,
                    kind: ZoneKind::KeepOut,
                    vertices_in_map: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]],
                },
                Zone {
                    id: 2,
                    kind: ZoneKind::Boundary,
                    vertices_in_map: vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
                },
            ],
            home: Some(Pose2::new(2.0, 2.0, 0.0)),
            goal: None,
        };
        let update = operator_update(&marks, Timestamp::new(1, 0));
        let entity = &update.entities[0];
        assert_eq!(entity.lines.len(), 2);
        assert_eq!(entity.lines[1].points.len(), 4);
        assert_eq!(entity.arrows.len(), 1);
        let texts: Vec<&str> = entity.texts.iter().map(|t| t.text.as_str()).collect();
        assert_eq!(texts, ["keep-out 1", "boundary 2", "home"]);
    }
}
