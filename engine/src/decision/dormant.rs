//! Frontier cells the laser has looked at from close by, again and again, without resolving:
//! dormant, no longer work for the tour.
//!
//! Some frontier cells never resolve: the unknown beside them lies under a desk, behind
//! chair legs the beams slip between, beyond glass, or below the scan plane. The laser gain
//! still counts them, so a mission's tail drove back to the same few of them (on willow.json
//! one spot was a reached goal 15 times in 1,600 s) and ended at the time limit. FUEL keeps
//! such frontiers out of its structure once they were in view and stayed; here a frontier cell
//! in line of sight within `tour.dormant_look_radius_m` of a reached goal counts a look, and
//! after `tour.dormant_after_looks` looks it is no frontier for the decisions (the map still
//! shows it). The rule belongs to the tour planner: `--planner paper` keeps the paper's gain.

use nalgebra::Point2;

use crate::map::cellflags::CellFlags;
use crate::map::geometry::Layer;
use crate::map::grid::OccupancyGrid;
use crate::objects::sight::blocked_by_wall;

#[derive(Debug, Clone)]
pub struct FrontierLooks {
    looks: Layer<u8>,
    /// A reached goal whose look is still to be counted, at the next decision (whose cells
    /// hold the scans taken on arrival).
    pending: Option<Point2<f64>>,
}

impl Default for FrontierLooks {
    fn default() -> Self {
        Self {
            looks: Layer::new(crate::map::geometry::GridGeometry::EMPTY, 0),
            pending: None,
        }
    }
}

impl FrontierLooks {
    /// The robot reached a goal at `position`: the next decision looks from there.
    pub fn arrived_at(&mut self, position: Point2<f64>) {
        self.pending = Some(position);
    }

    /// The look of the goal reached last, if not counted yet (see [`FrontierLooks::look_from`]).
    pub fn look_if_pending(&mut self, grid: &OccupancyGrid, cells: &CellFlags, radius_m: f64) {
        if let Some(from) = self.pending.take() {
            self.look_from(grid, cells, from, radius_m);
        }
    }

    /// Counts a look at every frontier cell of `cells` within `radius_m` of `from` that the
    /// laser there could see (no occupied cell on the way).
    pub fn look_from(
        &mut self,
        grid: &OccupancyGrid,
        cells: &CellFlags,
        from: Point2<f64>,
        radius_m: f64,
    ) {
        let geometry = *grid.geometry();
        self.looks.resize_to(geometry);
        let looks = self.looks.as_mut_slice();
        for &index in cells.frontier_cells() {
            let target = geometry.center_of(geometry.cell_at(index));
            if (target - from).norm() > radius_m {
                continue;
            }
            if !blocked_by_wall(grid, from, target, 0.0) {
                if let Some(count) = looks.get_mut(index) {
                    *count = count.saturating_add(1);
                }
            }
        }
    }

    /// Whether the cell at `index` of `grid`'s geometry has had `after` looks or more.
    pub fn is_dormant(&self, grid: &OccupancyGrid, index: usize, after: u8) -> bool {
        *grid.geometry() == *self.looks.geometry()
            && self
                .looks
                .as_slice()
                .get(index)
                .is_some_and(|&n| n >= after)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::blacklist::Blacklist;
    use crate::testgrid::TestGrid;

    #[test]
    fn a_frontier_looked_at_twice_is_dormant_and_one_behind_a_wall_is_not() {
        // Row 1 (second from the top): the frontier under the unknown top row. The wall in
        // row 2 hides the right half of it from the robot at the bottom left.
        let grid = TestGrid::from_ascii(
            0.1,
            &[
                "??????????",
                "..........",
                ".....#####",
                "..........",
                "..........",
            ],
        )
        .to_occupancy();
        let mut cells = CellFlags::default();
        cells.rebuild(&grid, None, &Blacklist::default());
        let mut looks = FrontierLooks::default();
        let from = Point2::new(0.15, 0.05);
        let g = *grid.geometry();
        let (open, hidden) = (
            g.index([1, 3]).expect("inside"),
            g.index([8, 3]).expect("inside"),
        );
        assert!(cells.frontier_cells().contains(&open) && cells.frontier_cells().contains(&hidden));
        looks.look_from(&grid, &cells, from, 0.35);
        assert!(!looks.is_dormant(&grid, open, 2));
        looks.look_from(&grid, &cells, from, 0.35);
        assert!(looks.is_dormant(&grid, open, 2));
        let beyond = g.index([4, 3]).expect("inside");
        assert!(
            !looks.is_dormant(&grid, beyond, 1),
            "0.42 m away: not looked at"
        );
        looks.look_from(&grid, &cells, from, 2.0);
        looks.look_from(&grid, &cells, from, 2.0);
        assert!(looks.is_dormant(&grid, beyond, 2));
        assert!(!looks.is_dormant(&grid, hidden, 1), "the wall hides it");
        cells.put_to_sleep(|i| looks.is_dormant(&grid, i, 2));
        assert!(!cells.frontier_cells().contains(&open));
        assert!(cells.frontier_cells().contains(&hidden));
        assert_eq!(cells.flags()[open] & crate::map::cellflags::FRONTIER, 0);
    }
}
