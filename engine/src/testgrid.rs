//! Hand-made grids for unit tests: one character per cell, first string is the top row.
//! `.` free, `#` occupied, `?` unknown.

use crate::map::geometry::GridGeometry;
use crate::map::grid::{Occupancy, OccupancyGrid, OccupancyParams};
use crate::map::visibility::CellStates;

#[derive(Debug, Clone)]
pub struct TestGrid {
    geometry: GridGeometry,
    cells: Vec<Occupancy>,
}

impl TestGrid {
    pub fn from_ascii(resolution_m: f64, rows: &[&str]) -> Self {
        let height = rows.len();
        let width = rows.iter().map(|r| r.len()).max().unwrap_or(0);
        let mut cells = vec![Occupancy::Unknown; width * height];
        for (r, row) in rows.iter().enumerate() {
            let y = height - 1 - r;
            for (x, ch) in row.chars().enumerate() {
                cells[y * width + x] = match ch {
                    '.' => Occupancy::Free,
                    '#' => Occupancy::Occupied,
                    _ => Occupancy::Unknown,
                };
            }
        }
        Self {
            geometry: GridGeometry {
                resolution_m,
                origin: [0, 0],
                width,
                height,
            },
            cells,
        }
    }

    /// A square room of `cells` x `cells` free cells inside a one-cell wall.
    pub fn walled_square(resolution_m: f64, cells: usize) -> Self {
        let side = cells + 2;
        let rows: Vec<String> = (0..side)
            .map(|r| {
                (0..side)
                    .map(|c| {
                        let edge = r == 0 || c == 0 || r == side - 1 || c == side - 1;
                        if edge {
                            '#'
                        } else {
                            '.'
                        }
                    })
                    .collect()
            })
            .collect();
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        Self::from_ascii(resolution_m, &rows)
    }

    /// The same map as a real occupancy grid (log-odds set to clear values).
    pub fn to_occupancy(&self) -> OccupancyGrid {
        let params = OccupancyParams {
            resolution_m: self.geometry.resolution_m,
            ..OccupancyParams::default()
        };
        let mut grid = OccupancyGrid::new(params);
        grid.set_from_states(&self.geometry, &self.cells);
        grid
    }
}

impl CellStates for TestGrid {
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn state_at(&self, index: usize) -> Occupancy {
        self.cells[index]
    }
}
