//! Summed-area table of marked cells counted per 8 x 8 block: whether a box of cells may hold
//! a marked cell, in constant time. Lets a decision skip the ray casts of a candidate, or the
//! rest of a ray, that has nothing to gain. Counting blocks instead of cells makes the table 64
//! times smaller and its building a by-product of the pass that marks the cells; the answer is
//! then exact only to the block, which is all a skip needs: "maybe" just means casting.

use nalgebra::Point2;

use crate::map::geometry::GridGeometry;

/// Blocks are `1 << BLOCK_SHIFT` cells on a side.
const BLOCK_SHIFT: u32 = 3;

#[derive(Debug, Clone, Default)]
pub struct BlockSums {
    /// Grid size in cells.
    width: usize,
    height: usize,
    /// Grid size in blocks.
    blocks_x: usize,
    blocks_y: usize,
    /// Marked cells per block, row-major.
    counts: Vec<u32>,
    /// `(blocks_x + 1) x (blocks_y + 1)`; entry `(x, y)` counts blocks `[0, x) x [0, y)`.
    sums: Vec<u32>,
}

impl BlockSums {
    /// No marked cell, on a grid of `width x height` cells.
    pub fn reset(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.blocks_x = width.div_ceil(1 << BLOCK_SHIFT);
        self.blocks_y = height.div_ceil(1 << BLOCK_SHIFT);
        self.counts.clear();
        self.counts.resize(self.blocks_x * self.blocks_y, 0);
        self.sums.clear();
        self.sums
            .resize((self.blocks_x + 1) * (self.blocks_y + 1), 0);
    }

    /// Marks `n` more cells in the block of cell `(x, y)`.
    #[inline]
    pub fn add(&mut self, x: usize, y: usize, n: u32) {
        self.counts[(y >> BLOCK_SHIFT) * self.blocks_x + (x >> BLOCK_SHIFT)] += n;
    }

    /// Makes the marks so far visible to [`BlockSums::any_in`].
    pub fn finish(&mut self) {
        let stride = self.blocks_x + 1;
        for by in 0..self.blocks_y {
            let mut row = 0;
            for bx in 0..self.blocks_x {
                row += self.counts[by * self.blocks_x + bx];
                self.sums[(by + 1) * stride + bx + 1] = self.sums[by * stride + bx + 1] + row;
            }
        }
    }

    /// False only if no marked cell lies in the cells `[x0, x1] x [y0, y1]` (grid-local,
    /// inclusive; parts outside the grid hold none).
    #[inline]
    pub fn any_in(&self, x0: i64, y0: i64, x1: i64, y1: i64) -> bool {
        let x0 = x0.max(0);
        let y0 = y0.max(0);
        let x1 = x1.min(self.width as i64 - 1);
        let y1 = y1.min(self.height as i64 - 1);
        if x0 > x1 || y0 > y1 {
            return false;
        }
        let (bx0, by0) = ((x0 as usize) >> BLOCK_SHIFT, (y0 as usize) >> BLOCK_SHIFT);
        let (bx1, by1) = (
            (x1 as usize >> BLOCK_SHIFT) + 1,
            (y1 as usize >> BLOCK_SHIFT) + 1,
        );
        let stride = self.blocks_x + 1;
        let at = |x: usize, y: usize| self.sums[y * stride + x];
        at(bx1, by1) + at(bx0, by0) != at(bx0, by1) + at(bx1, by0)
    }

    /// [`BlockSums::any_in`] the square of half-side `half_m` around `center`.
    pub fn any_around(&self, geometry: &GridGeometry, center: Point2<f64>, half_m: f64) -> bool {
        let lo = geometry.cell_of(Point2::new(center.x - half_m, center.y - half_m));
        let hi = geometry.cell_of(Point2::new(center.x + half_m, center.y + half_m));
        let o = geometry.origin;
        self.any_in(lo[0] - o[0], lo[1] - o[1], hi[0] - o[0], hi[1] - o[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_may_hold_marks_exactly_when_a_block_it_touches_does() {
        let (w, h) = (37usize, 21usize);
        let marked = [(3usize, 4usize), (20, 20), (36, 0), (17, 9)];
        let mut sums = BlockSums::default();
        sums.reset(w, h);
        for &(x, y) in &marked {
            sums.add(x, y, 1);
        }
        sums.finish();
        let block = |v: i64| v.clamp(0, 1 << 20) >> BLOCK_SHIFT;
        for &(x0, y0, x1, y1) in &[
            (0i64, 0i64, 2i64, 2i64),
            (8, 0, 15, 7),
            (4, 4, 4, 4),
            (-5, -5, 100, 100),
            (16, 8, 23, 15),
            (24, 16, 31, 19),
            (33, 0, 40, 3),
            (40, 30, 50, 40),
            (10, 10, 5, 5),
        ] {
            let touched = x0 <= x1
                && y0 <= y1
                && marked.iter().any(|&(x, y)| {
                    let (bx, by) = (x as i64 >> BLOCK_SHIFT, y as i64 >> BLOCK_SHIFT);
                    let (cx1, cy1) = (x1.min(w as i64 - 1), y1.min(h as i64 - 1));
                    (block(x0)..=block(cx1)).contains(&bx) && (block(y0)..=block(cy1)).contains(&by)
                });
            assert_eq!(
                sums.any_in(x0, y0, x1, y1),
                touched,
                "box ({x0}, {y0})-({x1}, {y1})"
            );
        }
        sums.reset(w, h);
        sums.finish();
        assert!(!sums.any_in(0, 0, 100, 100), "reset clears");
    }

    #[test]
    fn any_around_looks_at_the_square_around_a_point() {
        let g = GridGeometry {
            resolution_m: 1.0,
            origin: [-16, -16],
            width: 32,
            height: 32,
        };
        let mut sums = BlockSums::default();
        sums.reset(32, 32);
        // World cell [10, 10], far from the other corner's block.
        sums.add(26, 26, 1);
        sums.finish();
        assert!(sums.any_around(&g, Point2::new(10.5, 10.5), 0.2));
        assert!(!sums.any_around(&g, Point2::new(-12.0, -12.0), 2.0));
        assert!(sums.any_around(&g, Point2::new(-12.0, -12.0), 30.0));
    }
}
