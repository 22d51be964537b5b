//! Ground truth for scoring: which grid cells are floor the robot could reach.

/// Free cells of a world on a grid aligned with the engine's: world cell `[i, j]` covers
/// `[i * res, (i + 1) * res) x [j * res, (j + 1) * res)`.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthGrid {
    pub resolution_m: f64,
    /// World cell index `(floor(x / res), floor(y / res))` of column 0 / row 0.
    pub origin_cell: [i64; 2],
    pub width: usize,
    pub height: usize,
    /// Row-major, row = y index; `true` = free AND 4-connected to the start cell.
    pub free: Vec<bool>,
}

impl TruthGrid {
    /// An empty grid, returned when no grid can be built (see [`crate::World::truth_grid`]).
    pub fn empty(resolution_m: f64) -> Self {
        Self {
            resolution_m,
            origin_cell: [0, 0],
            width: 0,
            height: 0,
            free: Vec::new(),
        }
    }

    pub fn free_count(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }

    /// Free floor area in square metres.
    pub fn free_area_m2(&self) -> f64 {
        self.free_count() as f64 * self.resolution_m * self.resolution_m
    }

    fn index(&self, cell: [i64; 2]) -> Option<usize> {
        let x = cell[0].checked_sub(self.origin_cell[0])?;
        let y = cell[1].checked_sub(self.origin_cell[1])?;
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return None;
        }
        Some(y as usize * self.width + x as usize)
    }

    /// Whether a world cell is free; cells outside the grid are not.
    pub fn is_free_cell(&self, cell: [i64; 2]) -> bool {
        self.index(cell).is_some_and(|i| self.free[i])
    }

    /// World cell containing a point.
    pub fn cell_of(&self, p: [f64; 2]) -> [i64; 2] {
        [
            (p[0] / self.resolution_m).floor() as i64,
            (p[1] / self.resolution_m).floor() as i64,
        ]
    }

    /// World cell indices of every free cell, row by row.
    pub fn free_cells(&self) -> impl Iterator<Item = [i64; 2]> + '_ {
        self.free
            .iter()
            .enumerate()
            .filter(|(_, &f)| f)
            .map(|(i, _)| {
                [
                    self.origin_cell[0] + (i % self.width) as i64,
                    self.origin_cell[1] + (i / self.width) as i64,
                ]
            })
    }

    /// Centre of a world cell, in metres.
    pub fn cell_center(&self, cell: [i64; 2]) -> [f64; 2] {
        [
            (cell[0] as f64 + 0.5) * self.resolution_m,
            (cell[1] as f64 + 0.5) * self.resolution_m,
        ]
    }

    /// True when no free cell lies on the grid's edge. Grids are built one cell larger than the
    /// walls, so a free edge cell means the free space leaks out of the world.
    pub fn is_closed(&self) -> bool {
        let (w, h) = (self.width, self.height);
        if w == 0 || h == 0 {
            return true;
        }
        let row_free = |y: usize| self.free[y * w..(y + 1) * w].iter().any(|&f| f);
        let col_free = |x: usize| (0..h).any(|y| self.free[y * w + x]);
        !(row_free(0) || row_free(h - 1) || col_free(0) || col_free(w - 1))
    }
}
