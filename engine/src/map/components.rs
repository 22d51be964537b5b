//! Connected components of cells selected by a mask, and the unseen free areas of the view-map.

use nalgebra::Point2;

use crate::map::cellflags::CellFlags;
use crate::map::geometry::GridGeometry;
use crate::map::grid::OccupancyGrid;
use crate::map::viewmap::ViewMap;
use crate::planning::blacklist::Blacklist;

/// A connected set of cells (dense indices into the layer geometry).
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub cells: Vec<usize>,
    pub centroid: Point2<f64>,
}

impl Component {
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }
}

/// A set of cells being labelled.
pub trait Labelling {
    /// True the first time it is asked about a cell of the set (which it then marks taken).
    fn take(&mut self, index: usize) -> bool;
}

/// A cell mask with its own marks.
struct MaskLabelling<'a> {
    mask: &'a [bool],
    taken: Vec<bool>,
}

impl Labelling for MaskLabelling<'_> {
    #[inline]
    fn take(&mut self, index: usize) -> bool {
        let first = self.mask[index] && !self.taken[index];
        self.taken[index] |= first;
        first
    }
}

/// Labels the 8-connected components of the cells where `mask` is true.
/// Components smaller than `min_cells` are dropped.
pub fn components(geometry: &GridGeometry, mask: &[bool], min_cells: usize) -> Vec<Component> {
    let mut labelling = MaskLabelling {
        mask,
        taken: vec![false; mask.len()],
    };
    components_of(geometry, 0..mask.len(), &mut labelling, min_cells)
}

/// The 8-connected components of a labelling's cells, each grown from the first of `starts`
/// (increasing indices) in it, neighbours in row order: the same components, cells in the
/// same order, as [`components`] on a mask of those cells when `starts` holds all of them.
/// Components smaller than `min_cells` are dropped.
pub fn components_of(
    geometry: &GridGeometry,
    starts: impl IntoIterator<Item = usize>,
    set: &mut impl Labelling,
    min_cells: usize,
) -> Vec<Component> {
    let (w, h) = (geometry.width as i64, geometry.height as i64);
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for start in starts {
        if !set.take(start) {
            continue;
        }
        stack.push(start);
        let mut cells = Vec::new();
        let (mut sx, mut sy) = (0.0, 0.0);
        while let Some(i) = stack.pop() {
            cells.push(i);
            let (x, y) = ((i % geometry.width) as i64, (i / geometry.width) as i64);
            sx += x as f64;
            sy += y as f64;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nx, ny) = (x + dx, y + dy);
                    if nx < 0 || ny < 0 || nx >= w || ny >= h {
                        continue;
                    }
                    let n = (ny * w + nx) as usize;
                    if set.take(n) {
                        stack.push(n);
                    }
                }
            }
        }
        if cells.len() >= min_cells {
            let n = cells.len() as f64;
            let r = geometry.resolution_m;
            let centroid = Point2::new(
                (geometry.origin[0] as f64 + sx / n + 0.5) * r,
                (geometry.origin[1] as f64 + sy / n + 0.5) * r,
            );
            out.push(Component { cells, centroid });
        }
    }
    out
}

/// Free cells the camera has not seen yet, grouped into connected areas (paper, Fig. 1 right).
/// A decision gets them from its [`CellFlags`]; this is for tools and tests.
pub fn unseen_areas(grid: &OccupancyGrid, view: &ViewMap, min_cells: usize) -> Vec<Component> {
    let mut cells = CellFlags::default();
    cells.rebuild(grid, Some(view), &Blacklist::default());
    cells.unseen_areas(min_cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    #[test]
    fn diagonal_cells_join_and_small_components_drop() {
        let grid = TestGrid::from_ascii(1.0, &["x...x", ".x..x", "....x", "x...."]);
        let g = *crate::map::visibility::CellStates::geometry(&grid);
        let rows = ["x...x", ".x..x", "....x", "x...."];
        let mut mask = vec![false; g.len()];
        for (r, row) in rows.iter().enumerate() {
            for (c, ch) in row.chars().enumerate() {
                mask[(3 - r) * 5 + c] = ch == 'x';
            }
        }
        let all = components(&g, &mask, 1);
        assert_eq!(all.len(), 3, "{all:?}");
        let sizes: Vec<usize> = all.iter().map(Component::len).collect();
        assert!(sizes.contains(&2) && sizes.contains(&3) && sizes.contains(&1));
        let big = components(&g, &mask, 2);
        assert_eq!(big.len(), 2);
        let column = big.iter().find(|c| c.len() == 3).expect("column");
        assert!((column.centroid.x - 4.5).abs() < 1e-9);
        assert!((column.centroid.y - 2.5).abs() < 1e-9);
    }

    #[test]
    fn unseen_areas_exclude_seen_and_non_free_cells() {
        let grid =
            TestGrid::from_ascii(0.1, &["....#....", "....#....", "....#...."]).to_occupancy();
        let view = ViewMap::new(*grid.geometry());
        let areas = unseen_areas(&grid, &view, 1);
        assert_eq!(areas.len(), 2);
        assert!(areas.iter().all(|a| a.len() == 12));
    }
}
