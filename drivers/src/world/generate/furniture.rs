//! Furniture as walls the laser sees and the robot drives around: desks in a back corner,
//! shelves along a side wall and free-standing tables in large rooms. All of it keeps clear of
//! the door wall and of side doors, so that every room stays open to the robot.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::doors::Doors;
use super::rect::{Cm, Rect};
use super::rooms::{Kind, Room};

/// Nothing stands closer than this to a room's door wall.
const DOOR_WALL_CLEAR_CM: Cm = 150;
/// Gap kept between two pieces, and around a table.
const PASSAGE_CM: f64 = 80.0;

#[derive(Debug, Clone, PartialEq, Default)]
pub(super) struct Furniture {
    /// Polylines in cm: open ones closed by the wall they stand against, tables closed.
    pub polylines: Vec<Vec<[Cm; 2]>>,
    /// Each piece's footprint with its room's index.
    pub footprints: Vec<(usize, Rect)>,
}

impl Furniture {
    pub fn new(rooms: &[Room], doors: &Doors, rng: &mut ChaCha8Rng) -> Self {
        let mut out = Self::default();
        for (i, room) in rooms.iter().enumerate() {
            let side_doors: Vec<Rect> = doors
                .of_room(i)
                .map(|o| {
                    // A door's keep-out: 0.6 m either side of it, 1.2 m deep, on both sides.
                    let [x, y] = o.midpoint();
                    let half = o.width() as f64 / 2.0 + 60.0;
                    let (hx, hy) = if o.horizontal {
                        (half, 120.0)
                    } else {
                        (120.0, half)
                    };
                    Rect::new(
                        (x - hx) as Cm,
                        (y - hy) as Cm,
                        (x + hx) as Cm,
                        (y + hy) as Cm,
                    )
                })
                .collect();
            out.furnish(i, room, &side_doors, rng);
        }
        out
    }

    fn furnish(&mut self, index: usize, room: &Room, keep_out: &[Rect], rng: &mut ChaCha8Rng) {
        let (len_u, len_v) = room.local_size();
        let mut placed: Vec<Rect> = Vec::new();
        let fits = |local: [Cm; 4], placed: &[Rect], clear: f64| {
            let r = world_rect(room, local);
            local[1] >= DOOR_WALL_CLEAR_CM
                && keep_out.iter().all(|k| k.gap_to(&r) > 0.0)
                && placed.iter().all(|p| p.gap_to(&r) >= clear)
        };
        let add = |this: &mut Self, placed: &mut Vec<Rect>, local: [Cm; 4], closed: bool| {
            let [u0, v0, u1, v1] = local;
            let points: Vec<[Cm; 2]> = if closed {
                vec![[u0, v0], [u1, v0], [u1, v1], [u0, v1], [u0, v0]]
            } else if u0 == 0 {
                // In the corner of the back wall and the side wall u = 0.
                vec![[u1, len_v], [u1, v0], [0, v0]]
            } else if u1 == len_u {
                vec![[u0, len_v], [u0, v0], [len_u, v0]]
            } else {
                vec![[u0, len_v], [u0, v0], [u1, v0], [u1, len_v]]
            };
            this.polylines.push(
                points
                    .iter()
                    .map(|&[u, v]| world_point(room, u, v))
                    .collect(),
            );
            let r = world_rect(room, local);
            this.footprints.push((index, r));
            placed.push(r);
        };
        let desk_at_start = rng.random_bool(0.5);
        if room.kind != Kind::Lounge && rng.random_bool(0.7) && len_u >= 260 {
            let length = rng.random_range(12..=(20.min((len_u - 100) / 10))) * 10;
            let depth = rng.random_range(6..=8) * 10;
            let (u0, u1) = if desk_at_start {
                (0, length)
            } else {
                (len_u - length, len_u)
            };
            let desk = [u0, len_v - depth, u1, len_v];
            if fits(desk, &placed, PASSAGE_CM) {
                add(self, &mut placed, desk, false);
            }
        }
        if matches!(room.kind, Kind::Storage | Kind::Lab | Kind::Office) && rng.random_bool(0.4) {
            let depth = rng.random_range(4..=6) * 10;
            let length = rng.random_range(12..=25) * 10;
            let (u0, u1) = if desk_at_start {
                (len_u - depth, len_u)
            } else {
                (0, depth)
            };
            let shelf = [u0, len_v - length, u1, len_v];
            if fits(shelf, &placed, PASSAGE_CM) {
                add(self, &mut placed, shelf, false);
            }
        }
        if matches!(room.kind, Kind::Meeting | Kind::Lounge | Kind::Lab) {
            let a = rng.random_range(16..=30) * 10;
            let b = rng.random_range(8..=12) * 10;
            let cu = len_u / 2 + rng.random_range(-5..=5) * 10;
            let cv = len_v / 2 + rng.random_range(-3..=3) * 10;
            let table = [cu - a / 2, cv - b / 2, cu - a / 2 + a, cv - b / 2 + b];
            let inside = table[0] >= 100 && table[2] <= len_u - 100 && table[3] <= len_v - 100;
            if inside && fits(table, &placed, 100.0) {
                add(self, &mut placed, table, true);
            }
        }
    }
}

fn world_point(room: &Room, u: Cm, v: Cm) -> [Cm; 2] {
    let [x, y] = room.to_world(u as f64, v as f64);
    [x.round() as Cm, y.round() as Cm]
}

/// A rectangle of the room's frame, `[u0, v0, u1, v1]`, in world cm.
fn world_rect(room: &Room, local: [Cm; 4]) -> Rect {
    let a = world_point(room, local[0], local[1]);
    let b = world_point(room, local[2], local[3]);
    Rect::new(
        a[0].min(b[0]),
        a[1].min(b[1]),
        a[0].max(b[0]),
        a[1].max(b[1]),
    )
}
