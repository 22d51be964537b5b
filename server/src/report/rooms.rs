//! Rooms in the report: their names, and which room each object stands in.

use engine::rooms::{Room, RoomKind, RoomMap};

use super::PlacedObject;
use crate::export::semantic_map::ObjectExport;

/// How far from an object a room's floor may be for the object to count as in it: objects
/// stand on furniture and against walls, cells the segmentation leaves out of every room.
pub const ROOM_SEARCH_M: f64 = 0.6;

/// The room's name as the page shows it: the operator's (docs/operator.md, "Correcting the
/// map"), else "room 3", "corridor 1".
pub fn room_name(room: &Room) -> String {
    if let Some(name) = room.name.as_deref().filter(|n| !n.is_empty()) {
        return name.to_owned();
    }
    let kind = match room.kind {
        RoomKind::Room => "room",
        RoomKind::Corridor => "corridor",
    };
    format!("{kind} {}", room.id)
}

/// The room of the floor cell nearest to (`x_m`, `y_m`) within [`ROOM_SEARCH_M`] (rings of
/// cells outwards, so the nearest ring wins; within a ring the lowest id); `None` if no room
/// is that near.
pub fn room_of(map: &RoomMap, x_m: f64, y_m: f64) -> Option<u16> {
    let g = map.geometry;
    if !(x_m.is_finite() && y_m.is_finite() && g.resolution_m > 0.0) || g.is_empty() {
        return None;
    }
    let [ci, cj] = g.cell_of(nalgebra::Point2::new(x_m, y_m));
    let reach = (ROOM_SEARCH_M / g.resolution_m).ceil() as i64;
    for r in 0..=reach {
        let mut best: Option<u16> = None;
        for dj in -r..=r {
            for di in -r..=r {
                // Only the ring at Chebyshev distance r.
                if di.abs() != r && dj.abs() != r {
                    continue;
                }
                let label = map.label_at([ci + di, cj + dj]);
                if label != 0 && best.is_none_or(|b| label < b) {
                    best = Some(label);
                }
            }
        }
        if best.is_some() {
            return best;
        }
    }
    None
}

/// Each object with its room.
pub fn place(objects: &[ObjectExport], map: &RoomMap) -> Vec<PlacedObject> {
    objects
        .iter()
        .map(|o| PlacedObject {
            room: room_of(map, o.mean[0], o.mean[1]),
            object: o.clone(),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::map::geometry::GridGeometry;

    /// 20 x 10 cells of 0.1 m: room 1 on the left half, room 2 on the right, a wall column
    /// (label 0) at x = 1.0 m.
    fn two_rooms() -> RoomMap {
        let geometry = GridGeometry {
            resolution_m: 0.1,
            origin: [0, 0],
            width: 20,
            height: 10,
        };
        let labels = (0..geometry.len())
            .map(|k| match k % 20 {
                10 => 0,
                i if i < 10 => 1,
                _ => 2,
            })
            .collect();
        let room = |id| Room {
            id,
            kind: RoomKind::Room,
            area_m2: 1.0,
            centroid_m: [0.0, 0.0],
            width_m: 1.0,
            outline_m: vec![],
            door_ids: vec![],
            name: None,
        };
        RoomMap {
            geometry,
            labels,
            rooms: vec![room(1), room(2)],
            doors: vec![],
        }
    }

    #[test]
    fn an_object_is_in_the_room_of_the_nearest_floor() {
        let map = two_rooms();
        assert_eq!(room_of(&map, 0.35, 0.5), Some(1));
        assert_eq!(room_of(&map, 1.75, 0.5), Some(2));
        // On the wall column: both neighbours are one cell away; the lower id wins.
        assert_eq!(room_of(&map, 1.05, 0.5), Some(1));
        // Just outside the grid, within reach; far outside, in no room.
        assert_eq!(room_of(&map, 2.2, 0.5), Some(2));
        assert_eq!(room_of(&map, 5.0, 0.5), None);
        assert_eq!(room_of(&map, f64::NAN, 0.5), None);
        assert_eq!(room_name(&map.rooms[1]), "room 2");
    }
}
