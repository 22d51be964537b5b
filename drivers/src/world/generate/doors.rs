//! Doors: one per room in the wall facing its corridor, 0.8-1.0 m wide, some between
//! neighbouring rooms, narrowings in one or two corridors that the robot still passes, and one
//! room whose door is narrower than the robot, so that the building has floor the robot cannot
//! reach.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::corridors::Network;
use super::rect::Cm;
use super::rooms::{Room, Side};

/// A gap in the walls along one line: `along` x at `y == at` (horizontal), or along y.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Opening {
    pub horizontal: bool,
    pub at: Cm,
    pub from: Cm,
    pub to: Cm,
}

impl Opening {
    pub fn width(&self) -> Cm {
        self.to - self.from
    }

    pub fn midpoint(&self) -> [f64; 2] {
        let mid = (self.from + self.to) as f64 / 2.0;
        if self.horizontal {
            [mid, self.at as f64]
        } else {
            [self.at as f64, mid]
        }
    }
}

/// The doors of a building and its corridors' narrowings.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Doors {
    /// Gaps in room walls, with the rooms (indices) each one opens.
    pub openings: Vec<(Opening, Vec<usize>)>,
    /// Wall pieces across a connector that leave a narrow passage between them.
    pub narrowings: Vec<[[Cm; 2]; 2]>,
    /// The room whose only door is too narrow for the robot.
    pub unreachable_room: Option<usize>,
}

impl Doors {
    /// Doors and narrowings for a robot of radius `robot_radius_m`: passages are 0.25 m wider
    /// than the robot, the one impassable door 0.1 m narrower.
    pub fn new(
        rooms: &[Room],
        network: &Network,
        robot_radius_m: f64,
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let robot_cm = (robot_radius_m * 200.0).round() as Cm;
        let narrow_room = pick_unreachable(rooms, rng);
        let mut openings = Vec::new();
        for (i, room) in rooms.iter().enumerate() {
            let width = if Some(i) == narrow_room {
                robot_cm - 10
            } else {
                rng.random_range(16..=20) * 5
            };
            // At least 0.3 m of wall beside the door, inside the stretch that faces the corridor.
            let (lo, hi) = (room.door_span.0 + 30, room.door_span.1 - 30 - width);
            let from = if hi > lo {
                rng.random_range(lo..=hi)
            } else {
                (lo + hi) / 2
            };
            let (horizontal, at) = match room.door_side {
                Side::South => (true, room.rect.y0),
                Side::North => (true, room.rect.y1),
                Side::West => (false, room.rect.x0),
                Side::East => (false, room.rect.x1),
            };
            openings.push((
                Opening {
                    horizontal,
                    at,
                    from,
                    to: from + width,
                },
                vec![i],
            ));
        }
        // Doors between rooms side by side in one band (same depth, sharing a wall), never
        // into the unreachable room.
        for i in 0..rooms.len() {
            for j in i + 1..rooms.len() {
                let (a, b) = (&rooms[i], &rooms[j]);
                let beside =
                    a.rect.x1 == b.rect.x0 && a.rect.y0 == b.rect.y0 && a.rect.y1 == b.rect.y1;
                let free = narrow_room != Some(i) && narrow_room != Some(j);
                if beside && free && rng.random_bool(0.15) {
                    let width = rng.random_range(16..=20) * 5;
                    let mid = (a.rect.y0 + a.rect.y1) / 2;
                    openings.push((
                        Opening {
                            horizontal: false,
                            at: a.rect.x1,
                            from: mid - width / 2,
                            to: mid - width / 2 + width,
                        },
                        vec![i, j],
                    ));
                }
            }
        }
        let passage_cm = robot_cm + 25;
        let mut narrowings = Vec::new();
        // One connector between halls narrowed at the line between its two bands, and one stub
        // near its mouth; or whichever exists.
        let between: Vec<_> = network.connectors.iter().filter(|c| !c.dead_end).collect();
        let stubs: Vec<_> = network.connectors.iter().filter(|c| c.dead_end).collect();
        for (list, at_mouth) in [(between, false), (stubs, true)] {
            if list.is_empty() {
                continue;
            }
            let c = list[rng.random_range(0..list.len())];
            let r = &c.rect;
            let y = if at_mouth {
                // 1.5 m into the stub from its hall.
                if r.y0 == 0 {
                    r.y1 - 150
                } else {
                    r.y0 + 150
                }
            } else {
                (r.y0 + r.y1) / 2
            };
            let side = (r.width() - passage_cm) / 2;
            narrowings.push([[r.x0, y], [r.x0 + side, y]]);
            narrowings.push([[r.x1 - side, y], [r.x1, y]]);
        }
        Self {
            openings,
            narrowings,
            unreachable_room: narrow_room,
        }
    }

    /// The openings of room `room`.
    pub fn of_room(&self, room: usize) -> impl Iterator<Item = &Opening> {
        self.openings
            .iter()
            .filter(move |(_, rooms)| rooms.contains(&room))
            .map(|(o, _)| o)
    }
}

/// A small room (under 20 m²) at random, else the smallest: every building has one.
fn pick_unreachable(rooms: &[Room], rng: &mut ChaCha8Rng) -> Option<usize> {
    let small: Vec<usize> = (0..rooms.len())
        .filter(|&i| rooms[i].rect.area_m2() < 20.0)
        .collect();
    if small.is_empty() {
        return (0..rooms.len()).min_by_key(|&i| rooms[i].rect.width() * rooms[i].rect.height());
    }
    Some(small[rng.random_range(0..small.len())])
}
