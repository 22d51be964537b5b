//! Where a layer changed, by tile, for the layers derived from it (costmap, cell flags) to
//! update only there instead of rebuilding the whole map each decision.
//!
//! Each tile keeps the tick of its last change rather than a dirty bit: a layer has several
//! consumers (and an engine is cloned for benchmarks and tools), so no one of them may clear
//! it. A consumer keeps the [`ChangeStamp`] it last synced at and asks what changed since;
//! synced is then simply taking a new stamp.

/// Tiles are `1 << TILE_SHIFT` cells on a side: small enough that a scan's changes stay a
/// small window, large enough that a whole-map scan of the tiles is a few thousand entries.
const TILE_SHIFT: u32 = 4;

/// A box of cells, grid-local and inclusive: `[x0, x1] x [y0, y1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellWindow {
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl CellWindow {
    /// The cells of `g` within the square of half-side `radius_m` about `center` (metres),
    /// clipped to the grid; `None` when the square lies off it (or the radius is not a
    /// finite, non-negative number).
    pub fn around(
        g: &crate::map::geometry::GridGeometry,
        center: nalgebra::Point2<f64>,
        radius_m: f64,
    ) -> Option<CellWindow> {
        if g.is_empty() || !(radius_m.is_finite() && radius_m >= 0.0) {
            return None;
        }
        let r = nalgebra::Vector2::new(radius_m, radius_m);
        let (lo, hi) = (g.cell_of(center - r), g.cell_of(center + r));
        let span = |axis: usize, size: usize| {
            let (a, b) = (lo[axis] - g.origin[axis], hi[axis] - g.origin[axis]);
            (b >= 0 && a < size as i64).then(|| (a.max(0) as usize, (b as usize).min(size - 1)))
        };
        let ((x0, x1), (y0, y1)) = (span(0, g.width)?, span(1, g.height)?);
        Some(CellWindow { x0, y0, x1, y1 })
    }

    /// The cells both hold; `None` when they do not overlap.
    pub fn intersection(self, other: CellWindow) -> Option<CellWindow> {
        let w = CellWindow {
            x0: self.x0.max(other.x0),
            y0: self.y0.max(other.y0),
            x1: self.x1.min(other.x1),
            y1: self.y1.min(other.y1),
        };
        (w.x0 <= w.x1 && w.y0 <= w.y1).then_some(w)
    }

    /// The smallest window holding both.
    pub fn union(self, other: CellWindow) -> CellWindow {
        CellWindow {
            x0: self.x0.min(other.x0),
            y0: self.y0.min(other.y0),
            x1: self.x1.max(other.x1),
            y1: self.y1.max(other.y1),
        }
    }

    /// Grown by `cells` on every side, clipped to a `width x height` grid (which must not be
    /// empty).
    pub fn grown(self, cells: usize, width: usize, height: usize) -> CellWindow {
        CellWindow {
            x0: self.x0.saturating_sub(cells),
            y0: self.y0.saturating_sub(cells),
            x1: self.x1.saturating_add(cells).min(width - 1),
            y1: self.y1.saturating_add(cells).min(height - 1),
        }
    }

    pub fn width(&self) -> usize {
        self.x1 - self.x0 + 1
    }

    pub fn height(&self) -> usize {
        self.y1 - self.y0 + 1
    }

    pub fn cells(&self) -> usize {
        self.width() * self.height()
    }
}

/// When a consumer last synced with a layer: the layer's geometry generation and its change
/// tick then.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ChangeStamp {
    pub generation: u64,
    pub tick: u64,
}

impl ChangeStamp {
    /// A stamp no layer ever matches: its first sync is a full rebuild.
    pub const NEVER: ChangeStamp = ChangeStamp {
        generation: u64::MAX,
        tick: 0,
    };
}

/// What changed since a [`ChangeStamp`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Changed {
    Nothing,
    /// Only cells inside this window.
    Window(CellWindow),
    /// The geometry (or the stamp is another layer's): rebuild everything.
    Everything,
}

/// Per tile, the tick of its latest change.
#[derive(Debug, Clone, Default)]
pub struct ChangeTiles {
    width: usize,
    height: usize,
    tiles_x: usize,
    tick: u64,
    stamps: Vec<u64>,
}

