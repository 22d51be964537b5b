//! Clearance from obstacles and what it means for a circular robot: where it may stand, where it
//! may pass only carefully, and how much each cell costs to cross.

use crate::map::changes::{CellWindow, ChangeStamp, ChangeTiles, Changed};
use crate::map::distance::{DistanceTransform, BEYOND};
use crate::map::geometry::GridGeometry;
use crate::map::grid::{Occupancy, OccupancyGrid};
use crate::planning::keepout::{self, Keepout};

/// How the planner may use a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Traversal {
    /// Occupied, unknown, or so close to an obstacle that the footprint could touch it.
    Blocked,
    /// Closer than the lethal radius but still clear of obstacles: passable at a high cost, so
    /// that a gap the robot could squeeze through (or did) is never a wall to the planner.
    Squeeze,
    /// Passable, but closer to an obstacle than the inflation radius (narrow doors).
    Tight,
    /// Clear of obstacles by at least the inflation radius; goals must be here.
    Clear,
}

#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CostmapParams {
    /// Closer than this (cell centre to occupied cell centre) the footprint could touch the
    /// obstacle: a wall surface lies anywhere in its cell, up to half a cell diagonal away.
    pub squeeze_radius_m: f64,
    /// On a cell the robot's centre has crossed (trodden.rs), [`Traversal::Squeeze`] down to
    /// this clearance: the robot was there, so it fits even where the map has since drawn the
    /// occupied cells too close.
    pub trodden_radius_m: f64,
    /// Closer than this to an obstacle the planner avoids the cell unless it must.
    pub lethal_radius_m: f64,
    /// Cells farther than this from obstacles are [`Traversal::Clear`].
    pub inflation_radius_m: f64,
    /// Beyond the inflation radius, the cost falls from `1 + proximity_weight` to 1 over
    /// this distance, so paths keep to the middle of corridors.
    pub proximity_band_m: f64,
    pub proximity_weight: f64,
    /// Cost multiplier of [`Traversal::Tight`] cells.
    pub tight_factor: f64,
    /// Cost multiplier of [`Traversal::Squeeze`] cells.
    pub squeeze_factor: f64,
    /// On a trodden cell closer to an obstacle than the squeeze radius, the squeeze factor
    /// grows by this many times itself from the squeeze radius down to the trodden radius:
    /// a flat cost let the way back through a doorway the map had narrowed hug one jamb,
    /// where the laser stop held the robot (willow.json seed 2, shut in); graded, it keeps
    /// to the gap's middle.
    pub trodden_depth_weight: f64,
}

impl CostmapParams {
    /// The largest clearance any threshold looks at: farther from obstacles than this, every
    /// cell is [`Traversal::Clear`] with cost factor 1.
    pub fn max_clearance_m(&self) -> f64 {
        self.squeeze_radius_m
            .max(self.lethal_radius_m)
            .max(self.inflation_radius_m)
            .max(self.inflation_radius_m + self.proximity_band_m)
    }

    pub fn for_robot(radius_m: f64) -> Self {
        Self {
            // A wall seen by the laser lies anywhere in its cell: half a cell of margin for
            // that, plus a little for the follower's tracking error.
            squeeze_radius_m: radius_m + 0.036,
            // Where the robot has been, the map may be off by up to half its radius before
            // it shuts the robot out (a willow.json nook was drawn 0.2 m narrower than the
            // robot had found it, with 0.16 m of pose error); the laser stop guards the rest.
            trodden_radius_m: 0.5 * radius_m,
            lethal_radius_m: radius_m + 0.06,
            inflation_radius_m: radius_m + 0.17,
            proximity_band_m: 0.3,
            proximity_weight: 1.0,
            tight_factor: 8.0,
            squeeze_factor: 40.0,
            trodden_depth_weight: 4.0,
        }
    }
}

#[derive(Debug, Clone)]
pub struct Costmap {
    geometry: GridGeometry,
    params: CostmapParams,
    /// Distance from each cell centre to the nearest occupied cell centre, exact up to
    /// [`CostmapParams::max_clearance_m`] and infinite beyond (see [`Costmap::clearance_m`]).
    clearance_m: Vec<f32>,
    traversal: Vec<Traversal>,
    /// [`Costmap::cost_factor`] per cell, precomputed: the planner reads it 16 times per cell.
    /// Stored with a ring of blocked cells around the grid (see [`Costmap::padded_factors`]).
    factor: Vec<f32>,
    /// No cell has a finite factor outside these bounds.
    factor_range: (f32, f32),
    /// Working memory of the distance transform, kept for the next rebuild.
    transform: DistanceTransform,
    /// The grid as of the cells' last computation, for [`Costmap::update`].
    synced: ChangeStamp,
    /// Cells an update recomputes though the grid did not change there: those
    /// [`Costmap::open_escape`] opened, and those of keepouts set or lifted since.
    stale: Option<CellWindow>,
    /// Discs blocked whatever the map says (keepout.rs).
    keepouts: Vec<Keepout>,
    /// The operator's keep-out zones, rasterised grown by the footprint (map/zones.rs):
    /// blocked on trodden cells too, and never opened by [`Costmap::open_escape`].
    zone_cells: Vec<bool>,
    zone_geometry: GridGeometry,
    zone_version: u64,
    /// Where the factors changed, for the layers derived from them (the tour's coarse
    /// copy); the generation counts rebuilds.
    changes: ChangeTiles,
    generation: u64,
}

