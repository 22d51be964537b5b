//! Log-odds occupancy grid that grows as the robot discovers space.

use drivers::{LaserScan, Pose2};
use nalgebra::Point2;

use crate::map::changes::{ChangeStamp, ChangeTiles, Changed};
use crate::map::geometry::{Cell, GridGeometry, GrowthRefused, Layer};
use crate::map::graze::only_grazes;
use crate::map::raycast::walk;
use crate::map::trodden::TroddenCells;

/// What the map believes about a cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Occupancy {
    Unknown,
    Free,
    Occupied,
}

/// Log-odds increments and thresholds.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OccupancyParams {
    pub resolution_m: f64,
    /// Added to a cell where a beam ended (a hit).
    pub log_odds_hit: f32,
    /// Added to each cell a beam passed through.
    pub log_odds_miss: f32,
    pub log_odds_min: f32,
    pub log_odds_max: f32,
    /// Above: occupied.
    pub occupied_threshold: f32,
    /// Below: free.
    pub free_threshold: f32,
    /// Growth happens in blocks of this many cells, so that a moving robot does not
    /// reallocate the grid at every scan.
    pub chunk_cells: i64,
    /// A beam clears free space at most this far, and a hit beyond it is not marked (as
    /// gmapping's `maxUrange`): a long-range scanner's far readings and no-returns (an 80 m
    /// scanner looking down a corridor or out of a window) are too sparse and too sensitive
    /// to a heading error to map with. Default 12 m (the built-in robot's laser reaches 8 m).
    pub max_mapping_range_m: f64,
}

impl Default for OccupancyParams {
    fn default() -> Self {
        Self {
            resolution_m: 0.05,
            log_odds_hit: 0.85,
            log_odds_miss: -0.4,
            log_odds_min: -4.0,
            log_odds_max: 4.0,
            occupied_threshold: 0.4,
            free_threshold: -0.2,
            chunk_cells: 16,
            max_mapping_range_m: 12.0,
        }
    }
}

/// Weight of the hits a cell's mean hit point remembers (see `OccupancyGrid::hit_sums`).
const MAX_HIT_WEIGHT: f32 = 4096.0;

#[derive(Debug, Clone)]
pub struct OccupancyGrid {
    params: OccupancyParams,
    log_odds: Layer<f32>,
    /// Per cell, the number of the last scan that updated it: a scan updates a cell at most
    /// once, and a hit wins over the misses of the same scan. Without this, the many beams
    /// that graze a wall's cells on their way past erase the wall the few beams that end on it
    /// found (walls lying on cell edges vanished from the map this way, and the robot drove
    /// into a door jamb it had mapped free).
    scan_stamp: Layer<u32>,
    scans: u32,
    /// Per cell, where in it the beams ended: the sums of the hits' offsets from the cell's
    /// centre (x, y, metres) and their weight. Walls lie anywhere in a cell, often on its edge;
    /// the matcher aligns scans to these points, not to cell centres, which pulled every
    /// match by up to half a cell and made the map creep.
    hit_sums: Layer<[f32; 3]>,
    /// Bumped whenever the geometry changes, so dependent layers know to follow.
    generation: u64,
    /// Where a cell's state ([`OccupancyGrid::classify`]) changed, for the layers derived from
    /// the states to update only there. Log-odds changes that keep the state are not marked:
    /// nothing derived reads them.
    changes: ChangeTiles,
    /// Where the robot's centre has been (trodden.rs); a cell newly trodden counts as a change
    /// for the derived layers, which read it (the costmap).
    trodden: TroddenCells,
}

impl OccupancyGrid {
    pub fn new(params: OccupancyParams) -> Self {
        let geometry = GridGeometry {
            resolution_m: params.resolution_m,
            origin: [0, 0],
            width: 0,
            height: 0,
        };
        Self {
            params,
            log_odds: Layer::new(geometry, 0.0),
            scan_stamp: Layer::new(geometry, 0),
            scans: 0,
            hit_sums: Layer::new(geometry, [0.0; 3]),
            generation: 0,
            changes: ChangeTiles::default(),
            trodden: TroddenCells::new(geometry),
        }
    }

