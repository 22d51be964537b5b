//! A room's shape as a whole: its extents along its principal axes. A corridor is narrow
//! between its walls, but so is the floor of an office around its table; what the office is
//! not is long, and what an L, a U or a ring of corridor around a block is not is full.

/// Second moments of a room's cell centres, gathered cell by cell.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Moments {
    n: f64,
    sum: [f64; 2],
    /// Σx², Σy², Σxy.
    sum_sq: [f64; 3],
}

impl Moments {
    pub(super) fn add(&mut self, [x, y]: [f64; 2]) {
        self.n += 1.0;
        self.sum[0] += x;
        self.sum[1] += y;
        self.sum_sq[0] += x * x;
        self.sum_sq[1] += y * y;
        self.sum_sq[2] += x * y;
    }

    /// The unit direction of the principal (widest-spread) axis; `[1, 0]` for a room with
    /// no spread.
    pub(super) fn major_axis(&self) -> [f64; 2] {
        if self.n < 1.0 {
            return [1.0, 0.0];
        }
        let (mx, my) = (self.sum[0] / self.n, self.sum[1] / self.n);
        let sxx = self.sum_sq[0] / self.n - mx * mx;
        let syy = self.sum_sq[1] / self.n - my * my;
        let sxy = self.sum_sq[2] / self.n - mx * my;
        let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        [angle.cos(), angle.sin()]
    }
}

/// The extents of a room's cells along its major axis and across it, gathered cell by cell
/// once the axis is known.
#[derive(Debug, Clone, Copy)]
pub(super) struct Extents {
    axis: [f64; 2],
    /// (min, max) of the projections on the axis, then on its normal.
    along: [f64; 2],
    across: [f64; 2],
}

impl Extents {
    pub(super) fn new(axis: [f64; 2]) -> Self {
        Self {
            axis,
            along: [f64::INFINITY, f64::NEG_INFINITY],
            across: [f64::INFINITY, f64::NEG_INFINITY],
        }
    }

    pub(super) fn add(&mut self, [x, y]: [f64; 2]) {
        let a = x * self.axis[0] + y * self.axis[1];
        let b = -x * self.axis[1] + y * self.axis[0];
        self.along = [self.along[0].min(a), self.along[1].max(a)];
        self.across = [self.across[0].min(b), self.across[1].max(b)];
    }

    /// Length along the major axis and across it, each a cell wider than the span of the
    /// cell centres.
    pub(super) fn lengths_m(&self, cell_m: f64) -> (f64, f64) {
        let span = |[lo, hi]: [f64; 2]| if hi >= lo { hi - lo + cell_m } else { 0.0 };
        (span(self.along), span(self.across))
    }

    /// Whether the room is long (`min_elongation` times as long as it is wide) or fills at
    /// most `max_fill` of its rectangle along those axes (the room's `area_m2`).
    pub(super) fn is_long_or_sparse(
        &self,
        area_m2: f64,
        cell_m: f64,
        min_elongation: f64,
        max_fill: f64,
    ) -> bool {
        let (along, across) = self.lengths_m(cell_m);
        if across <= 0.0 {
            return false;
        }
        along.max(across) >= min_elongation * along.min(across)
            || area_m2 <= max_fill * along * across
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cell centres of the free cells of `rows` (`#` free here), 0.1 m cells.
    fn cells(rows: &[&str]) -> Vec<[f64; 2]> {
        rows.iter()
            .enumerate()
            .flat_map(|(r, row)| {
                row.chars()
                    .enumerate()
                    .filter(|(_, c)| *c == '#')
                    .map(move |(c, _)| [c as f64 * 0.1 + 0.05, -(r as f64) * 0.1 - 0.05])
            })
            .collect()
    }

    fn long_or_sparse(rows: &[&str]) -> bool {
        let cells = cells(rows);
        let mut moments = Moments::default();
        cells.iter().for_each(|&c| moments.add(c));
        let mut extents = Extents::new(moments.major_axis());
        cells.iter().for_each(|&c| extents.add(c));
        let area_m2 = cells.len() as f64 * 0.01;
        extents.is_long_or_sparse(area_m2, 0.1, 3.0, 0.5)
    }

    #[test]
    fn a_straight_strip_is_long() {
        assert!(long_or_sparse(&["##########"; 3]));
        // Diagonal: long along its own axis, though its bounding box is square.
        let diagonal: Vec<String> = (0..12)
            .map(|r| format!("{}###{}", ".".repeat(r), ".".repeat(12 - r)))
            .collect();
        let refs: Vec<&str> = diagonal.iter().map(String::as_str).collect();
        assert!(long_or_sparse(&refs));
    }

    #[test]
    fn an_l_is_sparse_and_a_ring_around_a_table_is_neither() {
        let mut l = vec!["##........"; 8];
        l.extend(["##########"; 2]);
        assert!(long_or_sparse(&l));
        let mut ring = vec!["##########"; 2];
        ring.extend(["##......##"; 4]);
        ring.extend(["##########"; 2]);
        assert!(!long_or_sparse(&ring));
        assert!(!long_or_sparse(&["######"; 5]));
    }
}
