//! Geometric questions about a world, for scoring and tests.

use super::geometry::{point_in_polygon, segment_segment_distance, segments_intersect};
use super::{World, WorldRoom};

impl World {
    /// The first room whose polygon contains `p`.
    pub fn room_at(&self, p: [f64; 2]) -> Option<&WorldRoom> {
        self.room_index_at(p).map(|i| &self.rooms[i])
    }

    /// Index in `rooms` of the first room whose polygon contains `p`.
    pub fn room_index_at(&self, p: [f64; 2]) -> Option<usize> {
        self.rooms
            .iter()
            .position(|r| point_in_polygon(p, &r.polygon))
    }

    /// Whether the straight segment `a`-`b` crosses or touches no wall, thickness included
    /// (objects are ignored). Checks every wall: meant for evaluation and tests, not per-beam
    /// use.
    pub fn line_of_sight(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        let half = self.wall_half_thickness_m();
        !self.walls.iter().any(|w| {
            if half > 0.0 {
                segment_segment_distance(a, b, w[0], w[1]) <= half
            } else {
                segments_intersect(a, b, w[0], w[1])
            }
        })
    }
}
