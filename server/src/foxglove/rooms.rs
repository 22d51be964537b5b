//! The rooms and doors the room worker last found, as a `foxglove.SceneUpdate`: each room's
//! outline and a label at its centroid, each door a short bar across its width.

use ::foxglove::schemas::line_primitive::Type as LineType;
use ::foxglove::schemas::{
    CylinderPrimitive, LinePrimitive, SceneEntity, SceneUpdate, TextPrimitive, Timestamp, Vector3,
};

use super::geometry::{colour, point, pose_2d};
use crate::serve::messages::RoomsMsg;
use engine::rooms::RoomKind;

/// One entity, replaced as a whole: room ids are the segmentation's and change from one run
/// to the next.
pub fn rooms_update(rooms: &RoomsMsg, timestamp: Timestamp) -> SceneUpdate {
    let mut lines = Vec::with_capacity(rooms.rooms.len());
    let mut texts = Vec::with_capacity(rooms.rooms.len() + rooms.doors.len());
    for room in &rooms.rooms {
        let rgb = match room.kind {
            RoomKind::Room => [250, 200, 60],
            RoomKind::Corridor => [120, 200, 250],
        };
        lines.push(LinePrimitive {
            r#type: LineType::LineLoop as i32,
            pose: Some(pose_2d(0.0, 0.0, 0.0, 0.0)),
            thickness: 2.0,
            scale_invariant: true,
            points: room
                .outline_m
                .iter()
                .map(|&[x, y]| point(x, y, 0.04))
                .collect(),
            color: Some(colour(rgb, 0.9)),
            ..LinePrimitive::default()
        });
        let [x, y] = room.centroid_m;
        let kind = match room.kind {
            RoomKind::Room => "room",
            RoomKind::Corridor => "corridor",
        };
        texts.push(TextPrimitive {
            pose: Some(pose_2d(x, y, 0.3, 0.0)),
            billboard: true,
            font_size: 13.0,
            scale_invariant: true,
            color: Some(colour(rgb, 1.0)),
            // The operator's name where there is one (docs/operator.md, "Correcting the map").
            text: match &room.name {
                Some(name) => format!("{name} ({:.0} m²)", room.area_m2),
                None => format!("{kind} {} ({:.0} m²)", room.id, room.area_m2),
            },
        });
    }
    let mut cylinders = Vec::with_capacity(rooms.doors.len());
    for door in &rooms.doors {
        let [x, y] = door.center_m;
        cylinders.push(CylinderPrimitive {
            pose: Some(pose_2d(x, y, 0.05, 0.0)),
            size: Some(Vector3 {
                x: door.width_m,
                y: door.width_m,
                z: 0.1,
            }),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color: Some(colour([250, 90, 160], 0.6)),
        });
        texts.push(TextPrimitive {
            pose: Some(pose_2d(x, y, 0.25, 0.0)),
            billboard: true,
            font_size: 11.0,
            scale_invariant: true,
            color: Some(colour([250, 90, 160], 1.0)),
            text: format!("door {} ({:.2} m)", door.id, door.width_m),
        });
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp),
            frame_id: "map".into(),
            id: "rooms".into(),
            lines,
            cylinders,
            texts,
            ..SceneEntity::default()
        }],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::rooms::{Door, Room};

    #[test]
    fn each_room_is_outlined_and_each_door_marked() {
        let rooms = RoomsMsg {
            rooms: vec![Room {
                id: 1,
                kind: RoomKind::Room,
                area_m2: 12.0,
                centroid_m: [1.0, 1.0],
                width_m: 3.0,
                outline_m: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]],
                door_ids: vec![0],
                name: None,
            }],
            doors: vec![Door {
                id: 0,
                center_m: [2.0, 1.0],
                width_m: 0.9,
                rooms: [1, 2],
            }],
        };
        let update = rooms_update(&rooms, Timestamp::new(0, 0));
        let e = &update.entities[0];
        assert_eq!(e.lines.len(), 1);
        assert_eq!(e.lines[0].points.len(), 4);
        assert_eq!(e.lines[0].r#type, LineType::LineLoop as i32);
        assert_eq!(e.cylinders.len(), 1);
        assert_eq!(e.texts[0].text, "room 1 (12 m²)");
        assert_eq!(e.texts[1].text, "door 0 (0.90 m)");
    }
}