impl Costmap {
    pub fn build(grid: &OccupancyGrid, params: CostmapParams) -> Self {
        let mut costmap = Self::new(params);
        costmap.rebuild(grid);
        costmap
    }

    /// An empty costmap for [`Costmap::rebuild`] to fill. Its buffers are reused by every
    /// rebuild: on a large map a decision would otherwise allocate (and fault in) several
    /// grid-sized vectors.
    pub fn new(params: CostmapParams) -> Self {
        Self {
            geometry: GridGeometry::EMPTY,
            params,
            clearance_m: Vec::new(),
            traversal: Vec::new(),
            factor: Vec::new(),
            factor_range: (f32::INFINITY, f32::NEG_INFINITY),
            transform: DistanceTransform::default(),
            synced: ChangeStamp::NEVER,
            stale: None,
            keepouts: Vec::new(),
            zone_cells: Vec::new(),
            zone_geometry: GridGeometry::EMPTY,
            zone_version: 0,
            changes: ChangeTiles::default(),
            generation: 0,
        }
    }

    /// Where the factors stand now, for a derived layer to ask [`Costmap::changed_since`] at
    /// its next update.
    pub fn change_stamp(&self) -> ChangeStamp {
        self.changes.stamp(self.generation)
    }

    /// Which cells' factors may have changed since `stamp` was taken: a window of them
    /// (whole tiles), or everything after a rebuild.
    pub fn changed_since(&self, stamp: &ChangeStamp) -> Changed {
        self.changes.changed_since(self.generation, stamp)
    }

    /// Recomputes every cell from `grid` (whatever geometry it has now).
    pub fn rebuild(&mut self, grid: &OccupancyGrid) {
        let geometry = *grid.geometry();
        let n = geometry.len();
        self.geometry = geometry;
        self.synced = grid.change_stamp();
        self.stale = None;
        self.generation += 1;
        self.changes.reset(geometry.width, geometry.height);
        self.clearance_m.resize(n, 0.0);
        self.traversal.resize(n, Traversal::Blocked);
        let (w, h) = (geometry.width, geometry.height);
        let padded = if n == 0 { 0 } else { (w + 2) * (h + 2) };
        self.factor.resize(padded, f32::INFINITY);
        if n == 0 {
            return;
        }
        // The ring; the cells inside are all written below.
        let pw = w + 2;
        self.factor[..pw].fill(f32::INFINITY);
        self.factor[(h + 1) * pw..].fill(f32::INFINITY);
        for y in 1..=h {
            self.factor[y * pw] = f32::INFINITY;
            self.factor[y * pw + w + 1] = f32::INFINITY;
        }
        let all = CellWindow {
            x0: 0,
            y0: 0,
            x1: w - 1,
            y1: h - 1,
        };
        self.recompute(grid, all, all);
    }

    /// Brings the cells up to date with `grid`, the grid of the previous
    /// [`Costmap::rebuild`] or update, recomputing only near the cells whose state changed
    /// since (a distance transform within the largest clearance any threshold reads, around
    /// them) and undoing [`Costmap::open_escape`]; the same cells as a rebuild, bit for bit.
    /// Rebuilds when the grid's geometry changed.
    pub fn update(&mut self, grid: &OccupancyGrid) {
        let changed = if *grid.geometry() == self.geometry {
            grid.changed_since(&self.synced)
        } else {
            Changed::Everything
        };
        let g = self.geometry;
        let reach = self.cap_cells().min(g.width + g.height);
        let out = match changed {
            Changed::Everything => return self.rebuild(grid),
            Changed::Nothing => self.stale,
            Changed::Window(window) => {
                let near = window.grown(reach, g.width, g.height);
                Some(self.stale.map_or(near, |e| e.union(near)))
            }
        };
        self.synced = grid.change_stamp();
        self.stale = None;
        let Some(out) = out else { return };
        self.changes.begin();
        self.changes.mark_window(out);
        // Every obstacle within the cap of a cell written lies in the transform's window.
        let input = out.grown(reach, g.width, g.height);
        self.recompute(grid, input, out);
    }

