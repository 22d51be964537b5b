//! Coverage against ground truth: the share of the true free cells (rasterised at the map
//! resolution, connected to the start) that the laser map has observed and that the camera
//! has seen.
//!
//! "Observed" means known, free or occupied: a true free cell that touches a wall is often
//! mapped occupied, because the wall's laser hits fall on either side of a cell edge, and that
//! is the map being as right as its resolution allows, not a part left unexplored.

use drivers::TruthGrid;

use engine::{Occupancy, OccupancyGrid, ViewMap};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    pub laser: f64,
    pub camera: f64,
}

/// Both coverages. The engine's grid and the truth share cell alignment (see
/// `engine::map::geometry`), so each truth cell is looked up directly.
pub fn measure(truth: &TruthGrid, grid: &OccupancyGrid, view: &ViewMap) -> Coverage {
    let total = truth.free_count();
    if total == 0 {
        return Coverage {
            laser: 0.0,
            camera: 0.0,
        };
    }
    let geometry = *grid.geometry();
    let seen = view.layer();
    let (mut laser, mut camera) = (0usize, 0usize);
    for cell in truth.free_cells() {
        let Some(i) = geometry.index(cell) else {
            continue;
        };
        if grid.state_at_index(i) != Occupancy::Unknown {
            laser += 1;
        }
        if seen.as_slice().get(i).copied().unwrap_or(false) {
            camera += 1;
        }
    }
    Coverage {
        laser: laser as f64 / total as f64,
        camera: camera as f64 / total as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use engine::map::geometry::GridGeometry;
    use engine::map::grid::{Occupancy, OccupancyParams};

    #[test]
    fn coverage_counts_observed_and_seen_truth_cells() {
        // Truth: a 4 x 1 strip of free cells at world cells x 0..4, y 0.
        let truth = TruthGrid {
            resolution_m: 0.05,
            origin_cell: [0, 0],
            width: 4,
            height: 1,
            free: vec![true; 4],
        };
        let g = GridGeometry {
            resolution_m: 0.05,
            origin: [0, 0],
            width: 4,
            height: 1,
        };
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        // Free, occupied (a wall cell the truth calls free: still observed), unknown, free.
        grid.set_from_states(
            &g,
            &[
                Occupancy::Free,
                Occupancy::Occupied,
                Occupancy::Unknown,
                Occupancy::Free,
            ],
        );
        let mut view = ViewMap::new(g);
        let fan = engine::map::visibility::Fan {
            origin: nalgebra::Point2::new(0.025, 0.025),
            start_rad: 0.0,
            end_rad: 0.0,
            range_min_m: 0.0,
            range_max_m: 0.04,
        };
        view.observe(&grid, &fan);
        let c = measure(&truth, &grid, &view);
        assert_eq!(c.laser, 0.75);
        assert_eq!(c.camera, 0.25);
    }
}
