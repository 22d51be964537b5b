//! Travel costs from the robot, wherever they come from: the exact travel map, or (for the
//! global tour, docs/engine.md "Big maps") the exact map near the robot and the coarse
//! copy's costs beyond its reach. The sampler and the tour read them through this.

use crate::planning::coarse_grid::CoarseGrid;
use crate::planning::coarse_travel::CoarseTravel;
use crate::planning::travel::TravelMap;

pub trait TravelCosts: std::fmt::Debug {
    /// Cost in metres from the robot to the cell of dense index `index`; infinite when it is
    /// not reached.
    fn cost_at(&self, index: usize) -> f32;
}

impl TravelCosts for TravelMap {
    fn cost_at(&self, index: usize) -> f32 {
        TravelMap::cost_at(self, index)
    }
}

/// The exact map's cost where it reached, the coarse cost beyond; never less than the exact
/// map's reach there, since the exact pass found no way that cheap.
#[derive(Debug)]
pub struct NearExactFarCoarse<'a> {
    pub exact: &'a TravelMap,
    pub grid: &'a CoarseGrid,
    pub coarse: &'a CoarseTravel,
}

impl TravelCosts for NearExactFarCoarse<'_> {
    fn cost_at(&self, index: usize) -> f32 {
        let exact = self.exact.cost_at(index);
        if exact.is_finite() || self.exact.is_complete() {
            return exact;
        }
        self.coarse
            .cost_at(self.grid, index)
            .max(self.exact.complete_to_m())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::costmap::{Costmap, CostmapParams, Traversal};
    use crate::testgrid::TestGrid;
    use nalgebra::Point2;

    /// At 5 cm: a 6 x 3 m hall, a wall across it with a 0.8 m door at its top, and a room
    /// on the right sealed off.
    fn building() -> Costmap {
        let (w, h) = (160, 60);
        let rows: Vec<String> = (0..h)
            .map(|y| {
                (0..w)
                    .map(|x| {
                        let border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
                        let split = x == 60 && y > 16;
                        let seal = x == 120;
                        if border || split || seal {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        Costmap::build(&grid, CostmapParams::for_robot(0.25))
    }

    #[test]
    fn near_the_robot_the_costs_are_exact_and_far_they_are_close_and_never_below_the_reach() {
        let cm = building();
        let g = *cm.geometry();
        let o = g.origin_m();
        let robot = Point2::new(o[0] + 1.0, o[1] + 1.5);
        let whole = TravelMap::compute(&cm, robot);
        let mut exact = TravelMap::new();
        let limit = 2.0;
        exact.recompute_within(&cm, robot, limit);
        let mut grid = CoarseGrid::default();
        grid.rebuild(&cm);
        let mut coarse = CoarseTravel::default();
        coarse.compute(&grid, &exact);
        let costs = NearExactFarCoarse {
            exact: &exact,
            grid: &grid,
            coarse: &coarse,
        };
        let (mut near, mut far, mut worst) = (0, 0, 0.0f64);
        let (mut total, mut clear) = (0.0, 0);
        for i in 0..g.len() {
            let (truth, got) = (whole.cost_at(i), costs.cost_at(i));
            if truth <= limit {
                near += 1;
                assert_eq!(got, truth, "cell {i}");
            } else if truth.is_finite() {
                far += 1;
                assert!(got >= limit, "cell {i}: {got}");
                // Where a goal may be (clear of the walls' inflation), a block stands for
                // its cells to within a block's width and the cheapest factor among them.
                if cm.traversal(i) == Traversal::Clear {
                    let off = f64::from((got - truth).abs() / truth);
                    worst = worst.max(off);
                    (total, clear) = (total + off, clear + 1);
                    // Optimistic: a block counts its cheapest cell.
                    assert!(got <= truth + 0.3, "cell {i}: {got} against {truth}");
                }
            }
        }
        assert!(near > 100 && far > 1000, "{near} near, {far} far");
        // Through the door the exact map pays the proximity to its jambs, the blocks less
        // (their cheapest cells): off by a sixth at worst, by a tenth on the whole.
        let mean = total / f64::from(clear);
        assert!(
            worst < 0.2 && mean < 0.15,
            "coarse costs off by {worst} at worst, {mean} on average"
        );
        // The sealed room: unreachable both ways.
        let sealed = g
            .index(g.cell_of(Point2::new(o[0] + 7.0, o[1] + 1.5)))
            .expect("inside");
        assert!(
            cm.padded_factors()[crate::planning::costmap::padded_index(sealed, g.width)]
                .is_finite()
        );
        assert!(whole.cost_at(sealed).is_infinite() && costs.cost_at(sealed).is_infinite());
    }
}
