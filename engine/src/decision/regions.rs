//! The building's remaining work as regions: each frontier region and each unseen-floor area,
//! cut along a square tiling of the map, so that a long corridor's frontier or a large hall's
//! unseen floor becomes several places to go rather than one whose centre may lie anywhere.
//! A piece keeps the connected area it came from (a wall between two rooms separates their
//! unseen floor, so a tile holding both gives two regions), so regions follow the spaces they
//! lie in. This is the global layer's unit of work (`decision::tour`).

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
    let g = geometry;
    if g.width == 0 || g.height == 0 {
        return;
    }
    // A cell's tile is its column's and its row's: found once per column and row, not per
    // cell, and the cells sorted into one bucket per tile (a whole map's unseen floor is
    // hundreds of thousands of cells).
    let tile = |c: f64| (c / tile_m).floor() as i64;
    let column_tile: Vec<i64> = (0..g.width)
        .map(|x| tile(g.center_of([g.origin[0] + x as i64, g.origin[1]]).x))
        .collect();
    let row_tile: Vec<i64> = (0..g.height)
        .map(|y| tile(g.center_of([g.origin[0], g.origin[1] + y as i64]).y))
        .collect();
    let (tx0, ty0) = (column_tile[0], row_tile[0]);
    let tiles_across = (column_tile[g.width - 1] - tx0 + 1) as usize;
    let tiles_up = (row_tile[g.height - 1] - ty0 + 1) as usize;
    let mut buckets: Vec<Vec<usize>> = vec![Vec::new(); tiles_across * tiles_up];
    let mut touched: Vec<usize> = Vec::new();
    for component in components {
        for &i in component.cells.iter().filter(|&&i| i < g.len()) {
            let (x, y) = (i % g.width, i / g.width);
            let b = (row_tile[y] - ty0) as usize * tiles_across + (column_tile[x] - tx0) as usize;
            if buckets[b].is_empty() {
                touched.push(b);
            }
            buckets[b].push(i);
        }
        // In the order of the tiles' keys, x first.
        touched.sort_unstable_by_key(|&b| (b % tiles_across, b / tiles_across));
        for b in touched.drain(..) {
            let mut cells = std::mem::take(&mut buckets[b]);
            if cells.len() < min_cells.max(1) {
                continue;
            }
            let tile = [
                tx0 + (b % tiles_across) as i64,
                ty0 + (b / tiles_across) as i64,
            ];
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

    /// The tiling as a per-cell map of tiles does it: the buckets must give the same pieces
    /// in the same order.
    #[test]
    fn the_tile_buckets_give_the_pieces_a_map_of_tiles_gives() {
        let g = GridGeometry {
            resolution_m: 0.05,
            origin: [-37, 11],
            width: 173,
            height: 121,
        };
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
        let mask: Vec<bool> = (0..g.len())
            .map(|_| rand::Rng::random_bool(&mut rng, 0.55))
            .collect();
        let areas = components(&g, &mask, 1);
        for (tile_m, min_cells) in [(1.3, 1), (2.0, 5), (0.7, 2)] {
            let mut regions = Vec::new();
            split_by_tiles(
                &g,
                &areas,
                WorkKind::Frontier,
                tile_m,
                min_cells,
                &mut regions,
            );
            let mut expected = Vec::new();
            for area in &areas {
                let mut pieces: std::collections::BTreeMap<[i64; 2], Vec<usize>> =
                    Default::default();
                for &i in &area.cells {
                    let c = g.center_of(g.cell_at(i));
                    let tile = [(c.x / tile_m).floor() as i64, (c.y / tile_m).floor() as i64];
                    pieces.entry(tile).or_default().push(i);
                }
                for (tile, mut cells) in pieces {
                    if cells.len() < min_cells {
                        continue;
                    }
                    cells.sort_unstable();
                    let mut set = Piece::new(g.width, &cells);
                    for area in components_of(&g, cells.iter().copied(), &mut set, min_cells) {
                        expected.push((tile, area.cells));
                    }
                }
            }
            let got: Vec<_> = regions
                .into_iter()
                .map(|r| (r.key.tile, r.area.cells))
                .collect();
            assert!(expected.len() > 20);
            assert_eq!(got, expected, "tile {tile_m} m");
        }
    }
}
