//! A coarse copy of the costmap, for distances that need not be exact to the cell: the
//! global tour's distances between regions (`region_distances`). A block of `b x b` cells is
//! passable when any of its cells is, at the cheapest factor among them, and two side by side
//! blocks are linked when a passable cell of one touches a passable cell of the other across
//! their border. A diagonal step needs all four links around it, as a fine diagonal needs
//! both cells beside it.
//!
//! The block is small enough that the passable cells inside one cannot lie on both sides of
//! a wall: the costmap keeps passable cells at least its smallest clearance from any
//! occupied cell, so two on either side of a wall one cell thick are farther apart than a
//! block's diagonal. So a block is one place, and the coarse graph does not pass through walls.
//!
//! Costs over it are optimistic: a block counts its cheapest cell, where a path through it
//! cannot always keep to the cheapest cells (a door's middle, a wall's far side). Through
//! doors and along walls they come out about a tenth below the exact map's
//! (`travel_costs` tests).

use crate::map::changes::{ChangeStamp, Changed};
use crate::planning::costmap::Costmap;
use crate::planning::dijkstra_queue::{Buckets, DijkstraQueue, Heap, Queues};

/// The owner of a block no seed reached (see [`CoarseGrid::expand`]).
pub const NO_OWNER: u32 = u32::MAX;

const EAST: u8 = 1;
const NORTH: u8 = 2;

/// Blocks wider than this many cells would blur rooms into their neighbours.
const MAX_BLOCK_CELLS: usize = 8;

#[derive(Debug, Clone)]
pub struct CoarseGrid {
    /// Cells per block side.
    block: usize,
    /// What a step between blocks costs: half its length, straight and diagonal, and the
    /// most a block left counts (the travel map's rule, so the two agree).
    half_straight_m: f64,
    half_diagonal_m: f64,
    tight_factor: f64,
    /// No block has a finite factor outside these bounds.
    factor_range: (f64, f64),
    /// The fine grid's width and cell count, to map its dense indices.
    fine_width: usize,
    fine_len: usize,
    /// Blocks across and up, without the padding ring.
    width: usize,
    height: usize,
    /// The costmap as of the last rebuild or update, for [`CoarseGrid::update`].
    synced: ChangeStamp,
    /// Cheapest cost factor per block, infinite when none of its cells is passable; with a
    /// ring of blocked blocks around, as the costmap's factors have.
    factor: Vec<f32>,
    /// Per block, [`EAST`] and [`NORTH`]: linked to the block on that side.
    links: Vec<u8>,
    /// Per block, its passable cells: bit `row * block + column`.
    masks: Vec<u64>,
    /// Per block, the moves out of it (see [`CoarseGrid::neighbours`]), from the links.
    moves: Vec<u8>,
}

/// Whether the cells of `mask` (a `b x b` block, bit `row * b + column`) are 4-connected
/// among themselves. (A fine diagonal step needs both cells beside it passable, so
/// 8-connected passable cells are 4-connected too.)
fn connected_within(mask: u64, b: usize) -> bool {
    let column = |k: usize| (0..b).fold(0u64, |m, row| m | (1 << (row * b + k)));
    let (not_first, not_last) = (!column(0), !column(b - 1));
    let mut reached = mask & mask.wrapping_neg();
    loop {
        let grown = (reached
            | ((reached << 1) & not_first)
            | ((reached >> 1) & not_last)
            | (reached << b)
            | (reached >> b))
            & mask;
        if grown == reached {
            return reached == mask;
        }
        reached = grown;
    }
}

impl Default for CoarseGrid {
    fn default() -> Self {
        Self {
            block: 1,
            half_straight_m: 0.0,
            half_diagonal_m: 0.0,
            tight_factor: 1.0,
            factor_range: (1.0, 1.0),
            fine_width: 0,
            fine_len: 0,
            width: 0,
            height: 0,
            synced: ChangeStamp::NEVER,
            factor: Vec::new(),
            links: Vec::new(),
            masks: Vec::new(),
            moves: Vec::new(),
        }
    }
}

/// A box of blocks, in block columns and rows without the padding ring.
struct Blocks {
    x: std::ops::Range<usize>,
    y: std::ops::Range<usize>,
}

