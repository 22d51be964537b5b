//! What a decision needs to know about each cell, in one byte: its state, whether the camera
//! has seen it, whether it is blacklisted, whether it is a frontier cell, and whether each gain
//! counts it. Built at the start of a decision in a few tight passes over bytes, it replaces
//! the separate passes (coverage counts, frontier detection, frontier mask, blacklist mask,
//! two summed-area tables) that each walked the whole grid, and the gains' rays read one byte
//! per cell instead of a log-odds value and three masks.

use crate::map::components::{components_of, Component, Labelling};
use crate::map::geometry::GridGeometry;
use crate::map::grid::OccupancyGrid;
use crate::map::integral::BlockSums;
use crate::map::viewmap::ViewMap;
use crate::planning::blacklist::Blacklist;

/// Known free.
pub const FREE: u8 = 1 << 0;
/// Known occupied. A cell with neither bit is unknown.
pub const OCCUPIED: u8 = 1 << 1;
/// Seen by the camera (view-map).
pub const SEEN: u8 = 1 << 2;
/// In a blacklisted area.
pub const EXCLUDED: u8 = 1 << 3;
/// Free with an unknown 4-neighbour, or on the grid's edge (beyond it is unknown).
pub const FRONTIER: u8 = 1 << 4;
/// Counted by the camera gain: free, unseen and not excluded.
pub const CAMERA: u8 = 1 << 5;
/// Counted by the laser gain: a frontier cell of a region kept by
/// [`CellFlags::frontier_regions`], not excluded.
pub const LASER: u8 = 1 << 6;
/// Scratch mark of the component labelling.
const TAKEN: u8 = 1 << 7;

#[derive(Debug, Clone)]
pub struct CellFlags {
    geometry: GridGeometry,
    flags: Vec<u8>,
    /// Free cells, and those of them seen.
    free: usize,
    seen_free: usize,
    /// Frontier cells, in increasing index order.
    frontier: Vec<usize>,
    /// One row's scratch.
    row: Vec<u8>,
    /// Where [`CAMERA`] and [`LASER`] cells may be.
    camera_blocks: BlockSums,
    laser_blocks: BlockSums,
}

impl Default for CellFlags {
    fn default() -> Self {
        Self {
            geometry: GridGeometry::EMPTY,
            flags: Vec::new(),
            free: 0,
            seen_free: 0,
            frontier: Vec::new(),
            row: Vec::new(),
            camera_blocks: BlockSums::default(),
            laser_blocks: BlockSums::default(),
        }
    }
}

