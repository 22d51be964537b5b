//! The parameters of room segmentation, with their defaults and their checks.

use serde::{Deserialize, Serialize};

/// How free space is cut into rooms. Lengths in metres, areas in square metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoomParams {
    /// Openings up to this wide are doors: they separate the spaces on their two sides.
    /// Default 1.75 m. Doors are 0.7-1.2 m wide, but the engine's laser maps lose the tips of
    /// thin walls: on the built-in worlds, 1.2 m doors measure up to 1.6 m there. A corridor
    /// must be a little wider than this to hold a room core (the 2 m corridors of the
    /// built-in worlds are); a narrower one is a room of its own all the same, if large
    /// enough, and so is any narrow space.
    pub door_max_width_m: f64,
    /// Meeting lines between two rooms shorter than this are contacts through a gap no one
    /// walks through, not doors: no `Door` is reported (the rooms stay apart). Default 0.4 m.
    pub door_min_width_m: f64,
    /// A meeting line is a door only if it is at most this fraction of the width of the wider
    /// of the two rooms near it; else it is a pinch in the walls of one space (a 1.45 m
    /// corridor whose rough walls narrow it to 1.3 m here and there), and the rooms on its two
    /// sides are one. Default 0.7: doors come out at 0.6 of the wider side at most (a 1.2 m
    /// door into a 2 m corridor), such pinches at 0.75 and more.
    pub door_max_width_ratio: f64,
    /// Spaces smaller than this are not rooms of their own: a closet, an alcove, the
    /// doorway between two rooms. Default 2 m².
    pub min_room_area_m2: f64,
    /// Blobs of occupied or unknown cells entirely surrounded by free ones, at most this
    /// large, are furniture (a chair, a bin, a gap between laser beams) and are segmented
    /// as floor, so that a chair in a corridor does not cut it in two. Default 0.6 m².
    pub furniture_max_area_m2: f64,
    /// ... and at most this long (the larger side of their bounding box): a free-standing
    /// partition wall is thin, hence small in area, but it is not furniture. Default 1.2 m.
    pub furniture_max_length_m: f64,
    /// Obstacles standing free in the floor, larger than furniture but at most this large and
    /// not thin (a table near a wall, a kitchen block), do not make two rooms of the space
    /// around them (`islands.rs`). Default 8 m²; 0 turns the rule off.
    pub island_max_area_m2: f64,
    /// A room at most this wide ... Default 2.5 m.
    ///
    /// Width here is that of a straight strip whose clearest tenth of cells is as clear as the
    /// room's (a tenth of a strip's cells are clearer than 0.45 of its width), so that a bend
    /// or a door's mouth, locally wider, does not widen a corridor.
    pub corridor_max_width_m: f64,
    /// ... and at least this many times as long as it is wide (area / width²) is a corridor,
    /// if the room as a whole is also this many times as long along its principal axis as
    /// across it, or sparse (`rooms/shape.rs`). Default 3: a 6 x 4 m office comes out at
    /// about 2.4, a 1.1 m wide, 4 m long passage at about 4.
    pub corridor_min_elongation: f64,
    /// Douglas-Peucker tolerance of the room outlines: about one cell of the default grid.
    /// Default 0.05 m.
    pub outline_tolerance_m: f64,
}

impl Default for RoomParams {
    fn default() -> Self {
        Self {
            door_max_width_m: 1.75,
            door_min_width_m: 0.4,
            door_max_width_ratio: 0.7,
            min_room_area_m2: 2.0,
            furniture_max_area_m2: 0.6,
            furniture_max_length_m: 1.2,
            island_max_area_m2: 8.0,
            corridor_max_width_m: 2.5,
            corridor_min_elongation: 3.0,
            outline_tolerance_m: 0.05,
        }
    }
}

impl RoomParams {
    /// Checks every field; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), String> {
        // The upper bounds keep the distance transforms' windows, which grow with these
        // lengths in cells, from turning a typo into minutes of work.
        let checks: [(&str, f64, f64, f64); 10] = [
            ("island_max_area_m2", self.island_max_area_m2, 0.0, 1e6),
            ("door_max_width_m", self.door_max_width_m, 0.0, 10.0),
            ("door_min_width_m", self.door_min_width_m, 0.0, 10.0),
            ("door_max_width_ratio", self.door_max_width_ratio, 0.0, 10.0),
            ("min_room_area_m2", self.min_room_area_m2, 0.0, 1e6),
            (
                "furniture_max_area_m2",
                self.furniture_max_area_m2,
                0.0,
                1e6,
            ),
            (
                "furniture_max_length_m",
                self.furniture_max_length_m,
                0.0,
                1e3,
            ),
            ("corridor_max_width_m", self.corridor_max_width_m, 0.0, 20.0),
            (
                "corridor_min_elongation",
                self.corridor_min_elongation,
                0.0,
                1e6,
            ),
            ("outline_tolerance_m", self.outline_tolerance_m, 0.0, 1e3),
        ];
        for (name, value, min, max) in checks {
            if !value.is_finite() || value < min || value > max {
                return Err(format!(
                    "room parameter {name} = {value}: must be a number in [{min}, {max}]"
                ));
            }
        }
        if self.door_max_width_m <= 0.0 {
            return Err(format!(
                "room parameter door_max_width_m = {}: must be positive",
                self.door_max_width_m
            ));
        }
        if self.min_room_area_m2 <= 0.0 {
            return Err(format!(
                "room parameter min_room_area_m2 = {}: must be positive",
                self.min_room_area_m2
            ));
        }
        Ok(())
    }
}