/// Cells per block side for `costmap`: the largest whose diagonal between cell centres is
/// shorter than two smallest clearances less a cell (the narrowest a wall can separate two
/// passable cells), at least one.
pub fn block_cells(costmap: &Costmap) -> usize {
    let p = costmap.params();
    let res = costmap.geometry().resolution_m;
    let clearance = p.trodden_radius_m.min(p.squeeze_radius_m);
    let apart = 2.0 * clearance - res;
    if !(res > 0.0 && apart > 0.0) {
        return 1;
    }
    // (b - 1) * res * sqrt(2) < apart.
    let b = (apart / (res * std::f64::consts::SQRT_2)).ceil() as usize;
    b.clamp(1, MAX_BLOCK_CELLS)
}

impl CoarseGrid {
    /// Recomputes from `costmap`, reusing the buffers.
    pub fn rebuild(&mut self, costmap: &Costmap) {
        let g = *costmap.geometry();
        let b = block_cells(costmap);
        let (cw, ch) = (g.width.div_ceil(b), g.height.div_ceil(b));
        self.block = b;
        let block_m = b as f64 * g.resolution_m;
        self.half_straight_m = 0.5 * block_m;
        self.half_diagonal_m = 0.5 * std::f64::consts::SQRT_2 * block_m;
        self.tight_factor = costmap.params().tight_factor;
        self.factor_range = costmap.factor_range();
        self.fine_width = g.width;
        self.fine_len = g.len();
        self.width = cw;
        self.height = ch;
        self.synced = costmap.change_stamp();
        let len = (cw + 2) * (ch + 2);
        self.factor.clear();
        self.factor.resize(len, f32::INFINITY);
        self.links.clear();
        self.links.resize(len, 0);
        self.masks.clear();
        self.masks.resize(len, 0);
        self.moves.clear();
        self.moves.resize(len, 0);
        let all = Blocks { x: 0..cw, y: 0..ch };
        self.compute_blocks(costmap, &all);
        self.drop_split_blocks(&all);
        self.compute_moves(&all);
    }

    /// Brings the copy up to date with `costmap`, recomputing only the blocks near the cells
    /// whose factors changed since the last rebuild or update: the same blocks as a
    /// rebuild, bit for bit. Rebuilds when the costmap's geometry changed.
    pub fn update(&mut self, costmap: &Costmap) {
        let g = *costmap.geometry();
        let same_shape = !self.factor.is_empty()
            && self.block == block_cells(costmap)
            && self.fine_width == g.width
            && self.fine_len == g.len()
            && self.tight_factor == costmap.params().tight_factor;
        let changed = if same_shape {
            costmap.changed_since(&self.synced)
        } else {
            Changed::Everything
        };
        let window = match changed {
            Changed::Everything => return self.rebuild(costmap),
            Changed::Nothing => None,
            Changed::Window(window) => Some(window),
        };
        self.synced = costmap.change_stamp();
        self.factor_range = costmap.factor_range();
        let Some(w) = window else { return };
        let (b, cw, ch) = (self.block, self.width, self.height);
        // The blocks holding changed cells, and those west and south of them, whose links
        // read the changed blocks' first column and row.
        let changed = Blocks {
            x: (w.x0 / b).saturating_sub(1)..(w.x1 / b + 1).min(cw),
            y: (w.y0 / b).saturating_sub(1)..(w.y1 / b + 1).min(ch),
        };
        let s = cw + 2;
        for by in changed.y.clone() {
            for c in (by + 1) * s + 1 + changed.x.start..(by + 1) * s + 1 + changed.x.end {
                self.factor[c] = f32::INFINITY;
                self.links[c] = 0;
                self.masks[c] = 0;
            }
        }
        self.compute_blocks(costmap, &changed);
        // A split block east or north of them takes their links to it away again.
        self.drop_split_blocks(&Blocks {
            x: changed.x.start..(changed.x.end + 1).min(cw),
            y: changed.y.start..(changed.y.end + 1).min(ch),
        });
        // A block's moves read its neighbours' links.
        self.compute_moves(&Blocks {
            x: changed.x.start.saturating_sub(1)..(changed.x.end + 1).min(cw),
            y: changed.y.start.saturating_sub(1)..(changed.y.end + 1).min(ch),
        });
    }

