//! Rooms: each band of rooms split along x into rooms of mixed widths between the connectors'
//! cuts, and the halls' end rooms. A room knows which wall faces its corridor (its door's).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::corridors::Network;
use super::layout::Outline;
use super::rect::{Cm, Rect};

/// The wall a room's door is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Side {
    South,
    North,
    West,
    East,
}

/// What a room is used as, from its size: it decides the furniture and the objects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Storage,
    Office,
    Meeting,
    Lab,
    Lounge,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Self::Storage => "storage",
            Self::Office => "office",
            Self::Meeting => "meeting room",
            Self::Lab => "lab",
            Self::Lounge => "lounge",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub(super) struct Room {
    pub rect: Rect,
    pub door_side: Side,
    /// The stretch of the door wall that faces the corridor, along that wall.
    pub door_span: (Cm, Cm),
    pub kind: Kind,
}

impl Room {
    /// Size in the room's own frame: `u` along the door wall, `v` from it into the room.
    pub fn local_size(&self) -> (Cm, Cm) {
        match self.door_side {
            Side::South | Side::North => (self.rect.width(), self.rect.height()),
            Side::West | Side::East => (self.rect.height(), self.rect.width()),
        }
    }

    /// A point of the room's frame in world centimetres.
    pub fn to_world(&self, u: f64, v: f64) -> [f64; 2] {
        let r = &self.rect;
        let (x0, y0, x1, y1) = (r.x0 as f64, r.y0 as f64, r.x1 as f64, r.y1 as f64);
        match self.door_side {
            Side::South => [x0 + u, y0 + v],
            Side::North => [x0 + u, y1 - v],
            Side::West => [x0 + v, y0 + u],
            Side::East => [x1 - v, y0 + u],
        }
    }
}

/// Every room: the bands' rooms west to east, band by band, then the end rooms.
pub(super) fn rooms(outline: &Outline, network: &Network, rng: &mut ChaCha8Rng) -> Vec<Room> {
    let mut rooms = Vec::new();
    for (band, &(y0, y1)) in outline.bands.iter().enumerate() {
        let hall = &network.halls[band / 2].rect;
        let door_side = if band % 2 == 0 {
            Side::North
        } else {
            Side::South
        };
        let mut x = hall.x0;
        let mut segments = Vec::new();
        for (c0, c1) in network.cuts_of(band) {
            segments.push((x, c0));
            x = c1;
        }
        segments.push((x, hall.x1));
        for (a, b) in segments {
            for (r0, r1) in split(a, b, rng) {
                let rect = Rect::new(r0, y0, r1, y1);
                rooms.push(Room {
                    rect,
                    door_side,
                    door_span: (r0, r1),
                    kind: kind_of(&rect, rng),
                });
            }
        }
    }
    for hall in &network.halls {
        for (end, side) in hall.end_rooms.iter().zip([Side::East, Side::West]) {
            if let Some(rect) = end {
                rooms.push(Room {
                    rect: *rect,
                    door_side: side,
                    door_span: (hall.rect.y0, hall.rect.y1),
                    kind: kind_of(rect, rng),
                });
            }
        }
    }
    rooms
}

/// `[a, b]` as rooms of mixed widths: mostly 3-5 m offices, some up to 8 m and a few up to
/// 12 m; never narrower than 3 m unless the whole segment is.
fn split(a: Cm, b: Cm, rng: &mut ChaCha8Rng) -> Vec<(Cm, Cm)> {
    let mut out = Vec::new();
    let mut x = a;
    loop {
        let rest = b - x;
        let p: f64 = rng.random();
        let width = if p < 0.65 {
            rng.random_range(30..=50)
        } else if p < 0.9 {
            rng.random_range(50..=80)
        } else {
            rng.random_range(80..=120)
        } * 10;
        if rest < width + 300 {
            if rest <= 1200 {
                out.push((x, b));
            } else {
                let mid = x + rest / 20 * 10;
                out.push((x, mid));
                out.push((mid, b));
            }
            return out;
        }
        out.push((x, x + width));
        x += width;
    }
}

fn kind_of(rect: &Rect, rng: &mut ChaCha8Rng) -> Kind {
    let area = rect.area_m2();
    if area < 12.0 {
        Kind::Storage
    } else if area < 30.0 {
        if rng.random_bool(0.85) {
            Kind::Office
        } else {
            Kind::Storage
        }
    } else {
        match rng.random_range(0..3) {
            0 => Kind::Meeting,
            1 => Kind::Lab,
            _ => Kind::Lounge,
        }
    }
}