    /// Blocks `keepouts` from the next [`Costmap::update`] on, in place of the ones set
    /// before (which that update lifts).
    pub fn set_keepouts(&mut self, keepouts: &[Keepout]) {
        if self.keepouts == keepouts {
            return;
        }
        let g = self.geometry;
        let old = std::mem::replace(&mut self.keepouts, keepouts.to_vec());
        for w in old.iter().chain(keepouts).filter_map(|k| k.window(&g)) {
            self.mark_stale(w);
        }
    }

    /// Blocks the keep-out cells of `zones` from the next [`Costmap::update`] on (every cell
    /// is recomputed when they changed: zones change at an operator's pace).
    pub fn set_zone_cells(&mut self, zones: &crate::map::zones::ZoneCells) {
        if self.zone_version == zones.version && self.zone_geometry == zones.geometry {
            return;
        }
        let had = self.zone_cells.iter().any(|&b| b);
        self.zone_version = zones.version;
        self.zone_geometry = zones.geometry;
        self.zone_cells.clone_from(&zones.keep_out);
        let g = self.geometry;
        if (had || zones.any_keep_out()) && !g.is_empty() {
            self.mark_stale(CellWindow {
                x0: 0,
                y0: 0,
                x1: g.width - 1,
                y1: g.height - 1,
            });
        }
    }

    /// Whether dense cell `index` lies in a keep-out zone (grown by the footprint).
    #[inline]
    pub fn in_zone(&self, index: usize) -> bool {
        self.zone_geometry == self.geometry && self.zone_cells.get(index).copied().unwrap_or(false)
    }

    /// Makes `cells` (dense indices) passable at the squeeze cost until the next update: the
    /// way out of a keep-out zone the robot finds itself in (explorer/zone_escape.rs).
    pub fn open_cells(&mut self, cells: &[usize]) {
        let g = self.geometry;
        for &i in cells {
            if i >= g.len() {
                continue;
            }
            let cell = g.cell_at(i);
            let window = CellWindow {
                x0: (cell[0] - g.origin[0]) as usize,
                y0: (cell[1] - g.origin[1]) as usize,
                x1: (cell[0] - g.origin[0]) as usize,
                y1: (cell[1] - g.origin[1]) as usize,
            };
            self.mark_stale(window);
            self.changes.begin();
            self.changes.mark_window(window);
            if self.traversal[i] == Traversal::Blocked {
                self.traversal[i] = Traversal::Squeeze;
                let value =
                    factor_of(Traversal::Squeeze, self.clearance_m[i] as f64, &self.params) as f32;
                self.factor[padded_index(i, g.width)] = value;
            }
        }
    }

    fn mark_stale(&mut self, window: CellWindow) {
        self.stale = Some(self.stale.map_or(window, |e| e.union(window)));
    }

    /// Distances exact up to one cell more than any threshold needs, so rounding can not
    /// carry a cell beyond the cap across a threshold (see `max_clearance_m`).
    fn cap_cells(&self) -> usize {
        let cap_cells = (self.params.max_clearance_m() / self.geometry.resolution_m).ceil();
        if cap_cells.is_finite() && cap_cells >= 0.0 {
            cap_cells as usize + 1
        } else {
            usize::MAX
        }
    }