    /// Factors, masks and links of the blocks of `blocks` (which hold infinite factors and
    /// no masks or links yet), from the costmap's cells.
    fn compute_blocks(&mut self, costmap: &Costmap, blocks: &Blocks) {
        let g = *costmap.geometry();
        let b = self.block;
        let fine = costmap.padded_factors();
        let (pw, s) = (g.width + 2, self.width + 2);
        for y in blocks.y.start * b..(blocks.y.end * b).min(g.height) {
            let row = (y + 1) * pw + 1;
            let coarse_row = (y / b + 1) * s + 1;
            let north_edge = y % b == b - 1;
            let row_bit = (y % b) * b;
            for bx in blocks.x.clone() {
                let c = coarse_row + bx;
                let (x0, x1) = (bx * b, ((bx + 1) * b).min(g.width));
                let mut least = self.factor[c];
                let mut north = false;
                let mut mask = 0u64;
                for x in x0..x1 {
                    let f = fine[row + x];
                    if f.is_finite() {
                        least = least.min(f);
                        mask |= 1 << (row_bit + x - x0);
                        // The cell above is on the padding ring past the last row: blocked.
                        north |= north_edge && fine[row + pw + x].is_finite();
                    }
                }
                self.factor[c] = least;
                self.masks[c] |= mask;
                // The block's last cell and the next block's first (the padding ring past
                // the last column: blocked).
                let east = fine[row + x1 - 1].is_finite() && fine[row + x1].is_finite();
                self.links[c] |= (u8::from(east) * EAST) | (u8::from(north) * NORTH);
            }
        }
    }

    /// The moves out of the blocks of `blocks`, from the links.
    fn compute_moves(&mut self, blocks: &Blocks) {
        let s = self.width + 2;
        for by in blocks.y.clone() {
            for c in (by + 1) * s + 1 + blocks.x.start..(by + 1) * s + 1 + blocks.x.end {
                self.moves[c] = if self.factor[c].is_finite() {
                    self.moves_from_links(c)
                } else {
                    0
                };
            }
        }
    }

    /// A block whose passable cells fall apart inside it is not one place: a line of
    /// unknown cells across a corridor (a gap between scans) leaves free cells on both sides
    /// that the travel map cannot cross, and such a block would join them. It is dropped,
    /// with its links; what lies beyond is reached another way or, for the tour, by the exact
    /// map (explorer/touring.rs confirms on it that nothing is left before it says so).
    fn drop_split_blocks(&mut self, blocks: &Blocks) {
        let (b, s) = (self.block, self.width + 2);
        for by in blocks.y.clone() {
            for c in (by + 1) * s + 1 + blocks.x.start..(by + 1) * s + 1 + blocks.x.end {
                let mask = self.masks[c];
                if mask.count_ones() < 2 || connected_within(mask, b) {
                    continue;
                }
                self.factor[c] = f32::INFINITY;
                self.links[c] = 0;
                // Inside the padding ring, so c - 1 and c - s are blocks.
                self.links[c - 1] &= !EAST;
                self.links[c - s] &= !NORTH;
            }
        }
    }

    /// What a step from block `from` to its neighbour `to` costs: its length times the mean
    /// of their factors, the block left counting at most the tight factor (as the travel
    /// map counts a cell).
    #[inline]
    pub fn step_cost(&self, diagonal: bool, from: usize, to: usize) -> f32 {
        let half_length = if diagonal {
            self.half_diagonal_m
        } else {
            self.half_straight_m
        };
        let (a, b) = (self.factor[from], self.factor[to]);
        (half_length * (f64::from(a).min(self.tight_factor) + f64::from(b))) as f32
    }

    /// Dijkstra over the blocks from `seeds` (block, cost, owner) until every block
    /// reachable from them is settled; `cost_m` and (with it) `owner` come back per block,
    /// each block reached taking the owner of the block it was reached from. A bucket queue
    /// (`bucket_queue.rs`), falling back to a heap if it must refuse an entry.
    pub fn expand(
        &self,
        queue: &mut Queues,
        seeds: &[(usize, f32, u32)],
        cost_m: &mut Vec<f32>,
        mut owner: Option<&mut Vec<u32>>,
    ) {
        self.seed(seeds, cost_m, owner.as_deref_mut());
        let max_seed = seeds.iter().map(|s| f64::from(s.1)).fold(0.0, f64::max);
        let (least, most) = self.factor_range;
        let tight = self.tight_factor;
        let min_step = self.half_straight_m * (least.min(tight) + least);
        let max_step = self.half_diagonal_m * (most.max(tight) + most);
        let mut buckets = Buckets(&mut queue.buckets);
        if buckets.0.start_seeded(min_step, max_step, max_seed)
            && seeds
                .iter()
                .all(|&(b, _, _)| buckets.0.seed(cost_m[b], b as u32))
        {
            if self.relax_all(&mut buckets, cost_m, owner.as_deref_mut()) {
                return;
            }
            self.seed(seeds, cost_m, owner.as_deref_mut());
        }
        let mut heap = Heap(&mut queue.heap);
        heap.0.clear();
        for &(b, _, _) in seeds {
            heap.push(cost_m[b], b);
        }
        self.relax_all(&mut heap, cost_m, owner);
    }

