//! Geometric questions about a world, for scoring and tests.

use super::geometry::{point_in_polygon, segments_intersect};
use super::{World, WorldRoom};

impl World {
    /// The first room whose polygon contains `p`.
    pub fn room_at(&self, p: [f64; 2]) -> Option<&WorldRoom> {
        self.rooms.iter().find(|r| point_in_polygon(p, &r.polygon))
    }

    /// Whether the straight segment `a`-`b` crosses or touches no wall (objects are ignored).
    /// Checks every wall: meant for evaluation and tests, not per-beam use.
    pub fn line_of_sight(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        !self
            .walls
            .iter()
            .any(|w| segments_intersect(a, b, w[0], w[1]))
    }
}