    /// Recomputes the cells of `out` from the obstacles in `input`, which must hold every
    /// cell within the cap of `out` that lies on the grid.
    fn recompute(&mut self, grid: &OccupancyGrid, input: CellWindow, out: CellWindow) {
        let geometry = self.geometry;
        let w = geometry.width;
        let res = geometry.resolution_m;
        let params = self.params;
        let cap_cells = self.cap_cells();
        let log_odds = grid.log_odds();
        let trodden = grid.trodden();
        let free = FreeCells::new(&params, res, cap_cells);
        self.factor_range = free.factor_range;
        let (clearance, traversal, factor) =
            (&mut self.clearance_m, &mut self.traversal, &mut self.factor);
        let iw = input.width();
        let global = |i: usize| (input.y0 + i / iw) * w + input.x0 + i % iw;
        let (cols, from) = (out.x0..out.x1 + 1, out.x0 - input.x0);
        self.transform.run(
            iw,
            input.height(),
            cap_cells,
            |i| grid.classify(log_odds[global(i)]) == Occupancy::Occupied,
            |sy, squared| {
                let y = input.y0 + sy;
                if y < out.y0 || y > out.y1 {
                    return;
                }
                let row = y * w + cols.start..y * w + cols.end;
                let padded = padded_row(y, w);
                let cells = squared[from..from + cols.len()]
                    .iter()
                    .zip(log_odds[row.clone()].iter().zip(&trodden[row.clone()]))
                    .zip(&mut clearance[row.clone()])
                    .zip(
                        traversal[row]
                            .iter_mut()
                            .zip(&mut factor[padded.start + cols.start..padded.start + cols.end]),
                    );
                for (((&d2, (&lo, &trod)), c), (t, f)) in cells {
                    let cell = free.at(d2);
                    *c = cell.clearance_m;
                    (*t, *f) = if grid.classify(lo) != Occupancy::Free {
                        (Traversal::Blocked, f32::INFINITY)
                    } else if trod {
                        cell.trodden
                    } else {
                        (cell.traversal, cell.factor)
                    };
                }
            },
        );
        keepout::block(
            &self.keepouts,
            &geometry,
            out,
            trodden,
            &mut self.traversal,
            &mut self.factor,
        );
        if self.zone_geometry == geometry && self.zone_cells.len() == geometry.len() {
            for y in out.y0..=out.y1 {
                for x in out.x0..=out.x1 {
                    let i = y * w + x;
                    if self.zone_cells[i] {
                        self.traversal[i] = Traversal::Blocked;
                        self.factor[padded_index(i, w)] = f32::INFINITY;
                    }
                }
            }
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    pub fn params(&self) -> &CostmapParams {
        &self.params
    }

    #[inline]
    pub fn traversal(&self, index: usize) -> Traversal {
        self.traversal[index]
    }

    /// Distance to the nearest obstacle; infinite when farther than
    /// [`CostmapParams::max_clearance_m`] (plus a cell), where no threshold cares.
    #[inline]
    pub fn clearance_m(&self, index: usize) -> f64 {
        self.clearance_m[index] as f64
    }

    /// Lets the robot leave where it stands when it is closer to something than the planner
    /// allows (after being pushed, or when a wall appears beside it): within `escape_radius_m`
    /// of it, free cells at least as clear as the robot's own cell become passable, and so do
    /// the unknown cells under it. Only as clear, never less: the robot can get out, but can
    /// not creep through a gap narrower than the planner's by escaping step after step.
    pub fn open_escape(
        &mut self,
        grid: &OccupancyGrid,
        center: nalgebra::Point2<f64>,
        robot_radius_m: f64,
        escape_radius_m: f64,
    ) {
        let g = self.geometry;
        let Some(here) = g.index(g.cell_of(center)) else {
            return;
        };
        let own_clearance = (self.clearance_m[here] as f64).min(self.params.squeeze_radius_m);
        let r = escape_radius_m.max(robot_radius_m);
        let lo = g.cell_of(center - nalgebra::Vector2::new(r, r));
        let hi = g.cell_of(center + nalgebra::Vector2::new(r, r));
        // What an update must put back: the box, clipped to the grid (it holds `here`, so
        // there is one unless the radius is not a number).
        let Some(boxed) = CellWindow::around(&g, center, r) else {
            return;
        };
        self.mark_stale(boxed);
        self.changes.begin();
        self.changes.mark_window(boxed);
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                let Some(i) = g.index([cx, cy]) else { continue };
                let d = (g.center_of([cx, cy]) - center).norm();
                let as_clear = self.clearance_m[i] as f64 >= own_clearance - 1e-6;
                let state = grid.state_at_index(i);
                let usable = (state == Occupancy::Free && as_clear && d <= r)
                    || (state == Occupancy::Unknown && d <= robot_radius_m);
                if usable && self.traversal[i] == Traversal::Blocked && !self.in_zone(i) {
                    self.traversal[i] = Traversal::Squeeze;
                    let value =
                        factor_of(Traversal::Squeeze, self.clearance_m[i] as f64, &self.params)
                            as f32;
                    self.factor[padded_index(i, g.width)] = value;
                }
            }
        }
    }

    /// Cost of crossing a cell, as a multiple of its length; infinite when blocked.
    #[inline]
    pub fn cost_factor(&self, index: usize) -> f64 {
        self.factor[padded_index(index, self.geometry.width)] as f64
    }

    /// Bounds on the finite cost factors of the cells (all lie within), so on what a step
    /// costs, for the planner's queue.
    pub fn factor_range(&self) -> (f64, f64) {
        (
            f64::from(self.factor_range.0),
            f64::from(self.factor_range.1),
        )
    }

    /// All cost factors, row-major, on the grid with a ring of blocked (infinite) cells added
    /// around it: `width + 2` per row, grid cell `(x, y)` at `(y + 1) * (width + 2) + x + 1`.
    /// Every grid cell has its 8 neighbours there, so the planner needs no bounds checks.
    /// Empty for an empty grid.
    #[inline]
    pub fn padded_factors(&self) -> &[f32] {
        &self.factor
    }
}

/// Index in the padded layout of [`Costmap::padded_factors`] of dense index `index`.
#[inline]
pub fn padded_index(index: usize, width: usize) -> usize {
    (index / width + 1) * (width + 2) + index % width + 1
}

/// The grid cells of row `y` in the padded layout.
fn padded_row(y: usize, width: usize) -> std::ops::Range<usize> {
    let start = (y + 1) * (width + 2) + 1;
    start..start + width
}

/// A free cell's clearance, class and cost factor, which depend only on its squared distance
/// to the nearest obstacle.
#[derive(Debug, Clone, Copy)]
struct FreeCell {
    clearance_m: f32,
    traversal: Traversal,
    factor: f32,
    /// Class and factor of the cell when the robot has crossed it.
    trodden: (Traversal, f32),
}

