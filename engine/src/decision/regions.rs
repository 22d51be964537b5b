//! The building's remaining work as regions: each frontier region and each unseen-floor area,
//! cut along a square tiling of the map, so that a long corridor's frontier or a large hall's
//! unseen floor becomes several places to go rather than one whose centre may lie anywhere.
//! A piece keeps the connected area it came from (a wall between two rooms separates their
//! unseen floor, so a tile holding both gives two regions), so regions follow the spaces they
//! lie in. This is the global layer's unit of work (`decision::tour`).

use std::collections::BTreeMap;

use crate::map::components::{components_of, Component, Labelling};
use crate::map::geometry::GridGeometry;

/// What a region holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum WorkKind {
    /// Free floor the camera has not seen.
    Unseen,
    /// Frontier cells: free next to unknown, for the laser.
    Frontier,
}

/// Where a region is, stable while it shrinks: its kind and its tile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct RegionKey {
    pub kind: WorkKind,
    pub tile: [i64; 2],
}

/// One piece of remaining work.
#[derive(Debug, Clone, PartialEq)]
pub struct WorkRegion {
    pub key: RegionKey,
    /// The piece's cells (dense indices into the decision's geometry) and their centroid.
    pub area: Component,
}

/// Cuts each component along tiles of `tile_m` (in the map frame, anchored at 0, so tiles do
/// not move when the grid grows) and keeps the pieces of at least `min_cells`. Pieces come out
/// in the order of their components, then of their tiles: deterministic.
pub fn split_by_tiles(
    geometry: &GridGeometry,
    components: &[Component],
    kind: WorkKind,
    tile_m: f64,
    min_cells: usize,
    out: &mut Vec<WorkRegion>,
) {
    let tile_m = tile_m.max(geometry.resolution_m);
    for component in components {
        let mut pieces: BTreeMap<[i64; 2], Vec<usize>> = BTreeMap::new();
        for &i in &component.cells {
            let c = geometry.center_of(geometry.cell_at(i));
            let tile = [(c.x / tile_m).floor() as i64, (c.y / tile_m).floor() as i64];
            pieces.entry(tile).or_default().push(i);
        }
        for (tile, mut cells) in pieces {
            if cells.len() < min_cells.max(1) {
                continue;
            }
            // Within the tile, the piece may fall apart: two rooms' unseen floor joined only
            // through a door outside the tile. Each part is a region of its own.
            cells.sort_unstable();
            let mut set = Piece::new(geometry.width, &cells);
            let parts = components_of(geometry, cells.iter().copied(), &mut set, min_cells.max(1));
            out.extend(parts.into_iter().map(|area| WorkRegion {
                key: RegionKey { kind, tile },
                area,
            }));
        }
    }
}

/// The cells of one piece as a mask over their bounding box, for labelling its connected
/// parts: a lookup per neighbour, whatever the piece's size.
struct Piece {
    grid_width: usize,
    x0: usize,
    y0: usize,
    width: usize,
    height: usize,
    /// In the piece and not yet taken.
    open: Vec<bool>,
}

impl Piece {
    fn new(grid_width: usize, cells: &[usize]) -> Self {
        let xs = cells.iter().map(|&i| i % grid_width);
        let ys = cells.iter().map(|&i| i / grid_width);
        let (x0, x1) = (xs.clone().min().unwrap_or(0), xs.max().unwrap_or(0));
        let (y0, y1) = (ys.clone().min().unwrap_or(0), ys.max().unwrap_or(0));
        let (width, height) = (x1 + 1 - x0, y1 + 1 - y0);
        let mut open = vec![false; width * height];
        for &i in cells {
            open[(i / grid_width - y0) * width + i % grid_width - x0] = true;
        }
        Self {
            grid_width,
            x0,
            y0,
            width,
            height,
            open,
        }
    }
}

impl Labelling for Piece {
    fn take(&mut self, index: usize) -> bool {
        let (x, y) = (index % self.grid_width, index / self.grid_width);
        if x < self.x0 || y < self.y0 || x - self.x0 >= self.width || y - self.y0 >= self.height {
            return false;
        }
        let k = (y - self.y0) * self.width + x - self.x0;
        std::mem::replace(&mut self.open[k], false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::components::components;

    #[test]
    fn a_long_area_becomes_one_region_per_tile_and_small_pieces_are_dropped() {
        // 10 m x 1 m at 10 cm, from x = 0: tiles of 4 m give pieces of 40, 40 and 20 columns.
        let g = GridGeometry {
            resolution_m: 0.1,
            origin: [0, 0],
            width: 100,
            height: 10,
        };
        let mask = vec![true; g.len()];
        let areas = components(&g, &mask, 1);
        let mut regions = Vec::new();
        split_by_tiles(&g, &areas, WorkKind::Unseen, 4.0, 1, &mut regions);
        let tiles: Vec<_> = regions.iter().map(|r| r.key.tile).collect();
        assert_eq!(tiles, vec![[0, 0], [1, 0], [2, 0]]);
        assert_eq!(regions[0].area.len(), 400);
        assert_eq!(regions[2].area.len(), 200);
        assert!((regions[1].area.centroid.x - 6.0).abs() < 1e-9);
        let mut big = Vec::new();
        split_by_tiles(&g, &areas, WorkKind::Unseen, 4.0, 300, &mut big);
        assert_eq!(big.len(), 2);
    }

    #[test]
    fn two_parts_of_one_area_in_a_tile_are_two_regions() {
        // A U-shaped area: two arms joined below y = 0.5 m; with tiles of 4 m anchored at
        // y = 0.5 (origin row 5), the tile above holds the arms apart.
        let g = GridGeometry {
            resolution_m: 0.1,
            origin: [0, -5],
            width: 30,
            height: 45,
        };
        let mask: Vec<bool> = (0..g.len())
            .map(|i| {
                let [x, y] = g.cell_at(i);
                y < 0 || !(10..20).contains(&x)
            })
            .collect();
        let areas = components(&g, &mask, 1);
        assert_eq!(areas.len(), 1);
        let mut regions = Vec::new();
        split_by_tiles(&g, &areas, WorkKind::Unseen, 4.0, 1, &mut regions);
        let above: Vec<_> = regions.iter().filter(|r| r.key.tile == [0, 0]).collect();
        assert_eq!(above.len(), 2, "{regions:?}");
        assert!(above.iter().all(|r| r.area.len() == 400));
    }
}