impl ChangeTiles {
    /// Forgets every change, for a grid of `width x height` cells (after a geometry change,
    /// which consumers see through the generation).
    pub fn reset(&mut self, width: usize, height: usize) {
        self.width = width;
        self.height = height;
        self.tiles_x = width.div_ceil(1 << TILE_SHIFT);
        let tiles_y = height.div_ceil(1 << TILE_SHIFT);
        self.stamps.clear();
        self.stamps.resize(self.tiles_x * tiles_y, 0);
    }

    /// Starts a new batch of changes (one scan, one footprint): the marks that follow are
    /// newer than any stamp taken before.
    pub fn begin(&mut self) {
        self.tick += 1;
    }

    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The cell at dense row-major `index` changed.
    #[inline]
    pub fn mark_index(&mut self, index: usize) {
        let (x, y) = (index % self.width, index / self.width);
        self.stamps[(y >> TILE_SHIFT) * self.tiles_x + (x >> TILE_SHIFT)] = self.tick;
    }

    /// Every cell of `window` changed.
    pub fn mark_window(&mut self, window: CellWindow) {
        for ty in window.y0 >> TILE_SHIFT..=window.y1 >> TILE_SHIFT {
            for tx in window.x0 >> TILE_SHIFT..=window.x1 >> TILE_SHIFT {
                self.stamps[ty * self.tiles_x + tx] = self.tick;
            }
        }
    }

    /// Where the layer stands now, in its `generation` (which a geometry change or rebuild
    /// advances).
    pub fn stamp(&self, generation: u64) -> ChangeStamp {
        ChangeStamp {
            generation,
            tick: self.tick,
        }
    }

    /// What changed since `stamp` in a layer now in `generation`: a window of whole tiles,
    /// or everything when the stamp is of another generation (or another layer's).
    pub fn changed_since(&self, generation: u64, stamp: &ChangeStamp) -> Changed {
        if stamp.generation != generation || stamp.tick > self.tick {
            return Changed::Everything;
        }
        match self.since(stamp.tick) {
            None => Changed::Nothing,
            Some(window) => Changed::Window(window),
        }
    }

    /// The cells of tiles changed after `tick`, as one window; `None` when none did.
    pub fn since(&self, tick: u64) -> Option<CellWindow> {
        let mut window: Option<CellWindow> = None;
        for (t, _) in self.stamps.iter().enumerate().filter(|(_, &s)| s > tick) {
            let (tx, ty) = (t % self.tiles_x, t / self.tiles_x);
            let tile = CellWindow {
                x0: tx << TILE_SHIFT,
                y0: ty << TILE_SHIFT,
                x1: (((tx + 1) << TILE_SHIFT) - 1).min(self.width - 1),
                y1: (((ty + 1) << TILE_SHIFT) - 1).min(self.height - 1),
            };
            window = Some(window.map_or(tile, |w| w.union(tile)));
        }
        window
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn changes_are_reported_by_tile_after_the_stamp_only() {
        let mut tiles = ChangeTiles::default();
        tiles.reset(40, 20);
        assert_eq!(tiles.since(0), None);
        tiles.begin();
        tiles.mark_index(5 * 40 + 3);
        let first = tiles.tick();
        assert_eq!(
            tiles.since(0),
            Some(CellWindow {
                x0: 0,
                y0: 0,
                x1: 15,
                y1: 15
            })
        );
        assert_eq!(tiles.since(first), None);
        tiles.begin();
        tiles.mark_index(19 * 40 + 39);
        assert_eq!(
            tiles.since(first),
            Some(CellWindow {
                x0: 32,
                y0: 16,
                x1: 39,
                y1: 19
            }),
            "the last tiles are clipped to the grid"
        );
        assert_eq!(tiles.since(0).map(|w| w.cells()), Some(40 * 20));
    }

    #[test]
    fn a_grown_window_stays_on_the_grid() {
        let w = CellWindow {
            x0: 2,
            y0: 5,
            x1: 7,
            y1: 8,
        };
        assert_eq!(
            w.grown(4, 10, 10),
            CellWindow {
                x0: 0,
                y0: 1,
                x1: 9,
                y1: 9
            }
        );
    }
}
