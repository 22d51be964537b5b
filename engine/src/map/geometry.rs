//! Where grid cells are in the world, and a dense layer of per-cell values over that geometry.
//!
//! World cell `[i, j]` covers `[i*res, (i+1)*res) x [j*res, (j+1)*res)`: every layer, and the
//! simulator's ground truth, share this alignment, so cells compare without resampling.

use nalgebra::Point2;

/// A world cell index.
pub type Cell = [i64; 2];

/// Most cells a layer may grow to: 33.5 million, a 290 m square at the default 5 cm, beyond
/// any building (worlds are at most 250 m across, `drivers::world::limits::MAX_EXTENT_M`).
/// A frame that would grow the map past it is refused, never allocated: one bad pose in a
/// log (x = 1e6 m asked for 17 TB) must not take the process down.
pub const MAX_GRID_CELLS: usize = 1 << 25;

/// Why a layer cannot grow to cover a box: it would exceed [`MAX_GRID_CELLS`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("the map would grow to {width} x {height} cells, more than the limit of {MAX_GRID_CELLS}")]
pub struct GrowthRefused {
    pub width: u128,
    pub height: u128,
}

/// The rectangle of world cells a layer stores.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    pub resolution_m: f64,
    /// World cell index of local column 0, row 0.
    pub origin: Cell,
    pub width: usize,
    pub height: usize,
}

impl Default for GridGeometry {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl GridGeometry {
    /// No cells: what a layer has before its first data.
    pub const EMPTY: GridGeometry = GridGeometry {
        resolution_m: 1.0,
        origin: [0, 0],
        width: 0,
        height: 0,
    };

    /// World position of the lower-left corner of local cell (0, 0), metres.
    pub fn origin_m(&self) -> [f64; 2] {
        [
            self.origin[0] as f64 * self.resolution_m,
            self.origin[1] as f64 * self.resolution_m,
        ]
    }

    pub fn cell_of(&self, point: Point2<f64>) -> Cell {
        [
            (point.x / self.resolution_m).floor() as i64,
            (point.y / self.resolution_m).floor() as i64,
        ]
    }

    pub fn center_of(&self, cell: Cell) -> Point2<f64> {
        Point2::new(
            (cell[0] as f64 + 0.5) * self.resolution_m,
            (cell[1] as f64 + 0.5) * self.resolution_m,
        )
    }

    /// Dense index of a world cell, or `None` outside the layer.
    #[inline]
    pub fn index(&self, cell: Cell) -> Option<usize> {
        let cx = cell[0] - self.origin[0];
        let cy = cell[1] - self.origin[1];
        if cx < 0 || cy < 0 || cx >= self.width as i64 || cy >= self.height as i64 {
            return None;
        }
        Some(cy as usize * self.width + cx as usize)
    }

    #[inline]
    pub fn cell_at(&self, index: usize) -> Cell {
        [
            self.origin[0] + (index % self.width) as i64,
            self.origin[1] + (index / self.width) as i64,
        ]
    }