impl FreeCell {
    fn new(squared_cells: u32, res: f64, params: &CostmapParams) -> Self {
        let clearance_m = if squared_cells == BEYOND {
            f32::INFINITY
        } else {
            (f64::from(squared_cells).sqrt() * res) as f32
        };
        let traversal = classify(clearance_m as f64, params);
        let factor = factor_of(traversal, clearance_m as f64, params) as f32;
        let trodden = match traversal {
            Traversal::Blocked if clearance_m as f64 >= params.trodden_radius_m => (
                Traversal::Squeeze,
                trodden_squeeze_factor(clearance_m as f64, params) as f32,
            ),
            other => (other, factor),
        };
        Self {
            clearance_m,
            traversal,
            factor,
            trodden,
        }
    }
}

/// [`FreeCell`]s by squared distance. Below the transform's cap only a few hundred squared
/// distances occur, so a rebuild works each out once instead of once per cell.
struct FreeCells {
    res: f64,
    params: CostmapParams,
    table: Vec<FreeCell>,
    beyond: FreeCell,
    /// Bounds on the finite factors of the cells in the table and beyond.
    factor_range: (f32, f32),
}

/// Squared distances tabulated at most; a larger cap (odd parameters) computes the rest.
const TABULATED: usize = 1 << 14;

impl FreeCells {
    fn new(params: &CostmapParams, res: f64, cap_cells: usize) -> Self {
        let all = cap_cells
            .checked_mul(cap_cells)
            .and_then(|sq| sq.checked_add(1));
        let entries = all.map_or(TABULATED, |n| n.min(TABULATED));
        let table: Vec<FreeCell> = (0..entries as u32)
            .map(|d2| FreeCell::new(d2, res, params))
            .collect();
        let beyond = FreeCell::new(BEYOND, res, params);
        let mut factor_range = (f32::INFINITY, f32::NEG_INFINITY);
        // Squeeze: what `Costmap::open_escape` may add.
        for f in table
            .iter()
            .chain([&beyond])
            .flat_map(|c| [c.factor, c.trodden.1])
            .chain([params.squeeze_factor as f32])
        {
            if f.is_finite() {
                factor_range = (factor_range.0.min(f), factor_range.1.max(f));
            }
        }
        // Past the table (odd parameters only) factors are computed as they come, unbounded.
        if all != Some(entries) {
            factor_range = (0.0, f32::INFINITY);
        }
        Self {
            res,
            params: *params,
            table,
            beyond,
            factor_range,
        }
    }

    #[inline]
    fn at(&self, squared_cells: u32) -> FreeCell {
        match self.table.get(squared_cells as usize) {
            Some(c) => *c,
            None if squared_cells == BEYOND => self.beyond,
            None => FreeCell::new(squared_cells, self.res, &self.params),
        }
    }
}

fn factor_of(traversal: Traversal, clearance_m: f64, p: &CostmapParams) -> f64 {
    match traversal {
        Traversal::Blocked => f64::INFINITY,
        Traversal::Tight => p.tight_factor,
        Traversal::Squeeze => p.squeeze_factor,
        Traversal::Clear => {
            let beyond = clearance_m - p.inflation_radius_m;
            if beyond >= p.proximity_band_m {
                1.0
            } else {
                1.0 + p.proximity_weight * (1.0 - beyond / p.proximity_band_m)
            }
        }
    }
}

