//! Line of sight over the occupancy grid: which cells a sensor at a point would see across a
//! fan of directions. Shared by the view-map update and by the gain of candidate poses.

use nalgebra::Point2;

use super::geometry::{Cell, GridGeometry};
use super::grid::{Occupancy, OccupancyGrid};
use super::raycast;

/// Anything that can say what a cell is.
pub trait CellStates {
    fn geometry(&self) -> &GridGeometry;
    fn state_at(&self, index: usize) -> Occupancy;
}

impl CellStates for OccupancyGrid {
    fn geometry(&self) -> &GridGeometry {
        OccupancyGrid::geometry(self)
    }

    #[inline]
    fn state_at(&self, index: usize) -> Occupancy {
        self.state_at_index(index)
    }
}

/// A fan of rays: from `origin`, directions `[start_rad, end_rad]` (world frame, `end >= start`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fan {
    pub origin: Point2<f64>,
    pub start_rad: f64,
    pub end_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
}

impl Fan {
    /// Angular step so that neighbouring rays are at most `spacing` cells apart at full range.
    pub fn step_for(&self, resolution_m: f64, spacing: f64) -> f64 {
        (spacing * resolution_m / self.range_max_m.max(resolution_m)).max(1e-3)
    }
}

/// How far a ray may pass through cells the laser has not mapped before it is considered
/// blocked: a single unknown cell inside free space is usually a gap between beams.
const MAX_UNKNOWN_RUN: u32 = 2;

/// Calls `visit(index, cell, distance_m)` for every free cell seen by the fan within its range
/// band. Rays stop at occupied cells, at the layer edge and after a short run of unknown cells.
/// A cell may be visited by several rays; callers deduplicate when they count.
pub fn cast_fan<S: CellStates>(
    states: &S,
    fan: &Fan,
    step_rad: f64,
    mut visit: impl FnMut(usize, Cell, f64),
) {
    let geometry = *states.geometry();
    let valid =
        fan.end_rad >= fan.start_rad && fan.origin.x.is_finite() && fan.origin.y.is_finite();
    if geometry.is_empty() || !valid {
        return;
    }
    let rays = ((fan.end_rad - fan.start_rad) / step_rad).ceil().max(0.0) as usize + 1;
    let res = geometry.resolution_m;
    // The fan's origin relative to the layer's corner, so cell centres need no division.
    let ox = fan.origin.x - geometry.origin[0] as f64 * res;
    let oy = fan.origin.y - geometry.origin[1] as f64 * res;
    let min_sq = fan.range_min_m * fan.range_min_m;
    let max_sq = fan.range_max_m * fan.range_max_m;
    for k in 0..rays {
        let angle = (fan.start_rad + step_rad * k as f64).min(fan.end_rad);
        let end = Point2::new(
            fan.origin.x + fan.range_max_m * angle.cos(),
            fan.origin.y + fan.range_max_m * angle.sin(),
        );
        let mut unknown_run = 0;
        raycast::walk(&geometry, fan.origin, end, |index, local, _| {
            match states.state_at(index) {
                Occupancy::Occupied => false,
                Occupancy::Unknown => {
                    unknown_run += 1;
                    unknown_run <= MAX_UNKNOWN_RUN
                }
                Occupancy::Free => {
                    unknown_run = 0;
                    let (dx, dy) = (
                        (local[0] as f64 + 0.5) * res - ox,
                        (local[1] as f64 + 0.5) * res - oy,
                    );
                    let d_sq = dx * dx + dy * dy;
                    if d_sq > max_sq {
                        return false;
                    }
                    if d_sq >= min_sq {
                        let cell = [local[0] + geometry.origin[0], local[1] + geometry.origin[1]];
                        visit(index, cell, d_sq.sqrt());
                    }
                    true
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::testgrid::TestGrid;

    #[test]
    fn walls_block_sight_and_range_band_is_respected() {
        // 3 m x 1 m free strip with a wall at x = 2 m.
        let grid = TestGrid::from_ascii(
            0.1,
            &[
                "..............................",
                "....................#.........",
                "....................#.........",
                "..............................",
            ],
        );
        let fan = Fan {
            origin: Point2::new(0.05, 0.15),
            start_rad: 0.0,
            end_rad: 0.0,
            range_min_m: 0.5,
            range_max_m: 3.0,
        };
        let mut seen = Vec::new();
        cast_fan(&grid, &fan, 0.01, |_, cell, d| seen.push((cell, d)));
        assert!(seen.iter().all(|&(_, d)| (0.5..=3.0).contains(&d)));
        assert!(
            seen.iter().all(|&(c, _)| c[0] < 20),
            "saw through the wall: {seen:?}"
        );
        assert_eq!(seen.first().map(|s| s.0), Some([5, 1]));
        assert_eq!(seen.last().map(|s| s.0), Some([19, 1]));
    }

    #[test]
    fn unknown_space_stops_the_ray_after_a_short_gap() {
        let grid = TestGrid::from_ascii(0.1, &["....???.....", "....?......."]);
        let fan = Fan {
            origin: Point2::new(0.05, 0.05),
            start_rad: 0.0,
            end_rad: 0.0,
            range_min_m: 0.0,
            range_max_m: 1.2,
        };
        let mut top = Vec::new();
        cast_fan(&grid, &fan, 0.01, |_, c, _| top.push(c[0]));
        assert_eq!(top.len(), 11, "one unknown cell is a gap, not a wall");
        let fan = Fan {
            origin: Point2::new(0.05, 0.15),
            ..fan
        };
        let mut bottom = Vec::new();
        cast_fan(&grid, &fan, 0.01, |_, c, _| bottom.push(c[0]));
        assert_eq!(bottom, vec![0, 1, 2, 3]);
    }
}
