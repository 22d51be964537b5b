//! Frontier cells (free cells next to unknown ones, Yamauchi 1997) grouped into regions.

use crate::map::cellflags::{CellFlags, FRONTIER};
use crate::map::components::Component;
use crate::map::grid::OccupancyGrid;
use crate::planning::blacklist::Blacklist;

#[derive(Debug, Clone)]
pub struct Frontiers {
    /// Per cell of the grid's geometry: is it a frontier cell.
    pub is_frontier: Vec<bool>,
    pub count: usize,
    /// 8-connected regions of frontier cells, at least `min_region_cells` large.
    pub regions: Vec<Component>,
}

impl Frontiers {
    /// Per cell: is it a frontier cell of one of the kept regions. Isolated frontier cells
    /// are mostly gaps between laser hits along walls, not openings worth going to.
    pub fn region_mask(&self) -> Vec<bool> {
        let mut mask = vec![false; self.is_frontier.len()];
        for r in &self.regions {
            for &i in &r.cells {
                mask[i] = true;
            }
        }
        mask
    }
}

/// Finds frontier cells: free cells with an unknown 4-neighbour (cells beyond the stored
/// grid are unknown). A decision gets them from its [`CellFlags`]; this is for tools and
/// tests that want them alone.
pub fn find_frontiers(grid: &OccupancyGrid, min_region_cells: usize) -> Frontiers {
    let mut cells = CellFlags::default();
    cells.rebuild(grid, None, &Blacklist::default());
    let regions = cells.frontier_regions(min_region_cells);
    Frontiers {
        is_frontier: cells.flags().iter().map(|f| f & FRONTIER != 0).collect(),
        count: cells.frontier_count(),
        regions,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    #[test]
    fn free_cells_next_to_unknown_are_frontiers_and_walls_are_not() {
        let grid = TestGrid::from_ascii(
            0.1,
            &[
                "########", "#......?", "#......?", "#...####", "#...?###", "########",
            ],
        )
        .to_occupancy();
        let f = find_frontiers(&grid, 1);
        // Two cells beside the right-hand opening, one beside the unknown pocket.
        assert_eq!(f.count, 3, "{:?}", f.is_frontier);
        assert_eq!(f.regions.len(), 2);
        let opening = f
            .regions
            .iter()
            .find(|r| r.len() == 2)
            .expect("opening region");
        assert!((opening.centroid.x - 0.65).abs() < 1e-9);
        let big = find_frontiers(&grid, 2);
        assert_eq!(big.regions.len(), 1);
        assert_eq!(big.region_mask().iter().filter(|&&m| m).count(), 2);
    }

    #[test]
    fn a_closed_room_has_no_frontier() {
        let grid = TestGrid::from_ascii(0.1, &["#####", "#...#", "#...#", "#####"]).to_occupancy();
        assert_eq!(find_frontiers(&grid, 1).count, 0);
    }
}
