//! Office-like buildings of a given floor area, from a seed (`mission-control generate-world`,
//! docs/worlds.md "Generated buildings"): corridors (a spine, more corridors joined by
//! connectors that make loops, dead ends), rooms of mixed sizes on both sides with 0.8-1.0 m
//! doors, narrow passages the robot still passes and one door it cannot, furniture, the
//! detector's objects, and the rooms as ground truth.
//!
//! One concept per file, in the order they are built: [`layout`] (size and stripes),
//! [`corridors`], [`rooms`], [`doors`], [`walls`], [`furniture`], [`objects`], and [`json`]
//! (the file). Every length is whole centimetres ([`rect`]) and every random number comes from
//! one ChaCha8 stream seeded with the seed, so the same area and seed give the same bytes.

mod corridors;
mod doors;
mod furniture;
mod json;
mod layout;
mod objects;
mod rect;
mod rooms;
mod walls;

#[cfg(test)]
mod tests;

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{World, WorldError};
use crate::spec::RobotSpec;
use corridors::Network;
use doors::Doors;
use furniture::Furniture;
use json::{Contents, TruthRoom};
use layout::Outline;
use rect::{Cm, Rect};

/// Smallest and largest floor area accepted, m².
pub const MIN_AREA_M2: f64 = 200.0;
pub const MAX_AREA_M2: f64 = 5_000.0;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenerateError {
    #[error("area_m2: must be a floor area from {MIN_AREA_M2} to {MAX_AREA_M2} m², got {0}")]
    Area(f64),
    /// A bug of the generator: what it wrote does not load.
    #[error("internal error: the generated world does not validate: {0}")]
    Invalid(WorldError),
}

/// A generated building: the world file's text and the world it loads as.
#[derive(Debug, Clone)]
pub struct Generated {
    pub json: String,
    pub world: World,
    /// The room (its name in the ground truth) behind a door narrower than the robot.
    pub unreachable_room: Option<String>,
}

/// The name a building generated from `area_m2` and `seed` is given.
pub fn default_name(area_m2: f64, seed: u64) -> String {
    format!("office-{area_m2}m2-seed{seed}")
}

/// A building of about `area_m2` square metres (its outer walls' area; the free floor is that
/// less walls' cells and furniture) for the default robot.
pub fn generate(area_m2: f64, seed: u64) -> Result<Generated, GenerateError> {
    if !(area_m2.is_finite() && (MIN_AREA_M2..=MAX_AREA_M2).contains(&area_m2)) {
        return Err(GenerateError::Area(area_m2));
    }
    let name = default_name(area_m2, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let robot = RobotSpec::default();
    let outline = Outline::new(area_m2, &mut rng);
    let network = Network::new(&outline, &mut rng);
    let rooms = rooms::rooms(&outline, &network, &mut rng);
    let doors = Doors::new(&rooms, &network, robot.radius_m, &mut rng);
    let furniture = Furniture::new(&rooms, &doors, &mut rng);
    let objects = objects::objects(&rooms, &doors, &furniture, &mut rng);

    let mut polylines: Vec<Vec<[Cm; 2]>> = walls::walls(&outline, &rooms, &doors)
        .into_iter()
        .map(|s| s.to_vec())
        .collect();
    polylines.extend(furniture.polylines.iter().cloned());
    let truth = truth_rooms(&network, &rooms, doors.unreachable_room);
    let spine = &network.halls[network.halls.len() / 2].rect;
    let start = [spine.x0 + 100, (spine.y0 + spine.y1) / 2];
    let text = json::write(&Contents {
        name: &name,
        walls: &polylines,
        objects: &objects,
        rooms: &truth,
        start,
    });
    let world = World::from_json_str(&text, Path::new("."), &format!("{name}.json"), None)
        .map_err(GenerateError::Invalid)?;
    let unreachable_room = doors.unreachable_room.map(|i| {
        truth[network.halls.len() + network.connectors.len() + i]
            .name
            .clone()
    });
    Ok(Generated {
        json: text,
        world,
        unreachable_room,
    })
}

/// The corridors (halls, then connectors), then the rooms, each a rectangle with a name.
fn truth_rooms(
    network: &Network,
    rooms: &[rooms::Room],
    unreachable: Option<usize>,
) -> Vec<TruthRoom> {
    let rect_room = |name: String, r: &Rect| TruthRoom {
        name,
        corners: r.corners().to_vec(),
    };
    let mut out = Vec::new();
    let spine = network.halls.len() / 2;
    for (i, hall) in network.halls.iter().enumerate() {
        let name = if i == spine {
            "main corridor".to_string()
        } else {
            format!("corridor {}", i + 1)
        };
        out.push(rect_room(name, &hall.rect));
    }
    for (i, c) in network.connectors.iter().enumerate() {
        let kind = if c.dead_end {
            "dead-end corridor"
        } else {
            "connector"
        };
        out.push(rect_room(format!("{kind} {}", i + 1), &c.rect));
    }
    for (i, room) in rooms.iter().enumerate() {
        let suffix = if Some(i) == unreachable {
            " (door too narrow for the robot)"
        } else {
            ""
        };
        out.push(rect_room(
            format!("{} {}{suffix}", room.kind.name(), i + 1),
            &room.rect,
        ));
    }
    out
}