    pub fn params(&self) -> &OccupancyParams {
        &self.params
    }

    pub fn geometry(&self) -> &GridGeometry {
        self.log_odds.geometry()
    }

    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Where the grid stands now, for a derived layer to ask [`OccupancyGrid::changed_since`]
    /// at its next update.
    pub fn change_stamp(&self) -> ChangeStamp {
        self.changes.stamp(self.generation)
    }

    /// Which cells may have changed state since `stamp` was taken: a window of them (whole
    /// tiles), or everything when the geometry changed since.
    pub fn changed_since(&self, stamp: &ChangeStamp) -> Changed {
        self.changes.changed_since(self.generation, stamp)
    }

    pub fn log_odds(&self) -> &[f32] {
        self.log_odds.as_slice()
    }

    #[inline]
    pub fn classify(&self, log_odds: f32) -> Occupancy {
        if log_odds > self.params.occupied_threshold {
            Occupancy::Occupied
        } else if log_odds < self.params.free_threshold {
            Occupancy::Free
        } else {
            Occupancy::Unknown
        }
    }

    #[inline]
    pub fn state(&self, cell: Cell) -> Occupancy {
        self.classify(self.log_odds.get_or_fill(cell))
    }

    #[inline]
    pub fn state_at_index(&self, index: usize) -> Occupancy {
        self.classify(self.log_odds.as_slice()[index])
    }

    /// Makes sure the cells of the box `[min, max]` (metres) are stored; refuses (and
    /// changes nothing) if that would take more than `MAX_GRID_CELLS`.
    pub fn ensure_covers(
        &mut self,
        min: Point2<f64>,
        max: Point2<f64>,
    ) -> Result<(), GrowthRefused> {
        let g = *self.geometry();
        let (cmin, cmax) = (g.cell_of(min), g.cell_of(max));
        if g.width > 0 && g.contains_all(cmin, cmax) {
            return Ok(());
        }
        let grown = if g.width == 0 {
            let seed = GridGeometry {
                origin: cmin,
                width: 1,
                height: 1,
                ..g
            };
            seed.grown_to_cover(cmin, cmax, self.params.chunk_cells)?
        } else {
            g.grown_to_cover(cmin, cmax, self.params.chunk_cells)?
        };
        self.log_odds.resize_to(grown);
        self.hit_sums.resize_to(grown);
        self.trodden.resize_to(grown);
        self.changes.reset(grown.width, grown.height);
        self.generation += 1;
        Ok(())
    }

