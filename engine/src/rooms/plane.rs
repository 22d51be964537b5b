//! The working grid of the segmentation: the map's cells with a frame of one non-free cell
//! on every side.
//!
//! The frame means that every free cell has all eight neighbours inside the grid, so the
//! flood fills and wavefronts step by fixed offsets without bounds checks, and a free cell
//! on the map's edge gets the clearance of a cell next to a wall: what lies beyond the map
//! is not known to be floor.

use crate::map::geometry::GridGeometry;
use crate::map::grid::Occupancy;

#[derive(Debug, Clone)]
pub(super) struct Plane {
    /// The map's geometry (without the frame).
    pub geometry: GridGeometry,
    /// Framed width and height: the map's plus two.
    pub width: usize,
    pub height: usize,
    /// Per framed cell: floor for the segmentation (free, or furniture on free floor).
    pub free: Vec<bool>,
}

impl Plane {
    /// The framed grid of a map, or `None` when the framed size does not fit in memory
    /// arithmetic (a map that large could not have been allocated in the first place).
    pub fn new(geometry: &GridGeometry, state: impl Fn(usize) -> Occupancy) -> Option<Plane> {
        let width = geometry.width.checked_add(2)?;
        let height = geometry.height.checked_add(2)?;
        let len = width.checked_mul(height)?;
        let mut free = vec![false; len];
        for y in 0..geometry.height {
            let row = (y + 1) * width + 1;
            for x in 0..geometry.width {
                free[row + x] = state(y * geometry.width + x) == Occupancy::Free;
            }
        }
        Some(Plane {
            geometry: *geometry,
            width,
            height,
            free,
        })
    }

    pub fn len(&self) -> usize {
        self.free.len()
    }

    pub fn resolution_m(&self) -> f64 {
        self.geometry.resolution_m
    }

    /// Area of `cells` cells in square metres.
    pub fn area_m2(&self, cells: usize) -> f64 {
        cells as f64 * self.resolution_m() * self.resolution_m()
    }

    /// Whether a framed cell is part of the frame.
    #[inline]
    pub fn is_frame(&self, p: usize) -> bool {
        let (x, y) = (p % self.width, p / self.width);
        x == 0 || y == 0 || x + 1 == self.width || y + 1 == self.height
    }

    /// The 4-neighbours of a cell that is not on the frame.
    #[inline]
    pub fn neighbours4(&self, p: usize) -> [usize; 4] {
        [p - 1, p + 1, p - self.width, p + self.width]
    }

    /// The 8-neighbours of a cell that is not on the frame.
    #[inline]
    pub fn neighbours8(&self, p: usize) -> [usize; 8] {
        let w = self.width;
        [
            p - w - 1,
            p - w,
            p - w + 1,
            p - 1,
            p + 1,
            p + w - 1,
            p + w,
            p + w + 1,
        ]
    }

    /// Centre of a framed cell in metres.
    #[inline]
    pub fn center_m(&self, p: usize) -> [f64; 2] {
        let res = self.resolution_m();
        let x = self.geometry.origin[0] as f64 + (p % self.width) as f64 - 1.0;
        let y = self.geometry.origin[1] as f64 + (p / self.width) as f64 - 1.0;
        [(x + 0.5) * res, (y + 0.5) * res]
    }

    /// The framed cell holding a point in metres (the inverse of `center_m`), if it is inside
    /// the framed plane.
    pub fn index_of_m(&self, x_m: f64, y_m: f64) -> Option<usize> {
        let res = self.resolution_m();
        let fx = (x_m / res).floor() - self.geometry.origin[0] as f64 + 1.0;
        let fy = (y_m / res).floor() - self.geometry.origin[1] as f64 + 1.0;
        let inside = fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64;
        inside.then(|| fy as usize * self.width + fx as usize)
    }

    /// A corner of the cell lattice, given in framed cell coordinates (corner `(x, y)` is the
    /// lower left one of framed cell `(x, y)`), in metres.
    #[inline]
    pub fn corner_m(&self, x: i64, y: i64) -> [f64; 2] {
        let res = self.resolution_m();
        [
            (self.geometry.origin[0] + x - 1) as f64 * res,
            (self.geometry.origin[1] + y - 1) as f64 * res,
        ]
    }
}
