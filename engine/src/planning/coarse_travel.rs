//! Travel costs from the robot over the costmap's coarse copy ([`CoarseGrid`]), onwards from
//! where the exact travel map stopped: what the global tour uses for places beyond the exact
//! map's reach (`travel_costs`). A block's cost stands for all of its cells.

use crate::planning::coarse_grid::CoarseGrid;
use crate::planning::dijkstra_queue::Queues;
use crate::planning::travel::TravelMap;

#[derive(Debug, Clone, Default)]
pub struct CoarseTravel {
    /// Per block, padded as the coarse grid is; infinite when not reached.
    cost_m: Vec<f32>,
    /// Working memory, kept for the next computation.
    seeds: Vec<(usize, f32, u32)>,
    queue: Queues,
}

impl CoarseTravel {
    /// Dijkstra over `coarse` onwards from the exact pass `exact`: every block it reached
    /// starts at its cheapest cell's exact cost, so a cost beyond is the exact way out of
    /// the searched area plus the coarse way on (and the coarse copy's optimism counts only
    /// for that rest).
    pub fn compute(&mut self, coarse: &CoarseGrid, exact: &TravelMap) {
        self.cost_m.clear();
        self.cost_m.resize(coarse.len(), f32::INFINITY);
        let g = exact.geometry();
        if g.is_empty() || coarse.is_empty() {
            return;
        }
        let b = coarse.block_cells();
        for y in 0..g.height {
            let mut block = coarse.block_row_start(y);
            let mut column = 0;
            for cost in exact.row_costs(y) {
                if cost < self.cost_m[block] {
                    self.cost_m[block] = cost;
                }
                column += 1;
                if column == b {
                    (column, block) = (0, block + 1);
                }
            }
        }
        self.seeds.clear();
        self.seeds.extend(
            self.cost_m
                .iter()
                .enumerate()
                .filter(|(_, c)| c.is_finite())
                .map(|(block, &cost)| (block, cost, 0)),
        );
        coarse.expand(&mut self.queue, &self.seeds, &mut self.cost_m, None);
    }

    /// Cost in metres to the block of the fine grid's dense index `fine`, on `coarse` as it
    /// was computed on; infinite when not reached.
    pub fn cost_at(&self, coarse: &CoarseGrid, fine: usize) -> f32 {
        coarse
            .index_of(fine)
            .and_then(|b| self.cost_m.get(b).copied())
            .unwrap_or(f32::INFINITY)
    }
}
