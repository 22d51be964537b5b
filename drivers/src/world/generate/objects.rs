//! Objects the simulator's detector knows (the labels of the object library), placed in rooms
//! by what the room is: chairs and laptops in offices, boxes in storage, sofas in lounges.
//! Each stands at least 0.6 m from walls and furniture, 1 m from any other object and clear
//! of doors, as in the built-in worlds.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::doors::Doors;
use super::furniture::Furniture;
use super::rect::Cm;
use super::rooms::{Kind, Room};

/// Clearance from walls and furniture, cm.
const WALL_CLEAR_CM: f64 = 60.0;
/// Gap between two objects, cm.
const OBJECT_GAP_CM: f64 = 100.0;
/// Distance from a door's midpoint, cm.
const DOOR_CLEAR_CM: f64 = 150.0;
/// Tries per object before giving up on it.
const TRIES: usize = 30;

/// Labels of the shipped object library with the radius they are given, cm.
const OFFICE: &[(&str, Cm)] = &[
    ("chair", 25),
    ("laptop", 20),
    ("bin", 20),
    ("backpack", 20),
    ("lamp", 20),
    ("bottle", 15),
    ("plant", 20),
];
const MEETING: &[(&str, Cm)] = &[
    ("chair", 25),
    ("table", 30),
    ("plant", 20),
    ("laptop", 20),
    ("bottle", 15),
];
const STORAGE: &[(&str, Cm)] = &[
    ("box", 20),
    ("box", 25),
    ("extinguisher", 20),
    ("bin", 20),
    ("robot", 30),
];
const LAB: &[(&str, Cm)] = &[
    ("robot", 30),
    ("laptop", 20),
    ("box", 20),
    ("chair", 25),
    ("extinguisher", 20),
];
const LOUNGE: &[(&str, Cm)] = &[
    ("sofa", 30),
    ("plant", 20),
    ("lamp", 20),
    ("bottle", 15),
    ("chair", 25),
];

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Object {
    pub label: &'static str,
    pub x: Cm,
    pub y: Cm,
    pub radius: Cm,
}

pub(super) fn objects(
    rooms: &[Room],
    doors: &Doors,
    furniture: &Furniture,
    rng: &mut ChaCha8Rng,
) -> Vec<Object> {
    let mut out: Vec<Object> = Vec::new();
    for (i, room) in rooms.iter().enumerate() {
        let labels = match room.kind {
            Kind::Office => OFFICE,
            Kind::Meeting => MEETING,
            Kind::Storage => STORAGE,
            Kind::Lab => LAB,
            Kind::Lounge => LOUNGE,
        };
        let area = room.rect.area_m2();
        let count = if area < 12.0 {
            rng.random_range(0..=1)
        } else if area < 30.0 {
            rng.random_range(1..=2)
        } else {
            rng.random_range(2..=3)
        };
        let door_points: Vec<[f64; 2]> = doors.of_room(i).map(|o| o.midpoint()).collect();
        let pieces: Vec<_> = furniture
            .footprints
            .iter()
            .filter(|(room, _)| *room == i)
            .map(|(_, r)| *r)
            .collect();
        for _ in 0..count {
            let (label, radius) = labels[rng.random_range(0..labels.len())];
            let margin = WALL_CLEAR_CM as Cm + radius;
            let r = &room.rect;
            if r.width() <= 2 * margin || r.height() <= 2 * margin {
                continue;
            }
            for _ in 0..TRIES {
                // Whole centimetres; positions a little off the decimetre grid are fine.
                let x = rng.random_range(r.x0 + margin..=r.x1 - margin);
                let y = rng.random_range(r.y0 + margin..=r.y1 - margin);
                let p = [x as f64, y as f64];
                let rad = radius as f64;
                let ok = pieces
                    .iter()
                    .all(|f| f.distance_to(p) >= WALL_CLEAR_CM + rad)
                    && door_points
                        .iter()
                        .all(|d| (d[0] - p[0]).hypot(d[1] - p[1]) >= DOOR_CLEAR_CM + rad)
                    && out.iter().all(|o| {
                        ((o.x - x) as f64).hypot((o.y - y) as f64)
                            >= OBJECT_GAP_CM + rad + o.radius as f64
                    });
                if ok {
                    out.push(Object {
                        label,
                        x,
                        y,
                        radius,
                    });
                    break;
                }
            }
        }
    }
    out
}