/// A trodden cell's factor where the untrodden map would block it: the squeeze factor at the
/// squeeze radius, `1 + trodden_depth_weight` times it at the trodden radius.
fn trodden_squeeze_factor(clearance_m: f64, p: &CostmapParams) -> f64 {
    let band_m = p.squeeze_radius_m - p.trodden_radius_m;
    let depth = if band_m > 0.0 {
        ((p.squeeze_radius_m - clearance_m) / band_m).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.squeeze_factor * (1.0 + p.trodden_depth_weight * depth)
}

fn classify(clearance_m: f64, p: &CostmapParams) -> Traversal {
    if clearance_m < p.squeeze_radius_m {
        Traversal::Blocked
    } else if clearance_m < p.lethal_radius_m {
        Traversal::Squeeze
    } else if clearance_m < p.inflation_radius_m {
        Traversal::Tight
    } else {
        Traversal::Clear
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    #[test]
    fn cells_near_walls_are_blocked_then_tight_then_clear() {
        let mut rows = vec!["#".repeat(30)];
        for _ in 0..40 {
            rows.push(format!("#{}", ".".repeat(29)));
        }
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let g = *cm.geometry();
        let at = |x_cells: i64| g.index([x_cells, 20]).expect("inside");
        assert_eq!(cm.traversal(at(0)), Traversal::Blocked);
        assert_eq!(
            cm.traversal(at(5)),
            Traversal::Blocked,
            "0.25 m < squeeze 0.286 m"
        );
        assert_eq!(
            cm.traversal(at(6)),
            Traversal::Squeeze,
            "0.30 m < lethal 0.31 m"
        );
        assert_eq!(cm.traversal(at(7)), Traversal::Tight, "0.35 m");
        assert_eq!(cm.traversal(at(9)), Traversal::Clear, "0.45 m");
        assert!(cm.cost_factor(at(9)) > cm.cost_factor(at(20)));
        assert_eq!(cm.cost_factor(at(20)), 1.0);
        assert!(cm.cost_factor(at(0)).is_infinite());
    }

    #[test]
    fn padded_factors_ring_the_grid_with_blocked_cells() {
        let grid = TestGrid::from_ascii(1.0, &["...", "..."]).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.0));
        let padded = cm.padded_factors();
        assert_eq!(padded.len(), 5 * 4);
        for (p, f) in padded.iter().enumerate() {
            let (x, y) = (p % 5, p / 5);
            let ring = x == 0 || y == 0 || x == 4 || y == 3;
            assert_eq!(f.is_infinite(), ring, "at ({x}, {y})");
        }
        for i in 0..6 {
            assert_eq!(padded[padded_index(i, 3)] as f64, cm.cost_factor(i));
        }
    }

    #[test]
    fn escape_opens_only_cells_at_least_as_clear_as_the_robot() {
        let mut rows = vec!["#".repeat(30)];
        for _ in 0..40 {
            rows.push(format!("#{}", ".".repeat(29)));
        }
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let mut cm = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let g = *cm.geometry();
        let at = |x_cells: i64| g.index([x_cells, 20]).expect("inside");
        // Robot pushed to 0.20 m from the left wall (cell 4): it may go right, not left.
        let robot = g.center_of([4, 20]);
        cm.open_escape(&grid, robot, 0.25, 0.6);
        assert_eq!(cm.traversal(at(4)), Traversal::Squeeze);
        assert_eq!(cm.traversal(at(5)), Traversal::Squeeze);
        assert_eq!(cm.traversal(at(3)), Traversal::Blocked);
    }

    /// Every cell of `a` and `b`, bit for bit.
    fn assert_identical(a: &Costmap, b: &Costmap, step: usize) {
        assert_eq!(a.geometry, b.geometry, "step {step}");
        assert_eq!(a.traversal, b.traversal, "step {step}");
        let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert!(bits(&a.clearance_m) == bits(&b.clearance_m), "step {step}");
        assert!(bits(&a.factor) == bits(&b.factor), "step {step}");
        assert_eq!(a.factor_range, b.factor_range, "step {step}");
    }

    #[test]
    fn incremental_update_matches_a_full_rebuild_after_random_scans() {
        use crate::map::grid::{OccupancyGrid, OccupancyParams};
        use crate::map::random_scans::integrate_random_scans;
        use rand::Rng;
        let params = CostmapParams::for_robot(0.2);
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let mut incremental = Costmap::new(params);
        let (mut windows, mut escapes) = (0, 0);
        integrate_random_scans(&mut grid, 18, 200, |grid, step, rng| {
            let small = matches!(
                grid.changed_since(&incremental.synced),
                Changed::Window(w) if w.cells() < grid.geometry().len()
            );
            windows += usize::from(small);
            incremental.update(grid);
            let mut full = Costmap::build(grid, params);
            assert_identical(&incremental, &full, step);
            // The decision opens an escape around the robot; the next update undoes it.
            if rng.random_bool(0.3) {
                escapes += 1;
                let at =
                    nalgebra::Point2::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
                incremental.open_escape(grid, at, 0.2, 0.6);
                full.open_escape(grid, at, 0.2, 0.6);
                assert_identical(&incremental, &full, step);
            }
        });
        assert!(windows > 100, "only {windows} updates were windowed");
        assert!(escapes > 20);
    }

    /// A wall across a 21-row room with a doorway of `gap_cells` open cells in its middle
    /// row (10 wall cells on each side).
    fn doorway(gap_cells: usize) -> OccupancyGrid {
        let width = 20 + gap_cells;
        let wall = format!(
            "{}{}{}",
            "#".repeat(10),
            ".".repeat(gap_cells),
            "#".repeat(10)
        );
        let mut rows = vec![".".repeat(width); 10];
        rows.push(wall);
        rows.extend(vec![".".repeat(width); 10]);
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        TestGrid::from_ascii(0.05, &refs).to_occupancy()
    }

    /// A doorway 11 cells between jamb centres: its middle cells are 5 cells (0.25 m) from each
    /// jamb's centre, under the squeeze radius of a 0.23 m robot (0.266 m); the cells beside
    /// them are 0.2 m from a jamb.
    fn narrow_doorway() -> OccupancyGrid {
        doorway(10)
    }

    /// Whether the travel map from the bottom row at `x_cells` reaches the top row there.
    fn through(cm: &Costmap, x_cells: i64) -> bool {
        let g = *cm.geometry();
        let t = crate::planning::travel::TravelMap::compute(cm, g.center_of([x_cells, 2]));
        t.cost_at(g.index([x_cells, 19]).expect("inside"))
            .is_finite()
    }

    #[test]
    fn a_doorway_drawn_narrower_than_the_robot_after_it_passed_stays_open_to_it() {
        let params = CostmapParams::for_robot(0.23);
        let mut grid = narrow_doorway();
        let mut cm = Costmap::build(&grid, params);
        let g = *cm.geometry();
        let door = g.index([14, 10]).expect("inside");
        assert_eq!(cm.traversal(door), Traversal::Blocked);
        assert!(
            !through(&cm, 14),
            "the planner keeps the footprint off the jambs"
        );
        // The robot drove through (it fits in the true doorway).
        grid.tread(nalgebra::Point2::new(0.725, 0.025));
        grid.tread(nalgebra::Point2::new(0.725, 1.025));
        cm.update(&grid);
        assert_eq!(cm.traversal(door), Traversal::Squeeze);
        assert!(through(&cm, 14));
        let beside = g.index([11, 10]).expect("inside");
        assert_eq!(
            cm.traversal(beside),
            Traversal::Blocked,
            "off the trodden strip the doorway is as narrow as drawn"
        );
        assert_identical(&cm, &Costmap::build(&grid, params), 0);
    }

    /// A doorway 13 cells between jamb centres: its middle cell is 0.3 m from each, passable
    /// for a 0.23 m robot (squeeze radius 0.266 m).
    fn open_doorway() -> OccupancyGrid {
        doorway(12)
    }

    #[test]
    fn a_keepout_closes_a_gap_until_lifted_and_updates_match_a_rebuild() {
        let params = CostmapParams::for_robot(0.23);
        let mut grid = open_doorway();
        let mut cm = Costmap::build(&grid, params);
        let g = *cm.geometry();
        assert!(through(&cm, 15), "the doorway is open to start with");
        let gap = Keepout {
            center_in_map: g.center_of([15, 10]),
            radius_m: 0.23,
        };
        cm.set_keepouts(&[gap]);
        cm.update(&grid);
        assert!(!through(&cm, 15), "the keepout closes the doorway");
        let mut built = Costmap::new(params);
        built.set_keepouts(&[gap]);
        built.rebuild(&grid);
        assert_identical(&cm, &built, 0);
        // A scan elsewhere: the incremental update keeps the keepout.
        grid.tread(nalgebra::Point2::new(0.1, 0.1));
        cm.update(&grid);
        built.rebuild(&grid);
        assert_identical(&cm, &built, 1);
        cm.set_keepouts(&[]);
        cm.update(&grid);
        assert!(through(&cm, 15), "lifted");
        assert_identical(&cm, &Costmap::build(&grid, params), 2);
    }

    #[test]
    fn a_keepout_leaves_the_cells_the_robot_crossed_open() {
        let params = CostmapParams::for_robot(0.23);
        let mut grid = open_doorway();
        grid.tread(nalgebra::Point2::new(0.775, 0.025));
        grid.tread(nalgebra::Point2::new(0.775, 1.025));
        let mut cm = Costmap::new(params);
        let g = *grid.geometry();
        cm.set_keepouts(&[Keepout {
            center_in_map: g.center_of([15, 10]),
            radius_m: 0.23,
        }]);
        cm.rebuild(&grid);
        let trodden = g.index(g.cell_of(nalgebra::Point2::new(0.775, 0.525)));
        let beside = g.index([12, 10]).expect("inside");
        assert_ne!(cm.traversal(trodden.expect("inside")), Traversal::Blocked);
        assert_eq!(cm.traversal(beside), Traversal::Blocked);
    }

    /// Regression (willow.json seed 2, `exhausted` at 1,572 s): the way back through a doorway
    /// the map had narrowed below the robot's width (trodden, so passable) went past a cell
    /// 0.21 m from a jamb where cells 0.25 m from it were as short a way: with one flat cost for
    /// the whole trodden squeeze, the laser stop held the robot there until it forgot the
    /// doorway's marks and was shut in.
    #[test]
    fn a_path_back_through_a_narrowed_trodden_doorway_keeps_the_most_clearance_it_can() {
        // A doorway of 12 cells with a speck of wall two rows beyond it, left of its middle;
        // the robot has crossed the whole doorway.
        let mut rows: Vec<Vec<u8>> = vec![vec![b'.'; 32]; 21];
        for (x, c) in rows[10].iter_mut().enumerate() {
            if !(10..22).contains(&x) {
                *c = b'#';
            }
        }
        rows[12][14] = b'#';
        let rows: Vec<String> = rows
            .into_iter()
            .map(|r| String::from_utf8(r).expect("ascii"))
            .collect();
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let mut grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        for x_m in [0.575, 0.675, 0.775, 0.875, 0.975] {
            grid.tread(nalgebra::Point2::new(x_m, 0.025));
            grid.tread(nalgebra::Point2::new(x_m, 1.025));
        }
        let least_clearance_m = |depth_weight: f64| {
            let params = CostmapParams {
                trodden_depth_weight: depth_weight,
                ..CostmapParams::for_robot(0.23)
            };
            let cm = Costmap::build(&grid, params);
            let g = *cm.geometry();
            let travel = crate::planning::travel::TravelMap::compute(&cm, g.center_of([15, 0]));
            let path = travel
                .path_to(g.center_of([15, 20]))
                .expect("a way through");
            path.iter()
                .map(|&c| cm.clearance_m(g.index(c).expect("inside")))
                .fold(f64::INFINITY, f64::min)
        };
        let flat = least_clearance_m(0.0);
        assert!(flat < 0.17, "a flat cost passes the speck at {flat} m");
        let graded = least_clearance_m(CostmapParams::for_robot(0.23).trodden_depth_weight);
        assert!(
            graded > 0.199,
            "graded, the path keeps 0.2 m from every obstacle: {graded} m"
        );
    }

    #[test]
    fn a_trodden_cell_closer_to_an_obstacle_than_half_the_robot_radius_stays_blocked() {
        let params = CostmapParams::for_robot(0.6);
        let mut grid = narrow_doorway();
        grid.tread(nalgebra::Point2::new(0.725, 0.025));
        grid.tread(nalgebra::Point2::new(0.725, 1.025));
        let cm = Costmap::build(&grid, params);
        let door = cm.geometry().index([14, 10]).expect("inside");
        assert_eq!(cm.traversal(door), Traversal::Blocked);
    }

    #[test]
    fn unknown_cells_are_blocked() {
        let grid = TestGrid::from_ascii(0.05, &["????", "...."]).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.0));
        let top = cm.geometry().index([1, 1]).expect("inside");
        let bottom = cm.geometry().index([1, 0]).expect("inside");
        assert_eq!(cm.traversal(top), Traversal::Blocked);
        assert_eq!(cm.traversal(bottom), Traversal::Clear);
    }
}

