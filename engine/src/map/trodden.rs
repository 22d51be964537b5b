//! The cells the robot's centre has crossed: the map's record that the robot fits there.
//!
//! A doorway a few centimetres wider than the robot is drawn narrower as soon as the map is
//! a little off (a wall end seen again from a pose a few centimetres wrong lands a cell
//! further in), and the planner, which keeps the footprint half a cell clear of every
//! occupied cell's centre, then shuts the robot in the room it came through that door into:
//! a mission ended `exhausted` in a 10 m² office on willow.json this way. Where the robot has
//! been, its passage is better evidence than those cells: the costmap lets it back through
//! wherever the map is off by less than half the robot's radius (`Costmap`'s trodden class),
//! and the path check and the map-based safety stop agree. A cell that is occupied now (a door
//! that closed, a chair moved into the way) stays blocked, and the laser's own stop still
//! guards against what the map does not hold.

use nalgebra::Point2;

use crate::map::geometry::{GridGeometry, Layer};
use crate::map::raycast::walk;

/// A jump of the pose estimate longer than this (a correction, a relocalisation) is not a
/// stretch the robot drove: only its end is marked.
const MAX_STEP_M: f64 = 1.0;

#[derive(Debug, Clone)]
pub struct TroddenCells {
    cells: Layer<bool>,
    last: Option<Point2<f64>>,
}

impl TroddenCells {
    pub fn new(geometry: GridGeometry) -> Self {
        Self {
            cells: Layer::new(geometry, false),
            last: None,
        }
    }

    /// Follows the grid's geometry (the grid grew or was replaced), keeping the marks both
    /// cover.
    pub fn resize_to(&mut self, geometry: GridGeometry) {
        self.cells.resize_to(geometry);
    }

    /// The marks of a saved map (`cells` on `geometry`), or `None` when the counts differ.
    pub fn from_marks(geometry: GridGeometry, cells: Vec<bool>) -> Option<Self> {
        Some(Self {
            cells: Layer::from_cells(geometry, cells, false)?,
            last: None,
        })
    }

    /// Forgets every mark, for hand-made and loaded maps.
    pub fn reset(&mut self, geometry: GridGeometry) {
        self.cells.reset(geometry);
        self.last = None;
    }

    /// Marks the cells from the last point trodden to `center` (the robot's centre, metres),
    /// each with its 8 neighbours, so the follower's few centimetres off the line stay on it.
    /// Calls `newly(index)` for each cell marked for the first time.
    pub fn tread(&mut self, center: Point2<f64>, mut newly: impl FnMut(usize)) {
        let from = match self.last {
            Some(last) if (center - last).norm() <= MAX_STEP_M => last,
            _ => center,
        };
        self.last = Some(center);
        let geometry = *self.cells.geometry();
        let (w, h) = (geometry.width as i64, geometry.height as i64);
        let cells = self.cells.as_mut_slice();
        walk(&geometry, from, center, |_, [x, y], _| {
            for ny in (y - 1).max(0)..=(y + 1).min(h - 1) {
                for nx in (x - 1).max(0)..=(x + 1).min(w - 1) {
                    let index = (ny * w + nx) as usize;
                    if !cells[index] {
                        cells[index] = true;
                        newly(index);
                    }
                }
            }
            true
        });
    }

    /// Clears the marks of the cells whose centres lie within `radius_m` of `center`, calling
    /// `cleared(index)` for each that had one.
    pub fn forget_within(
        &mut self,
        center: Point2<f64>,
        radius_m: f64,
        mut cleared: impl FnMut(usize),
    ) {
        let geometry = *self.cells.geometry();
        let r = nalgebra::Vector2::new(radius_m, radius_m);
        let (lo, hi) = (geometry.cell_of(center - r), geometry.cell_of(center + r));
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                let Some(index) = geometry.index([cx, cy]) else {
                    continue;
                };
                let cell = &mut self.cells.as_mut_slice()[index];
                if *cell && (geometry.center_of([cx, cy]) - center).norm() <= radius_m {
                    *cell = false;
                    cleared(index);
                }
            }
        }
    }

    /// Marks the cell holding `point` alone (a mark given back, not a drive); calls
    /// `newly(index)` when it had none.
    pub fn mark_at(&mut self, point: Point2<f64>, mut newly: impl FnMut(usize)) {
        let geometry = *self.cells.geometry();
        if let Some(index) = geometry.index(geometry.cell_of(point)) {
            let cell = &mut self.cells.as_mut_slice()[index];
            if !*cell {
                *cell = true;
                newly(index);
            }
        }
    }

    #[inline]
    pub fn contains_index(&self, index: usize) -> bool {
        self.cells.as_slice().get(index).copied().unwrap_or(false)
    }

    pub fn as_slice(&self) -> &[bool] {
        self.cells.as_slice()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> GridGeometry {
        GridGeometry {
            resolution_m: 0.05,
            origin: [0, 0],
            width: 40,
            height: 20,
        }
    }

    #[test]
    fn a_drive_marks_a_three_cell_strip_along_it_once() {
        let mut trodden = TroddenCells::new(geometry());
        let mut marked = Vec::new();
        trodden.tread(Point2::new(0.225, 0.525), |i| marked.push(i));
        trodden.tread(Point2::new(1.225, 0.525), |i| marked.push(i));
        let g = geometry();
        let at = |x: i64, y: i64| g.index([x, y]).expect("inside");
        for x in 4..=24 {
            for y in 9..=11 {
                assert!(
                    trodden.contains_index(at(x, y)),
                    "({x}, {y}) is on the strip"
                );
            }
            assert!(!trodden.contains_index(at(x, 8)) && !trodden.contains_index(at(x, 12)));
        }
        assert!(!trodden.contains_index(at(2, 10)) && !trodden.contains_index(at(26, 10)));
        let mut unique = marked.clone();
        unique.sort_unstable();
        unique.dedup();
        assert_eq!(unique.len(), marked.len(), "each cell is reported once");
        assert_eq!(marked.len(), 23 * 3);
    }

    #[test]
    fn forgetting_clears_only_the_disc() {
        let mut trodden = TroddenCells::new(geometry());
        trodden.tread(Point2::new(0.225, 0.525), |_| {});
        trodden.tread(Point2::new(1.225, 0.525), |_| {});
        let mut cleared = 0;
        trodden.forget_within(Point2::new(0.725, 0.525), 0.11, |_| cleared += 1);
        let g = geometry();
        let at = |x: i64, y: i64| g.index([x, y]).expect("inside");
        assert!(!trodden.contains_index(at(14, 10)) && !trodden.contains_index(at(12, 10)));
        assert!(trodden.contains_index(at(11, 10)) && trodden.contains_index(at(17, 10)));
        assert_eq!(cleared, 5 + 2 * 3);
    }

    #[test]
    fn a_jump_of_the_estimate_is_not_a_drive() {
        let mut trodden = TroddenCells::new(geometry());
        trodden.tread(Point2::new(0.225, 0.525), |_| {});
        trodden.tread(Point2::new(1.825, 0.525), |_| {});
        let g = geometry();
        let middle = g.index([20, 10]).expect("inside");
        assert!(!trodden.contains_index(middle));
        assert!(trodden.contains_index(g.index([36, 10]).expect("inside")));
    }
}
