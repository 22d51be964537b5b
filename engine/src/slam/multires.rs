//! A submap precomputed for branch-and-bound matching (Hess et al. 2016, "Real-time loop
//! closure in 2D LIDAR SLAM", section V.C): level 0 scores each cell by how close it is to
//! a wall of the submap; level `h` holds, at every cell, the best level-0 score of the
//! `2^h × 2^h` block that starts there, so that a coarse candidate's score bounds the scores
//! of all the finer candidates it stands for.

use crate::map::geometry::Cell;
use crate::map::grid::{Occupancy, OccupancyGrid};

/// The scores of one submap at every level, as bytes (255 = on a wall) to keep a cache of
/// many submaps small.
#[derive(Debug, Clone)]
pub struct Precomputed {
    resolution_m: f64,
    /// World cell of local (0, 0) on every level: the submap's origin less the padding that
    /// lets a coarse block start before the submap and still reach into it.
    origin: Cell,
    width: usize,
    height: usize,
    levels: Vec<Vec<u8>>,
}

/// The scores within this many cells of a wall (a Gaussian of one cell's sigma).
const KERNEL_RADIUS: i64 = 2;

impl Precomputed {
    /// Precomputes `grid` with `levels` levels (at least 1, at most 12).
    pub fn new(grid: &OccupancyGrid, levels: usize) -> Self {
        let levels = levels.clamp(1, 12);
        let geometry = grid.geometry();
        let pad = (1usize << (levels - 1)) - 1;
        let (width, height) = (geometry.width + pad, geometry.height + pad);
        let origin = [
            geometry.origin[0] - pad as i64,
            geometry.origin[1] - pad as i64,
        ];
        let mut base = vec![0u8; width * height];
        let kernel: Vec<(i64, i64, u8)> = (-KERNEL_RADIUS..=KERNEL_RADIUS)
            .flat_map(|dy| (-KERNEL_RADIUS..=KERNEL_RADIUS).map(move |dx| (dx, dy)))
            .map(|(dx, dy)| {
                let d2 = (dx * dx + dy * dy) as f64;
                (dx, dy, (255.0 * (-0.5 * d2).exp()).round() as u8)
            })
            .collect();
        for index in 0..geometry.len() {
            if grid.state_at_index(index) != Occupancy::Occupied {
                continue;
            }
            let cell = geometry.cell_at(index);
            for &(dx, dy, v) in &kernel {
                let (x, y) = (cell[0] + dx - origin[0], cell[1] + dy - origin[1]);
                if x >= 0 && y >= 0 && (x as usize) < width && (y as usize) < height {
                    let slot = &mut base[y as usize * width + x as usize];
                    *slot = (*slot).max(v);
                }
            }
        }
        let mut all = vec![base];
        for h in 1..levels {
            let step = 1usize << (h - 1);
            let below = &all[h - 1];
            let at = |x: usize, y: usize| -> u8 {
                if x < width && y < height {
                    below[y * width + x]
                } else {
                    0
                }
            };
            let mut level = vec![0u8; width * height];
            for y in 0..height {
                for x in 0..width {
                    level[y * width + x] = at(x, y)
                        .max(at(x + step, y))
                        .max(at(x, y + step))
                        .max(at(x + step, y + step));
                }
            }
            all.push(level);
        }
        Self {
            resolution_m: geometry.resolution_m,
            origin,
            width,
            height,
            levels: all,
        }
    }

    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    pub fn levels(&self) -> usize {
        self.levels.len()
    }

    pub fn origin(&self) -> Cell {
        self.origin
    }

    /// The score (0-255) at local cell (x, y) of `level`; 0 outside.
    #[inline]
    pub fn at(&self, level: usize, x: i64, y: i64) -> u8 {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return 0;
        }
        self.levels[level][y as usize * self.width + x as usize]
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.levels.iter().map(Vec::len).sum()
    }
}