#[cfg(test)]
mod zone_tests {
    use super::*;
    use crate::map::zones::{Zone, ZoneCells, ZoneKind};
    use crate::planning::travel::TravelMap;
    use crate::testgrid::TestGrid;

    /// A 4 x 4 m walled room with a keep-out square in the middle: lethal on trodden cells
    /// too, never opened by the escape, lifted when the zones are; a path around it exists.
    #[test]
    fn a_keep_out_is_lethal_unopenable_and_lifted_with_its_zones() {
        let mut grid = TestGrid::walled_square(0.05, 80).to_occupancy();
        let g = *grid.geometry();
        let zone = Zone {
            id: 1,
            kind: ZoneKind::KeepOut,
            vertices_in_map: vec![[1.5, 1.5], [2.5, 1.5], [2.5, 2.5], [1.5, 2.5]],
        };
        let centre = nalgebra::Point2::new(2.0, 2.0);
        grid.tread(centre);
        let mut cm = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let here = g.index(g.cell_of(centre)).expect("inside");
        assert_ne!(cm.traversal(here), Traversal::Blocked);
        cm.set_zone_cells(&ZoneCells::build(std::slice::from_ref(&zone), &g, 0.35, 1));
        cm.update(&grid);
        assert_eq!(cm.traversal(here), Traversal::Blocked);
        assert!(cm.in_zone(here));
        // Within the margin of the edge, blocked; beyond it, not.
        let near = g
            .index(g.cell_of(nalgebra::Point2::new(2.8, 2.0)))
            .expect("inside");
        let far = g
            .index(g.cell_of(nalgebra::Point2::new(3.3, 2.0)))
            .expect("inside");
        assert_eq!(cm.traversal(near), Traversal::Blocked);
        assert_ne!(cm.traversal(far), Traversal::Blocked);
        cm.open_escape(&grid, centre, 0.25, 0.6);
        assert_eq!(
            cm.traversal(here),
            Traversal::Blocked,
            "the escape opened a keep-out"
        );
        // Around it: a path from one side to the other that keeps out of the zone.
        let mut travel = TravelMap::new();
        travel.recompute(&cm, nalgebra::Point2::new(0.6, 2.0));
        let path = travel
            .path_to(nalgebra::Point2::new(3.4, 2.0))
            .expect("a way round");
        assert!(path
            .iter()
            .all(|&c| !zone.contains_grown(g.center_of(c), 0.3)));
        cm.set_zone_cells(&ZoneCells::build(&[], &g, 0.35, 2));
        cm.update(&grid);
        assert_ne!(cm.traversal(here), Traversal::Blocked);
    }
}