    /// Marks the robot's footprint free where nothing was seen yet: the robot stands there.
    pub fn clear_footprint(
        &mut self,
        center: Point2<f64>,
        radius_m: f64,
    ) -> Result<(), GrowthRefused> {
        let r = radius_m;
        self.ensure_covers(
            center - nalgebra::Vector2::new(r, r),
            center + nalgebra::Vector2::new(r, r),
        )?;
        let g = *self.geometry();
        let (lo, hi) = (
            g.cell_of(Point2::new(center.x - r, center.y - r)),
            g.cell_of(Point2::new(center.x + r, center.y + r)),
        );
        let free = self.params.log_odds_miss;
        self.changes.begin();
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                let c = g.center_of([cx, cy]);
                if (c - center).norm() <= r && self.state([cx, cy]) == Occupancy::Unknown {
                    if let Some(v) = self.log_odds.get_mut([cx, cy]) {
                        *v = free;
                    }
                    if self.state([cx, cy]) != Occupancy::Unknown {
                        if let Some(i) = g.index([cx, cy]) {
                            self.changes.mark_index(i);
                        }
                    }
                }
            }
        }
        Ok(())
    }

    /// Records that the robot's centre went from where it last trod to `center` (see
    /// trodden.rs). Cells off the grid are not marked; the grid does not grow for this.
    pub fn tread(&mut self, center: Point2<f64>) {
        self.change_trodden(|trodden, changed| trodden.tread(center, changed));
    }

    /// Forgets the trodden marks within `radius_m` of `center`; the centres of the cells that
    /// had one.
    pub fn untread_within(&mut self, center: Point2<f64>, radius_m: f64) -> Vec<Point2<f64>> {
        let geometry = *self.geometry();
        let mut forgotten = Vec::new();
        self.change_trodden(|trodden, changed| {
            trodden.forget_within(center, radius_m, |index| {
                forgotten.push(geometry.center_of(geometry.cell_at(index)));
                changed(index);
            })
        });
        forgotten
    }

    /// Marks the cells holding `points` as trodden again (marks given back).
    pub fn retread(&mut self, points: &[Point2<f64>]) {
        self.change_trodden(|trodden, changed| {
            for &p in points {
                trodden.mark_at(p, &mut *changed);
            }
        });
    }

    /// Runs `change` on the trodden marks and records each cell it reports as a change for
    /// the derived layers (a free one only: only a free cell's class reads the mark); how
    /// many it reported.
    fn change_trodden(
        &mut self,
        change: impl FnOnce(&mut TroddenCells, &mut dyn FnMut(usize)),
    ) -> usize {
        self.changes.begin();
        let (changes, log_odds) = (&mut self.changes, self.log_odds.as_slice());
        let free_below = self.params.free_threshold;
        let mut reported = 0;
        change(&mut self.trodden, &mut |index| {
            reported += 1;
            if log_odds[index] < free_below {
                changes.mark_index(index);
            }
        });
        reported
    }

    /// Whether the robot's centre has crossed the cell at `index` (or one beside it).
    #[inline]
    pub fn is_trodden_index(&self, index: usize) -> bool {
        self.trodden.contains_index(index)
    }

    /// The trodden marks, row-major like [`OccupancyGrid::log_odds`].
    pub fn trodden(&self) -> &[bool] {
        self.trodden.as_slice()
    }

    /// Integrates one scan taken at `robot_pose` (odometry frame, or corrected pose).
    /// Beams with no return clear free space up to `range_max_m`; hits mark their end cell.
    /// Either stops at `max_mapping_range_m`, with no hit marked there.
    /// Non-finite or negative ranges are beams with no information and are skipped.
    /// A scan the grid cannot grow to hold (past `MAX_GRID_CELLS`) changes nothing and is
    /// refused: the caller counts it as a rejected frame.
    pub fn integrate_scan(
        &mut self,
        scan: &LaserScan,
        robot_pose: &Pose2,
    ) -> Result<(), GrowthRefused> {
        let laser_in_map = robot_pose.compose(&scan.laser_in_robot);
        let origin = laser_in_map.position();
        // Grow only to what the beams reach, not to a disc of the sensor's range: indoors most
        // beams end at a wall, and a tight grid keeps every per-decision pass small.
        // Each beam's end, worked out once for both passes (the trigonometry is most of it).
        let cap_m = self.params.max_mapping_range_m;
        let beams: Vec<(Point2<f64>, bool)> = scan
            .ranges_m
            .iter()
            .enumerate()
            .filter_map(|(i, &range)| {
                let full_m = beam_length(range, scan)?;
                let length = full_m.min(cap_m);
                let angle = laser_in_map.theta + scan.beam_angle_rad(i);
                let end = Point2::new(
                    origin.x + length * angle.cos(),
                    origin.y + length * angle.sin(),
                );
                Some((end, full_m < scan.range_max_m && full_m <= cap_m))
            })
            .collect();
        let (mut lo, mut hi) = (origin, origin);
        for (end, _) in &beams {
            lo = Point2::new(lo.x.min(end.x), lo.y.min(end.y));
            hi = Point2::new(hi.x.max(end.x), hi.y.max(end.y));
        }
        self.ensure_covers(lo, hi)?;
        let geometry = *self.geometry();
        let (hit, miss) = (self.params.log_odds_hit, self.params.log_odds_miss);
        let (lo_limit, hi_limit) = (self.params.log_odds_min, self.params.log_odds_max);
        self.scan_stamp.resize_to(geometry);
        if self.scans == u32::MAX {
            self.scan_stamp.as_mut_slice().fill(0);
            self.scans = 0;
        }
        self.scans += 1;
        let scan_id = self.scans;
        let (occupied_above, free_below) =
            (self.params.occupied_threshold, self.params.free_threshold);
        // The states of `classify`, as numbers.
        let state = move |lo: f32| {
            if lo > occupied_above {
                2u8
            } else {
                u8::from(lo < free_below)
            }
        };
        self.changes.begin();
        let changes = &mut self.changes;
        let cells = self.log_odds.as_mut_slice();
        let stamp = self.scan_stamp.as_mut_slice();
        let sums = self.hit_sums.as_mut_slice();
        for &(end, is_hit) in &beams {
            if !is_hit {
                continue;
            }
            let cell = geometry.cell_of(end);
            if let Some(index) = geometry.index(cell) {
                let offset = end - geometry.center_of(cell);
                let sum = &mut sums[index];
                // A running mean that forgets slowly, so that a wall seen again from a
                // corrected pose moves the point toward where it is now seen.
                if sum[2] >= MAX_HIT_WEIGHT {
                    let keep = (MAX_HIT_WEIGHT - 1.0) / sum[2];
                    *sum = [sum[0] * keep, sum[1] * keep, sum[2] * keep];
                }
                *sum = [
                    sum[0] + offset.x as f32,
                    sum[1] + offset.y as f32,
                    sum[2] + 1.0,
                ];
                if stamp[index] != scan_id {
                    stamp[index] = scan_id;
                    let before = cells[index];
                    cells[index] = (before + hit).clamp(lo_limit, hi_limit);
                    if state(before) != state(cells[index]) {
                        changes.mark_index(index);
                    }
                }
            }
        }
        let occupied = self.params.occupied_threshold;
        for &(end, _) in &beams {
            walk(&geometry, origin, end, |index, local, _| {
                if stamp[index] != scan_id {
                    // A beam that passes an occupied cell beside the surface seen in it, not
                    // through it, says nothing against it (graze.rs); it is not stamped, so a
                    // beam of this scan that does cross the surface still counts.
                    if cells[index] > occupied
                        && only_grazes(&geometry, cells, sums, occupied, local, origin, end)
                    {
                        return true;
                    }
                    stamp[index] = scan_id;
                    let before = cells[index];
                    cells[index] = (before + miss).clamp(lo_limit, hi_limit);
                    if state(before) != state(cells[index]) {
                        changes.mark_index(index);
                    }
                }
                true
            });
        }
        Ok(())
    }

    /// Replaces this map by `rebuilt` (the same scans placed again at corrected poses), with a
    /// generation past both, so that every derived layer synced to either sees everything
    /// as changed.
    pub fn adopt(&mut self, rebuilt: OccupancyGrid) {
        let generation = self.generation.max(rebuilt.generation) + 1;
        *self = rebuilt;
        self.generation = generation;
    }

    /// A grid from saved layers (a continued mission, `explorer/mission_state.rs`): per cell of
    /// `geometry`, row-major, the log-odds, the hit sums ([`OccupancyGrid::hit_sums`]) and the
    /// trodden marks. Refused, naming what is wrong, when a count differs from the geometry's,
    /// the resolution is not the params', or a value is not finite or out of its range.
    pub fn from_layers(
        params: OccupancyParams,
        geometry: GridGeometry,
        log_odds: Vec<f32>,
        hit_sums: Vec<[f32; 3]>,
        trodden: Vec<bool>,
    ) -> Result<Self, String> {
        if geometry.resolution_m != params.resolution_m {
            return Err(format!(
                "resolution {} m differs from the engine's {} m",
                geometry.resolution_m, params.resolution_m
            ));
        }
        if geometry.len() > crate::map::geometry::MAX_GRID_CELLS {
            return Err(format!(
                "{} x {} cells: at most {} cells",
                geometry.width,
                geometry.height,
                crate::map::geometry::MAX_GRID_CELLS
            ));
        }
        let (lo, hi) = (params.log_odds_min, params.log_odds_max);
        if let Some(i) = log_odds.iter().position(|v| !(lo..=hi).contains(v)) {
            return Err(format!(
                "log-odds of cell {i} is {}: not in [{lo}, {hi}]",
                log_odds[i]
            ));
        }
        let bad_hit = |h: &[f32; 3]| {
            let half = params.resolution_m as f32 * 0.5 + 1e-4;
            let ok = h[2].is_finite()
                && (0.0..=MAX_HIT_WEIGHT).contains(&h[2])
                && h[..2]
                    .iter()
                    .all(|v| v.is_finite() && v.abs() <= half * h[2]);
            !ok
        };
        if let Some(i) = hit_sums.iter().position(bad_hit) {
            return Err(format!(
                "hit sums of cell {i} are {:?}: not finite, or outside the cell, or a weight outside [0, {MAX_HIT_WEIGHT}]",
                hit_sums[i]
            ));
        }
        let count =
            |name: &str, n: usize| format!("{n} {name} values for {} cells", geometry.len());
        let (n_log, n_hit, n_trod) = (log_odds.len(), hit_sums.len(), trodden.len());
        let log_odds =
            Layer::from_cells(geometry, log_odds, 0.0).ok_or_else(|| count("log-odds", n_log))?;
        let hit_sums = Layer::from_cells(geometry, hit_sums, [0.0; 3])
            .ok_or_else(|| count("hit-sum", n_hit))?;
        let trodden =
            TroddenCells::from_marks(geometry, trodden).ok_or_else(|| count("trodden", n_trod))?;
        let mut changes = ChangeTiles::default();
        changes.reset(geometry.width, geometry.height);
        Ok(Self {
            params,
            log_odds,
            scan_stamp: Layer::new(geometry, 0),
            scans: 0,
            hit_sums,
            generation: 1,
            changes,
            trodden,
        })
    }

    /// Per cell, row-major, the sums of the hits' offsets from the cell's centre (x, y, metres)
    /// and their weight: what [`OccupancyGrid::hit_point_at_index`] reads.
    pub fn hit_sums(&self) -> &[[f32; 3]] {
        self.hit_sums.as_slice()
    }

    /// Replaces the map by clear-cut states on `geometry` (hand-made maps, loaded maps).
    pub fn set_from_states(&mut self, geometry: &GridGeometry, states: &[Occupancy]) {
        let (free, occupied) = (self.params.log_odds_min, self.params.log_odds_max);
        self.log_odds.reset(*geometry);
        self.hit_sums.reset(*geometry);
        self.trodden.reset(*geometry);
        self.changes.reset(geometry.width, geometry.height);
        for (v, s) in self.log_odds.as_mut_slice().iter_mut().zip(states) {
            *v = match s {
                Occupancy::Free => free,
                Occupancy::Occupied => occupied,
                Occupancy::Unknown => 0.0,
            };
        }
        self.generation += 1;
    }

    /// Where in the cell at `index` the beams ended (their mean), or its centre when no beam
    /// ended there (hand-made and loaded maps).
    #[inline]
    pub fn hit_point_at_index(&self, index: usize) -> Point2<f64> {
        let g = self.geometry();
        let centre = g.center_of(g.cell_at(index));
        match self.hit_sums.as_slice().get(index) {
            Some(&[x, y, w]) if w > 0.0 => {
                Point2::new(centre.x + (x / w) as f64, centre.y + (y / w) as f64)
            }
            _ => centre,
        }
    }

    /// Counts of (free, occupied) cells.
    pub fn counts(&self) -> (usize, usize) {
        let mut free = 0;
        let mut occupied = 0;
        for &v in self.log_odds.as_slice() {
            match self.classify(v) {
                Occupancy::Free => free += 1,
                Occupancy::Occupied => occupied += 1,
                Occupancy::Unknown => {}
            }
        }
        (free, occupied)
    }
}