    /// `cost_m` and `owner` as the seeds make them: unreached but for the seeds.
    fn seed(
        &self,
        seeds: &[(usize, f32, u32)],
        cost_m: &mut Vec<f32>,
        mut owner: Option<&mut Vec<u32>>,
    ) {
        cost_m.clear();
        cost_m.resize(self.factor.len(), f32::INFINITY);
        if let Some(owner) = owner.as_deref_mut() {
            owner.clear();
            owner.resize(self.factor.len(), NO_OWNER);
        }
        for &(b, cost, who) in seeds {
            if cost < cost_m[b] {
                cost_m[b] = cost;
                if let Some(owner) = owner.as_deref_mut() {
                    owner[b] = who;
                }
            }
        }
    }

    /// Dijkstra's loop over `queue`; false when it refused a push (the costs then half done).
    fn relax_all(
        &self,
        queue: &mut impl DijkstraQueue,
        cost_m: &mut [f32],
        mut owner: Option<&mut Vec<u32>>,
    ) -> bool {
        while let Some((cost, i)) = queue.pop() {
            if cost > cost_m[i] {
                continue;
            }
            for (j, diagonal) in self.neighbours(i) {
                let next = cost + self.step_cost(diagonal, i, j);
                if next < cost_m[j] {
                    cost_m[j] = next;
                    if let Some(owner) = owner.as_deref_mut() {
                        owner[j] = owner[i];
                    }
                    if !queue.push(next, j) {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// Number of blocks, padding included: the length of per-block arrays.
    pub fn len(&self) -> usize {
        self.factor.len()
    }

    pub fn is_empty(&self) -> bool {
        self.factor.is_empty()
    }

    /// Cheapest cost factor per block, padded (see [`CoarseGrid::index_of`]).
    pub fn factors(&self) -> &[f32] {
        &self.factor
    }

    /// Cells per block side.
    pub fn block_cells(&self) -> usize {
        self.block
    }

    /// The padded index of the first block of the fine grid's row `y`.
    pub fn block_row_start(&self, y: usize) -> usize {
        (y / self.block + 1) * (self.width + 2) + 1
    }

    /// The padded block index of the fine grid's dense index `fine`; `None` outside it.
    pub fn index_of(&self, fine: usize) -> Option<usize> {
        if fine >= self.fine_len {
            return None;
        }
        let (x, y) = (fine % self.fine_width, fine / self.fine_width);
        Some((y / self.block + 1) * (self.width + 2) + x / self.block + 1)
    }

    /// The blocks linked to block `i`, and whether the step is diagonal.
    #[inline]
    pub fn neighbours(&self, i: usize) -> impl Iterator<Item = (usize, bool)> + '_ {
        let s = self.width + 2;
        let mut moves = self.moves.get(i).copied().unwrap_or(0);
        std::iter::from_fn(move || {
            if moves == 0 {
                return None;
            }
            let k = moves.trailing_zeros() as usize;
            moves &= moves - 1;
            // A move is set only between blocks inside the padding ring.
            let j = match k {
                0 => i + 1,
                1 => i - 1,
                2 => i + s,
                3 => i - s,
                4 => i + s + 1,
                5 => i + s - 1,
                6 => i - s + 1,
                _ => i - s - 1,
            };
            Some((j, k >= 4))
        })
    }

    /// The moves out of block `i` as [`CoarseGrid::neighbours`] lists them (bit k: east,
    /// west, north, south, then north-east, north-west, south-east, south-west), from the
    /// links: a diagonal needs all four links around it.
    fn moves_from_links(&self, i: usize) -> u8 {
        let s = self.width + 2;
        let l = &self.links;
        // Only for blocks inside the padding ring: all eight neighbours are in the slice.
        let linked = |j: usize, bit: u8| l[j] & bit != 0;
        let (e, n) = (linked(i, EAST), linked(i, NORTH));
        let (w, so) = (linked(i - 1, EAST), linked(i - s, NORTH));
        let (east, west, north, south) = (i + 1, i - 1, i + s, i - s);
        let moves = [
            e,
            w,
            n,
            so,
            e && n && linked(east, NORTH) && linked(north, EAST),
            w && n && linked(west, NORTH) && linked(north - 1, EAST),
            e && so && linked(south, EAST) && linked(south + 1, NORTH),
            w && so && linked(south - 1, EAST) && linked(south - 1, NORTH),
        ];
        moves
            .iter()
            .enumerate()
            .fold(0, |m, (k, &ok)| m | (u8::from(ok) << k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_of_a_block_are_connected_only_through_its_own_cells() {
        // 3 x 3, bit row * 3 + column.
        let bits =
            |cells: &[(usize, usize)]| cells.iter().fold(0u64, |m, &(r, c)| m | 1 << (r * 3 + c));
        assert!(connected_within(bits(&[(0, 0), (0, 1), (1, 1), (2, 1)]), 3));
        assert!(connected_within(0b111_111_111, 3));
        // Split by a column of unknown cells.
        assert!(!connected_within(
            bits(&[(0, 0), (1, 0), (2, 0), (0, 2), (1, 2), (2, 2)]),
            3
        ));
        // Diagonal only: not a step the travel map takes.
        assert!(!connected_within(bits(&[(0, 0), (1, 1)]), 3));
        // The end of one row is not beside the start of the next.
        assert!(!connected_within(bits(&[(0, 2), (1, 0)]), 3));
        assert!(!connected_within(bits(&[(1, 0), (0, 2)]), 3));
    }
    use crate::planning::costmap::{padded_index, CostmapParams};
    use crate::testgrid::TestGrid;

    /// The blocks reached from `from` over the coarse copy's moves.
    fn flood(coarse: &CoarseGrid, from: usize) -> Vec<bool> {
        let mut seen = vec![false; coarse.len()];
        let mut stack = vec![from];
        seen[from] = true;
        while let Some(i) = stack.pop() {
            for (j, _) in coarse.neighbours(i) {
                if !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
        seen
    }

    fn costmap(rows: &[&str]) -> Costmap {
        let grid = TestGrid::from_ascii(0.05, rows).to_occupancy();
        Costmap::build(&grid, CostmapParams::for_robot(0.25))
    }

    #[test]
    fn a_block_is_narrower_than_what_a_wall_keeps_apart() {
        let cm = costmap(&["...", "...", "..."]);
        // Robot 0.25 m: passable cells keep 0.125 m from walls; two across a wall one cell
        // (0.05 m) thick are at least 0.2 m apart, and a 3-cell block's diagonal is 0.14 m.
        assert_eq!(block_cells(&cm), 3);
    }

    #[test]
    fn blocks_either_side_of_a_thin_wall_are_not_linked_even_where_the_robot_went_close() {
        // The wall at every offset against the blocks' borders.
        for shift in 0..MAX_BLOCK_CELLS {
            let (left_cells, right_cells) = (19 + shift, 19);
            let mut rows = vec!["#".repeat(left_cells + right_cells + 3)];
            for _ in 0..30 {
                rows.push(format!(
                    "#{}#{}#",
                    ".".repeat(left_cells),
                    ".".repeat(right_cells)
                ));
            }
            rows.push(rows[0].clone());
            let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
            let mut grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
            let o = grid.geometry().origin_m();
            let p = |x: f64, y: f64| nalgebra::Point2::new(o[0] + x, o[1] + y);
            // The wall's cells are centred at `wall` m; the robot went along it on both sides
            // 0.15 m off, so those cells are passable (trodden) and 0.3 m apart; its path
            // there joins the middle of each room.
            let wall = 0.05 * (left_cells as f64 + 1.5);
            for x in [wall - 0.25, wall - 0.15, wall + 0.15, wall + 0.25] {
                for k in 0..=20 {
                    grid.tread(p(x, 0.3 + 0.05 * f64::from(k)));
                }
            }
            let cm = Costmap::build(&grid, CostmapParams::for_robot(0.25));
            let g = *cm.geometry();
            let fine = |x: f64, y: f64| g.index(g.cell_of(p(x, y))).expect("inside");
            let passable = |i: usize| cm.padded_factors()[padded_index(i, g.width)].is_finite();
            assert!(passable(fine(wall - 0.15, 0.8)) && passable(fine(wall + 0.15, 0.8)));
            let mut coarse = CoarseGrid::default();
            coarse.rebuild(&cm);
            let at = |x: f64, y: f64| coarse.index_of(fine(x, y)).expect("inside");
            // Flood from the left room: all of it is reached, the right room never.
            let (left, right) = (at(0.5, 0.8), at(wall + 0.5, 0.8));
            assert!(coarse.factors()[left].is_finite() && coarse.factors()[right].is_finite());
            let seen = flood(&coarse, left);
            assert!(
                seen[at(wall - 0.15, 0.8)] && seen[at(0.5, 1.2)],
                "shift {shift}"
            );
            assert!(!seen[right] && !seen[at(wall + 0.15, 0.8)], "shift {shift}");
        }
    }

    /// Regression (willow.json, tour): a line of unknown cells across a hall (a gap between
    /// scans) left free cells on both sides in one block, the block joined them, and goals
    /// beyond had no exact path.
    #[test]
    fn a_line_of_unknown_cells_across_a_hall_is_not_crossed() {
        for shift in 0..MAX_BLOCK_CELLS {
            let seam = 30 + shift;
            let rows: Vec<String> = (0..40)
                .map(|y| {
                    (0..80)
                        .map(|x| match (x, y) {
                            (0 | 79, _) | (_, 0 | 39) => '#',
                            (x, _) if x == seam => '?',
                            _ => '.',
                        })
                        .collect()
                })
                .collect();
            let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
            let cm = costmap(&refs);
            let mut coarse = CoarseGrid::default();
            coarse.rebuild(&cm);
            let g = *cm.geometry();
            let at = |x: usize| coarse.index_of(20 * g.width + x).expect("inside");
            let (left, right) = (at(seam - 8), at(seam + 8));
            assert!(coarse.factors()[left].is_finite() && coarse.factors()[right].is_finite());
            let seen = flood(&coarse, left);
            assert!(!seen[right], "seam at column {seam}");
            assert!(
                seen[at(seam - 3)] || seen[at(seam - 4)],
                "seam at column {seam}"
            );
        }
    }

    #[test]
    fn an_update_gives_the_blocks_a_rebuild_gives_after_random_scans() {
        use crate::map::grid::{OccupancyGrid, OccupancyParams};
        use crate::map::random_scans::integrate_random_scans;
        use rand::Rng;
        let params = crate::planning::costmap::CostmapParams::for_robot(0.25);
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let mut costmap = Costmap::new(params);
        let mut coarse = CoarseGrid::default();
        // 400 batches: enough that a changed window starts on a block's first column, where
        // the block west of it must be recomputed too (a shorter run passed without it).
        let (mut partial, mut dropped) = (0, 0);
        let identical = |a: &CoarseGrid, b: &CoarseGrid, step: usize| {
            let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert!(bits(&a.factor) == bits(&b.factor), "step {step}");
            assert_eq!(a.links, b.links, "step {step}");
            assert_eq!(a.masks, b.masks, "step {step}");
            assert_eq!(a.moves, b.moves, "step {step}");
            assert_eq!(a.factor_range, b.factor_range, "step {step}");
        };
        integrate_random_scans(&mut grid, 7, 400, |grid, step, rng| {
            costmap.update(grid);
            // The decision opens an escape around the robot; the next update undoes it.
            if rng.random_bool(0.3) {
                let at =
                    nalgebra::Point2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
                costmap.open_escape(grid, at, 0.25, 0.6);
            }
            partial += usize::from(matches!(
                costmap.changed_since(&coarse.synced),
                Changed::Window(w) if w.cells() < costmap.geometry().len()
            ));
            coarse.update(&costmap);
            let mut fresh = CoarseGrid::default();
            fresh.rebuild(&costmap);
            identical(&coarse, &fresh, step);
            dropped += fresh
                .masks
                .iter()
                .filter(|&&m| m.count_ones() >= 2 && !connected_within(m, fresh.block))
                .count();
        });
        assert!(partial > 100, "only {partial} updates were partial");
        assert!(dropped > 0, "no split block was exercised");
    }
}