    pub fn len(&self) -> usize {
        self.width * self.height
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Smallest chunk-aligned geometry covering both `self` and the cells `[min, max]`, or
    /// why not: more than [`MAX_GRID_CELLS`]. Worked in i128, so cells near the ends of i64
    /// (a far-out point's index saturates there) cannot overflow into a small size.
    pub fn grown_to_cover(
        &self,
        min: Cell,
        max: Cell,
        chunk: i64,
    ) -> Result<GridGeometry, GrowthRefused> {
        let chunk = i128::from(chunk.max(1));
        let (ox, oy) = (i128::from(self.origin[0]), i128::from(self.origin[1]));
        let lo = [i128::from(min[0]).min(ox), i128::from(min[1]).min(oy)];
        let hi = [
            i128::from(max[0]).max(ox + self.width as i128 - 1),
            i128::from(max[1]).max(oy + self.height as i128 - 1),
        ];
        let lo = [
            lo[0].div_euclid(chunk) * chunk,
            lo[1].div_euclid(chunk) * chunk,
        ];
        let hi = [
            (hi[0].div_euclid(chunk) + 1) * chunk - 1,
            (hi[1].div_euclid(chunk) + 1) * chunk - 1,
        ];
        let (width, height) = ((hi[0] - lo[0] + 1) as u128, (hi[1] - lo[1] + 1) as u128);
        let origin = [i64::try_from(lo[0]), i64::try_from(lo[1])];
        // Either side can be near 2^64 cells: the product is checked, not wrapped.
        let cells = width.checked_mul(height);
        match origin {
            [Ok(x), Ok(y)] if cells.is_some_and(|n| n <= MAX_GRID_CELLS as u128) => {
                Ok(GridGeometry {
                    resolution_m: self.resolution_m,
                    origin: [x, y],
                    width: width as usize,
                    height: height as usize,
                })
            }
            _ => Err(GrowthRefused { width, height }),
        }
    }

    pub fn contains_all(&self, min: Cell, max: Cell) -> bool {
        self.index(min).is_some() && self.index(max).is_some()
    }
}

/// A dense per-cell layer.
#[derive(Debug, Clone)]
pub struct Layer<T> {
    geometry: GridGeometry,
    cells: Vec<T>,
    fill: T,
}

impl<T: Copy> Layer<T> {
    pub fn new(geometry: GridGeometry, fill: T) -> Self {
        Self {
            geometry,
            cells: vec![fill; geometry.len()],
            fill,
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    #[inline]
    pub fn get(&self, cell: Cell) -> Option<T> {
        self.geometry.index(cell).map(|i| self.cells[i])
    }

    /// The value at a cell, or the fill value outside the layer.
    #[inline]
    pub fn get_or_fill(&self, cell: Cell) -> T {
        self.get(cell).unwrap_or(self.fill)
    }

    #[inline]
    pub fn get_mut(&mut self, cell: Cell) -> Option<&mut T> {
        self.geometry.index(cell).map(|i| &mut self.cells[i])
    }

    pub fn as_slice(&self) -> &[T] {
        &self.cells
    }

    pub fn as_mut_slice(&mut self) -> &mut [T] {
        &mut self.cells
    }

    pub fn fill_value(&self) -> T {
        self.fill
    }

    /// Reallocates to `geometry`, keeping the values of the cells both cover (a grown map
    /// contains the old one; a rebuilt one need not).
    pub fn resize_to(&mut self, geometry: GridGeometry) {
        if geometry == self.geometry {
            return;
        }
        let mut cells = vec![self.fill; geometry.len()];
        let old = self.geometry;
        let x0 = old.origin[0].max(geometry.origin[0]);
        let x1 = (old.origin[0] + old.width as i64).min(geometry.origin[0] + geometry.width as i64);
        if x1 > x0 {
            let run = (x1 - x0) as usize;
            for row in 0..old.height {
                let world_row = old.origin[1] + row as i64;
                let (Some(dst), Some(src)) =
                    (geometry.index([x0, world_row]), old.index([x0, world_row]))
                else {
                    continue;
                };
                cells[dst..dst + run].copy_from_slice(&self.cells[src..src + run]);
            }
        }
        self.geometry = geometry;
        self.cells = cells;
    }

    pub fn reset(&mut self, geometry: GridGeometry) {
        self.geometry = geometry;
        self.cells.clear();
        self.cells.resize(geometry.len(), self.fill);
    }

    /// A layer of `cells` on `geometry` (a loaded map), or `None` when the counts differ.
    pub fn from_cells(geometry: GridGeometry, cells: Vec<T>, fill: T) -> Option<Self> {
        (cells.len() == geometry.len()).then_some(Self {
            geometry,
            cells,
            fill,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geom() -> GridGeometry {
        GridGeometry {
            resolution_m: 0.05,
            origin: [-10, -10],
            width: 20,
            height: 20,
        }
    }

    #[test]
    fn cell_of_negative_coordinates_floors() {
        let g = geom();
        assert_eq!(g.cell_of(Point2::new(-0.01, 0.01)), [-1, 0]);
        assert_eq!(g.cell_of(Point2::new(0.049, -0.051)), [0, -2]);
    }

    #[test]
    fn index_round_trips_and_rejects_outside() {
        let g = geom();
        for cell in [[-10, -10], [9, 9], [0, 3]] {
            let i = g.index(cell).expect("inside");
            assert_eq!(g.cell_at(i), cell);
        }
        assert!(g.index([10, 0]).is_none());
        assert!(g.index([0, -11]).is_none());
    }

    #[test]
    fn growth_past_the_cell_limit_is_refused_not_allocated() {
        // Regression: a pose at x = 1e6 m asked for 17 TB, at 1e18 m `capacity overflow`.
        let g = geom();
        for far in [1e6, 1e18, f64::MAX] {
            let c = g.cell_of(Point2::new(far, -far));
            let e = g.grown_to_cover(c, c, 16).unwrap_err();
            assert!(e.to_string().contains("more than the limit"), "{e}");
        }
        let edge = [i64::MIN, i64::MIN];
        assert!(g.grown_to_cover(edge, [i64::MAX, i64::MAX], 16).is_err());
        assert!(g.grown_to_cover([-2000, -2000], [2000, 2000], 16).is_ok());
    }

    #[test]
    fn resize_keeps_values_at_their_world_cells() {
        let mut layer = Layer::new(geom(), 0u8);
        *layer.get_mut([3, -4]).expect("inside") = 7;
        let bigger = geom().grown_to_cover([-30, -5], [40, 12], 16).unwrap();
        assert!(bigger.contains_all([-30, -5], [40, 12]));
        assert!(bigger.contains_all([-10, -10], [9, 9]));
        layer.resize_to(bigger);
        assert_eq!(layer.get([3, -4]), Some(7));
        assert_eq!(layer.get([35, 0]), Some(0));
        assert_eq!(layer.as_slice().iter().filter(|&&v| v == 7).count(), 1);
    }

    /// A grid rebuilt at corrected poses need not contain the old one: the overlap is
    /// kept, the rest dropped (resize_to used to index past its buffer here).
    #[test]
    fn resize_to_a_geometry_that_does_not_contain_the_old_keeps_the_overlap() {
        let mut layer = Layer::new(geom(), 0u8);
        *layer.get_mut([-9, 0]).expect("inside") = 3;
        *layer.get_mut([5, 5]).expect("inside") = 9;
        let shifted = GridGeometry {
            resolution_m: 0.05,
            origin: [0, -2],
            width: 30,
            height: 4,
        };
        layer.resize_to(shifted);
        assert_eq!(layer.get([-9, 0]), None);
        assert_eq!(layer.get([5, 5]), None);
        assert_eq!(layer.as_slice().iter().filter(|&&v| v != 0).count(), 0);
        let mut layer = Layer::new(geom(), 0u8);
        *layer.get_mut([5, 1]).expect("inside") = 9;
        layer.resize_to(shifted);
        assert_eq!(layer.get([5, 1]), Some(9));
    }
}