/// Length of the free stretch of a beam (a hit ends before `range_max_m`), or `None` for a
/// beam with no information (NaN, negative, shorter than the sensor's minimum).
fn beam_length(range_m: f32, scan: &LaserScan) -> Option<f64> {
    let range = range_m as f64;
    if range.is_nan() || range < scan.range_min_m {
        return None;
    }
    if range.is_finite() && range < scan.range_max_m {
        Some(range)
    } else {
        Some(scan.range_max_m)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A scan whose beams are given as (angle, range) pairs, one beam per pair.
    pub(crate) fn scan_from(angle_min: f64, increment: f64, ranges: Vec<f32>) -> LaserScan {
        LaserScan {
            stamp_s: 0.0,
            pose_in_odom: Pose2::default(),
            laser_in_robot: Pose2::default(),
            angle_min_rad: angle_min,
            angle_increment_rad: increment,
            range_min_m: 0.05,
            range_max_m: 8.0,
            ranges_m: ranges,
        }
    }

    /// A range the driver could not measure reaches the engine as NaN (rosbridge's `null`, a
    /// SICK 0, a value below the scanner's minimum; drivers/src/scan_guard.rs): it must never
    /// clear cells, where a no-return (+inf) beam clears up to the range maximum. Issue 20: an
    /// obstacle too close to measure came as `null`, was read as +inf and became free space.
    #[test]
    fn null_range_from_rosbridge_never_clears_free_space() {
        let free_cells = |range_m: f32| {
            let mut grid = OccupancyGrid::new(OccupancyParams::default());
            grid.integrate_scan(
                &scan_from(-1.0, 0.01, vec![range_m; 201]),
                &Pose2::default(),
            )
            .unwrap();
            grid.counts().0
        };
        // The contrast that makes the test mean something: +inf does clear.
        assert!(free_cells(f32::INFINITY) > 100);
        assert_eq!(free_cells(f32::NAN), 0, "an unknown range cleared cells");
        // Below range_min (too close to measure) is no information either.
        assert_eq!(free_cells(0.01), 0);
    }

    #[test]
    fn an_adopted_grid_makes_derived_layers_see_everything_changed() {
        use crate::map::changes::Changed;
        let mut live = OccupancyGrid::new(OccupancyParams::default());
        live.integrate_scan(&scan_from(0.0, 0.01, vec![1.0; 10]), &Pose2::default())
            .unwrap();
        let stamp = live.change_stamp();
        let mut rebuilt = OccupancyGrid::new(OccupancyParams::default());
        rebuilt
            .integrate_scan(
                &scan_from(0.0, 0.01, vec![1.0; 10]),
                &Pose2::new(0.1, 0.0, 0.0),
            )
            .unwrap();
        let before = live.generation().max(rebuilt.generation());
        live.adopt(rebuilt);
        assert!(live.generation() > before);
        assert_eq!(live.changed_since(&stamp), Changed::Everything);
    }

    #[test]
    fn state_changes_are_recorded_where_they_happen_and_same_state_updates_are_not() {
        use crate::map::changes::Changed;
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let scan = scan_from(0.0, 0.0, vec![1.2]);
        let pose = Pose2::new(0.02, 0.02, 0.0);
        grid.integrate_scan(&scan, &pose).unwrap();
        let first = grid.change_stamp();
        // The same beam again: the cells' log-odds move on, their states do not.
        grid.integrate_scan(&scan, &pose).unwrap();
        assert_eq!(grid.changed_since(&first), Changed::Nothing);
        let second = grid.change_stamp();
        // Something appears on the beam's way: only its tile changed.
        for _ in 0..2 {
            grid.integrate_scan(&scan_from(0.0, 0.0, vec![1.0]), &pose)
                .unwrap();
        }
        let g = *grid.geometry();
        let wall = g.cell_of(nalgebra::Point2::new(1.02, 0.02));
        assert_eq!(grid.state(wall), Occupancy::Occupied);
        let Changed::Window(w) = grid.changed_since(&second) else {
            panic!("a window changed");
        };
        let (x, y) = (
            (wall[0] - g.origin[0]) as usize,
            (wall[1] - g.origin[1]) as usize,
        );
        assert!(w.x0 <= x && x <= w.x1 && w.y0 <= y && y <= w.y1);
        assert!(w.cells() < g.len(), "{w:?} is not the whole grid");
        // Growing the grid changes everything.
        grid.integrate_scan(&scan, &Pose2::new(-3.0, -3.0, 0.0))
            .unwrap();
        assert_eq!(grid.changed_since(&second), Changed::Everything);
    }

    #[test]
    fn a_beam_frees_its_path_and_marks_its_hit() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let scan = scan_from(0.0, 0.0, vec![1.0]);
        grid.integrate_scan(&scan, &Pose2::new(0.02, 0.02, 0.0))
            .unwrap();
        assert_eq!(grid.state([0, 0]), Occupancy::Free);
        assert_eq!(grid.state([10, 0]), Occupancy::Free);
        assert_eq!(grid.state([20, 0]), Occupancy::Occupied);
        assert_eq!(grid.state([21, 0]), Occupancy::Unknown);
        assert_eq!(grid.state([5, 3]), Occupancy::Unknown);
    }

    #[test]
    fn no_return_clears_to_max_range_without_a_hit() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let scan = scan_from(std::f64::consts::FRAC_PI_2, 0.0, vec![f32::INFINITY]);
        grid.integrate_scan(&scan, &Pose2::new(0.02, 0.02, 0.0))
            .unwrap();
        assert_eq!(grid.state([0, 159]), Occupancy::Free);
        assert_eq!(grid.counts().1, 0);
    }

    /// Regression: the Intel log's 80 m no-returns cleared rays 80 m long out of the
    /// building, so the replayed map was a disc 160 m wide around a 30 m lab.
    #[test]
    fn long_beams_map_only_up_to_the_mapping_range() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let mut scan = scan_from(0.0, std::f64::consts::FRAC_PI_2, vec![f32::INFINITY, 15.0]);
        scan.range_max_m = 80.0;
        grid.integrate_scan(&scan, &Pose2::new(0.02, 0.02, 0.0))
            .unwrap();
        // 12 m = 240 cells: free up to there along both beams, nothing beyond, no hit.
        assert_eq!(grid.state([235, 0]), Occupancy::Free);
        assert_eq!(grid.state([0, 235]), Occupancy::Free);
        assert_eq!(grid.state([250, 0]), Occupancy::Unknown);
        assert_eq!(grid.state([0, 300]), Occupancy::Unknown);
        assert_eq!(grid.counts().1, 0);
    }

    #[test]
    fn nan_beams_are_ignored() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let scan = scan_from(0.0, 0.1, vec![f32::NAN, -1.0]);
        grid.integrate_scan(&scan, &Pose2::default()).unwrap();
        assert_eq!(grid.counts(), (0, 0));
    }

    #[test]
    fn repeated_free_evidence_overrides_one_spurious_hit() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let pose = Pose2::new(0.02, 0.02, 0.0);
        grid.integrate_scan(&scan_from(0.0, 0.0, vec![0.5]), &pose)
            .unwrap();
        assert_eq!(grid.state([10, 0]), Occupancy::Occupied);
        for _ in 0..4 {
            grid.integrate_scan(&scan_from(0.0, 0.0, vec![2.0]), &pose)
                .unwrap();
        }
        assert_eq!(grid.state([10, 0]), Occupancy::Free);
    }

    /// Regression: a wall lying on a cell edge (y = 0), seen at a grazing angle. The beams that
    /// end on its far part all pass through the cells of its near part first; one scan's worth
    /// of those misses used to erase the near part the beams ending there had hit.
    #[test]
    fn a_wall_seen_at_a_grazing_angle_stays_occupied() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        let pose = Pose2::new(-4.0, 0.3, 0.0);
        // Beams ending on the wall line from x = 2.0 to x = 3.0, just on its upper side.
        let (first, last) = ((-0.3f64).atan2(6.0), (-0.3f64).atan2(7.0));
        let increment = 0.0002;
        let beams = ((last - first) / increment) as usize + 1;
        let ranges: Vec<f32> = (0..beams)
            .map(|k| {
                let a = first + increment * k as f64;
                (0.2999 / (-a).sin()) as f32
            })
            .collect();
        grid.integrate_scan(&scan_from(first, increment, ranges), &pose)
            .unwrap();
        for x in [2.02, 2.5, 2.95] {
            let cell = grid.geometry().cell_of(Point2::new(x, 0.001));
            assert_eq!(
                grid.state(cell),
                Occupancy::Occupied,
                "wall cell at x = {x}"
            );
        }
    }

    /// A wall along y = 0 (on a cell edge, hits just above it) seen head-on by one scan from
    /// above, for its x 2-3 m.
    fn wall_seen_from_above(grid: &mut OccupancyGrid) {
        let pose = Pose2::new(2.5, 1.0, 0.0);
        let (first, last) = ((-1.0f64).atan2(-0.5), (-1.0f64).atan2(0.5));
        let increment = 0.005;
        let beams = ((last - first) / increment) as usize + 1;
        let ranges: Vec<f32> = (0..beams)
            .map(|k| (0.9999 / (-(first + increment * k as f64).sin())) as f32)
            .collect();
        grid.integrate_scan(&scan_from(first, increment, ranges), &pose)
            .unwrap();
    }

    fn wall_cells_occupied(grid: &OccupancyGrid) -> Vec<(f64, Occupancy)> {
        [2.02, 2.25, 2.5, 2.75, 2.98]
            .iter()
            .map(|&x| {
                (
                    x,
                    grid.state(grid.geometry().cell_of(Point2::new(x, 0.001))),
                )
            })
            .filter(|(_, s)| *s != Occupancy::Occupied)
            .collect()
    }

    /// Regression (issue 18, rooms merging across erased walls): a wall mapped once, then
    /// passed by the beams of later scans at a grazing angle on their way to a farther part of
    /// the same wall line. Each scan's misses lowered its cells until the wall was gone.
    #[test]
    fn a_wall_grazed_by_later_scans_stays_occupied() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        wall_seen_from_above(&mut grid);
        assert_eq!(wall_cells_occupied(&grid), vec![]);
        // From far west, 0.1 m above the line: beams ending on it at x 3.5-5 m pass the
        // mapped stretch within a cell of it.
        let pose = Pose2::new(-4.0, 0.1, 0.0);
        let (first, last) = ((-0.1f64).atan2(7.5), (-0.1f64).atan2(9.0));
        let increment = 0.00002;
        let beams = ((last - first) / increment) as usize + 1;
        let ranges: Vec<f32> = (0..beams)
            .map(|k| (0.0999 / (-(first + increment * k as f64).sin())) as f32)
            .collect();
        let mut scan = scan_from(first, increment, ranges);
        scan.range_max_m = 20.0;
        for _ in 0..10 {
            grid.integrate_scan(&scan, &pose).unwrap();
        }
        assert_eq!(wall_cells_occupied(&grid), vec![]);
    }

    /// Beams that cross the surface (a door opened, a person gone) still clear it.
    #[test]
    fn a_wall_crossed_by_later_beams_is_cleared() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        wall_seen_from_above(&mut grid);
        let pose = Pose2::new(2.5, 1.0, 0.0);
        let (first, last) = ((-1.0f64).atan2(-0.5), (-1.0f64).atan2(0.5));
        let increment = 0.005;
        let beams = ((last - first) / increment) as usize + 1;
        let scan = scan_from(first, increment, vec![2.5; beams]);
        for _ in 0..4 {
            grid.integrate_scan(&scan, &pose).unwrap();
        }
        for x in [2.02, 2.5, 2.98] {
            let cell = grid.geometry().cell_of(Point2::new(x, 0.001));
            assert_eq!(grid.state(cell), Occupancy::Free, "x = {x}");
        }
    }

    #[test]
    fn grid_grows_to_negative_coordinates_and_keeps_old_cells() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        grid.integrate_scan(
            &scan_from(0.0, 0.0, vec![1.0]),
            &Pose2::new(0.02, 0.02, 0.0),
        )
        .unwrap();
        let generation = grid.generation();
        grid.integrate_scan(
            &scan_from(0.0, 0.0, vec![1.0]),
            &Pose2::new(-20.0, -20.0, 0.0),
        )
        .unwrap();
        assert!(grid.generation() > generation);
        assert_eq!(grid.state([20, 0]), Occupancy::Occupied);
        assert_eq!(grid.state([-380, -400]), Occupancy::Occupied);
    }

    #[test]
    fn footprint_is_free_but_seen_walls_stay() {
        let mut grid = OccupancyGrid::new(OccupancyParams::default());
        grid.integrate_scan(
            &scan_from(0.0, 0.0, vec![0.2]),
            &Pose2::new(0.02, 0.02, 0.0),
        )
        .unwrap();
        grid.clear_footprint(Point2::new(0.0, 0.0), 0.25).unwrap();
        assert_eq!(grid.state([-4, 0]), Occupancy::Free);
        assert_eq!(grid.state([4, 0]), Occupancy::Occupied);
    }
}