impl CellFlags {
    /// Flags for `grid` as it is now: states, what `view` has seen (nothing without one;
    /// it must follow the grid's geometry), blacklisted areas, frontier cells. No cell is
    /// [`LASER`] until [`CellFlags::frontier_regions`].
    pub fn rebuild(&mut self, grid: &OccupancyGrid, view: Option<&ViewMap>, blacklist: &Blacklist) {
        let g = *grid.geometry();
        let (w, h) = (g.width, g.height);
        self.geometry = g;
        self.flags.clear();
        self.flags.resize(g.len(), 0);
        self.camera_blocks.reset(w, h);
        self.laser_blocks.reset(w, h);
        self.laser_blocks.finish();
        let log_odds = grid.log_odds();
        let p = grid.params();
        let (occupied_above, free_below) = (p.occupied_threshold, p.free_threshold);
        // Branch-free, so that it vectorises: the states are those of `OccupancyGrid::classify`.
        let flags_of = |lo: f32, seen: bool| {
            let occupied = lo > occupied_above;
            let free = !occupied & (lo < free_below);
            (u8::from(free) * FREE)
                | (u8::from(occupied) * OCCUPIED)
                | (u8::from(seen) * SEEN)
                | (u8::from(free & !seen) * CAMERA)
        };
        match view {
            Some(view) => {
                debug_assert_eq!(view.layer().geometry(), &g);
                let seen = view.layer().as_slice();
                for ((f, &lo), &s) in self.flags.iter_mut().zip(log_odds).zip(seen) {
                    *f = flags_of(lo, s);
                }
            }
            None => {
                for (f, &lo) in self.flags.iter_mut().zip(log_odds) {
                    *f = flags_of(lo, false);
                }
            }
        }
        // Counted a row at a time in 32 bits, which vectorises better than one 64-bit sum.
        (self.free, self.seen_free) = (0, 0);
        for row in self.flags.chunks(w.max(1)) {
            let (mut free, mut seen_free) = (0u32, 0u32);
            for &f in row {
                free += u32::from(f & FREE);
                seen_free += u32::from(f & (FREE | SEEN) == FREE | SEEN);
            }
            self.free += free as usize;
            self.seen_free += seen_free as usize;
        }
        blacklist.for_each_cell(&g, |i| {
            self.flags[i] = (self.flags[i] | EXCLUDED) & !CAMERA;
        });
        // Frontier cells, and where the camera gain's cells are.
        self.frontier.clear();
        self.row.clear();
        self.row.resize(w, 0);
        let unknown = |f: u8| u8::from(f & (FREE | OCCUPIED) == 0);
        for y in 0..h {
            let row = &self.flags[y * w..(y + 1) * w];
            let mark = &mut self.row[..];
            if y == 0 || y + 1 == h || w < 3 {
                // Beyond the grid is unknown: every free cell on its edge is a frontier cell.
                for (m, &f) in mark.iter_mut().zip(row) {
                    *m = f & FREE;
                }
            } else {
                let (up, down) = (&self.flags[(y + 1) * w..], &self.flags[(y - 1) * w..]);
                mark[0] = row[0] & FREE;
                mark[w - 1] = row[w - 1] & FREE;
                for x in 1..w - 1 {
                    let beside = unknown(row[x - 1])
                        | unknown(row[x + 1])
                        | unknown(up[x])
                        | unknown(down[x]);
                    mark[x] = row[x] & FREE & beside;
                }
            }
            // Few cells are frontier cells, and camera cells come in areas: look at eight
            // at a time.
            for (c, (marks, flags)) in mark.chunks(8).zip(row.chunks(8)).enumerate() {
                if eight(marks) != 0 {
                    for (k, &m) in marks.iter().enumerate() {
                        if m != 0 {
                            self.frontier.push(y * w + c * 8 + k);
                        }
                    }
                }
                let camera =
                    (eight(flags) & (u64::from(CAMERA) * 0x0101_0101_0101_0101)).count_ones();
                if camera > 0 {
                    self.camera_blocks.add(c * 8, y, camera);
                }
            }
        }
        for &i in &self.frontier {
            self.flags[i] |= FRONTIER;
        }
        self.camera_blocks.finish();
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Bounds the exploration to the cells `inside` marks (dense over the geometry; the
    /// operator's boundary, map/zones.rs): outside, no cell is a frontier or counted by a
    /// gain, none is unseen floor (marked seen and excluded), and the coverage counts only
    /// the cells inside. Called after [`CellFlags::rebuild`], before the regions are taken.
    pub fn bound(&mut self, inside: &[bool]) {
        if inside.len() != self.flags.len() {
            return;
        }
        let (mut free_out, mut seen_free_out) = (0, 0);
        for (f, &keep) in self.flags.iter_mut().zip(inside) {
            if !keep {
                free_out += usize::from(*f & FREE != 0);
                seen_free_out += usize::from(*f & (FREE | SEEN) == FREE | SEEN);
                *f = (*f | SEEN | EXCLUDED) & !(CAMERA | FRONTIER | LASER);
            }
        }
        self.free -= free_out;
        self.seen_free -= seen_free_out;
        self.frontier.retain(|&i| inside[i]);
        let w = self.geometry.width;
        self.camera_blocks.reset(w, self.geometry.height);
        for (i, &f) in self.flags.iter().enumerate() {
            if f & CAMERA != 0 {
                self.camera_blocks.add(i % w, i / w, 1);
            }
        }
        self.camera_blocks.finish();
    }

    /// The flags, row-major over the geometry.
    #[inline]
    pub fn flags(&self) -> &[u8] {
        &self.flags
    }

    /// (seen free cells, free cells): the camera's coverage of the known free area.
    pub fn coverage(&self) -> (usize, usize) {
        (self.seen_free, self.free)
    }

    /// The frontier cells, in increasing index order.
    pub fn frontier_cells(&self) -> &[usize] {
        &self.frontier
    }

    /// Takes the frontier cells `dormant` names out of the frontier (decision/dormant.rs).
    pub fn put_to_sleep(&mut self, dormant: impl Fn(usize) -> bool) {
        let flags = &mut self.flags;
        self.frontier.retain(|&i| {
            let asleep = dormant(i);
            if asleep {
                flags[i] &= !FRONTIER;
            }
            !asleep
        });
    }

    /// Frontier cells.
    pub fn frontier_count(&self) -> usize {
        self.frontier.len()
    }

    /// Where the [`CAMERA`] cells may be.
    pub fn camera_blocks(&self) -> &BlockSums {
        &self.camera_blocks
    }

    /// Where the [`LASER`] cells may be.
    pub fn laser_blocks(&self) -> &BlockSums {
        &self.laser_blocks
    }

    /// The 8-connected regions of frontier cells at least `min_cells` large, whose cells not
    /// excluded become [`LASER`]. Isolated frontier cells are mostly gaps between laser hits
    /// along walls, not openings worth going to.
    pub fn frontier_regions(&mut self, min_cells: usize) -> Vec<Component> {
        let geometry = self.geometry;
        let mut set = FlagLabelling {
            flags: &mut self.flags,
            mask: FRONTIER,
            value: FRONTIER,
        };
        let regions = components_of(
            &geometry,
            self.frontier.iter().copied(),
            &mut set,
            min_cells,
        );
        for &i in &self.frontier {
            self.flags[i] &= !(TAKEN | LASER);
        }
        self.laser_blocks.reset(geometry.width, geometry.height);
        for r in &regions {
            for &i in &r.cells {
                if self.flags[i] & EXCLUDED == 0 {
                    self.flags[i] |= LASER;
                    self.laser_blocks
                        .add(i % geometry.width, i / geometry.width, 1);
                }
            }
        }
        self.laser_blocks.finish();
        regions
    }

    /// Free cells the camera has not seen yet, in 8-connected areas at least `min_cells`
    /// large (paper, Fig. 1 right). Blacklisted cells count too.
    pub fn unseen_areas(&mut self, min_cells: usize) -> Vec<Component> {
        let geometry = self.geometry;
        let n = self.flags.len();
        let mut set = FlagLabelling {
            flags: &mut self.flags,
            mask: FREE | SEEN,
            value: FREE,
        };
        let areas = components_of(&geometry, 0..n, &mut set, min_cells);
        for f in &mut self.flags {
            *f &= !TAKEN;
        }
        areas
    }
}

/// Up to eight flag bytes as one word (missing ones zero).
#[inline]
fn eight(bytes: &[u8]) -> u64 {
    let mut word = [0; 8];
    word[..bytes.len()].copy_from_slice(bytes);
    u64::from_le_bytes(word)
}

/// The cells whose flags, masked, equal a value.
struct FlagLabelling<'a> {
    flags: &'a mut [u8],
    mask: u8,
    value: u8,
}

impl Labelling for FlagLabelling<'_> {
    #[inline]
    fn take(&mut self, index: usize) -> bool {
        let f = self.flags[index];
        let first = f & TAKEN == 0 && f & self.mask == self.value;
        if first {
            self.flags[index] = f | TAKEN;
        }
        first
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::components::components;
    use crate::map::grid::Occupancy;
    use crate::testgrid::TestGrid;
    use drivers::RobotSpec;
    use nalgebra::Point2;

    fn grid() -> OccupancyGrid {
        TestGrid::from_ascii(
            0.1,
            &[
                "##########",
                "#......?.#",
                "#.##.....?",
                "#.#?#.##.#",
                "#...?....#",
                "##.#######",
            ],
        )
        .to_occupancy()
    }

    #[test]
    fn states_coverage_and_frontier_cells() {
        let grid = grid();
        let g = *grid.geometry();
        let mut view = ViewMap::new(g);
        let camera = RobotSpec::default().camera;
        view.observe(
            &grid,
            &ViewMap::camera_fan(&camera, &drivers::Pose2::new(0.15, 0.45, 0.0), 0.0),
        );
        let mut cells = CellFlags::default();
        cells.rebuild(&grid, Some(&view), &Blacklist::default());
        assert_eq!(cells.coverage(), view.coverage_of(&grid));
        for i in 0..g.len() {
            let f = cells.flags()[i];
            let state = grid.state_at_index(i);
            assert_eq!(f & FREE != 0, state == Occupancy::Free);
            assert_eq!(f & OCCUPIED != 0, state == Occupancy::Occupied);
            assert_eq!(f & SEEN != 0, view.is_seen_index(i));
            assert_eq!(
                f & CAMERA != 0,
                state == Occupancy::Free && !view.is_seen_index(i)
            );
            // Free with an unknown 4-neighbour or on the edge.
            let [x, y] = g.cell_at(i);
            let unknown = |c: [i64; 2]| grid.state(c) == Occupancy::Unknown;
            let frontier = state == Occupancy::Free
                && (x == 0
                    || y == 0
                    || x + 1 == g.width as i64
                    || y + 1 == g.height as i64
                    || [[x - 1, y], [x + 1, y], [x, y - 1], [x, y + 1]]
                        .into_iter()
                        .any(unknown));
            assert_eq!(f & FRONTIER != 0, frontier, "at {:?}", [x, y]);
            assert_eq!(f & LASER, 0);
        }
        // The opening in the bottom wall is on the edge; the unknown pockets have frontier
        // cells beside them.
        assert!(cells.frontier_count() >= 6);
    }

    #[test]
    fn regions_are_the_mask_components_and_excluded_cells_do_not_count() {
        let grid = grid();
        let g = *grid.geometry();
        let mut cells = CellFlags::default();
        cells.rebuild(&grid, None, &Blacklist::default());
        let mask: Vec<bool> = cells.flags().iter().map(|f| f & FRONTIER != 0).collect();
        for min in [1, 2, 3] {
            let regions = cells.frontier_regions(min);
            assert_eq!(regions, components(&g, &mask, min));
            let laser: Vec<bool> = cells.flags().iter().map(|f| f & LASER != 0).collect();
            let mut kept = vec![false; g.len()];
            for r in &regions {
                for &i in &r.cells {
                    kept[i] = true;
                }
            }
            assert_eq!(laser, kept);
        }
        let mut blacklist = Blacklist::default();
        blacklist.add(Point2::new(0.85, 0.35), 0.25);
        cells.rebuild(&grid, None, &blacklist);
        let regions = cells.frontier_regions(1);
        let excluded = blacklist.mask(&g);
        for r in &regions {
            for &i in &r.cells {
                let f = cells.flags()[i];
                assert_eq!(f & EXCLUDED != 0, excluded[i]);
                assert_eq!(f & LASER != 0, !excluded[i]);
            }
        }
        assert!(excluded.iter().any(|&e| e));
        for (i, &e) in excluded.iter().enumerate() {
            assert!(!e || cells.flags()[i] & CAMERA == 0);
        }
    }

    #[test]
    fn unseen_areas_are_the_components_of_unseen_free_cells() {
        let grid = grid();
        let g = *grid.geometry();
        let mut cells = CellFlags::default();
        cells.rebuild(&grid, None, &Blacklist::default());
        // Labelling frontier regions first must not disturb the areas.
        cells.frontier_regions(1);
        let mask: Vec<bool> = (0..g.len())
            .map(|i| grid.state_at_index(i) == Occupancy::Free)
            .collect();
        assert_eq!(cells.unseen_areas(2), components(&g, &mask, 2));
        assert_eq!(cells.unseen_areas(2), components(&g, &mask, 2), "again");
    }
}
