//! Line of sight over the occupancy grid: which cells a sensor at a point would see across a
//! fan of directions. Shared by the view-map update and by the gain of candidate poses.

use nalgebra::Point2;

use crate::map::cellflags::{CellFlags, FREE, OCCUPIED};
use crate::map::geometry::{Cell, GridGeometry};
use crate::map::grid::{Occupancy, OccupancyGrid};
use crate::map::integral::BlockSums;
use crate::map::raycast;

/// Anything that can say what a cell is.
pub trait CellStates {
    fn geometry(&self) -> &GridGeometry;
    fn state_at(&self, index: usize) -> Occupancy;
}

impl CellStates for OccupancyGrid {
    fn geometry(&self) -> &GridGeometry {
        OccupancyGrid::geometry(self)
    }

    #[inline]
    fn state_at(&self, index: usize) -> Occupancy {
        self.state_at_index(index)
    }
}

/// A fan of rays: from `origin`, directions `[start_rad, end_rad]` (world frame, `end >= start`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fan {
    pub origin: Point2<f64>,
    pub start_rad: f64,
    pub end_rad: f64,
    pub range_min_m: f64,
    pub range_max_m: f64,
}

impl Fan {
    /// Angular step so that neighbouring rays are at most `spacing` cells apart at full range.
    pub fn step_for(&self, resolution_m: f64, spacing: f64) -> f64 {
        (spacing * resolution_m / self.range_max_m.max(resolution_m)).max(1e-3)
    }
}

/// How far a ray may pass through cells the laser has not mapped before it is considered
/// blocked: a single unknown cell inside free space is usually a gap between beams.
const MAX_UNKNOWN_RUN: u32 = 2;

/// Calls `visit(index, cell, distance_m)` for every free cell seen by the fan within its range
/// band. Rays stop at occupied cells, at the layer edge and after a short run of unknown cells.
/// A cell may be visited by several rays; callers deduplicate when they count.
pub fn cast_fan<S: CellStates>(
    states: &S,
    fan: &Fan,
    step_rad: f64,
    mut visit: impl FnMut(usize, Cell, f64),
) {
    let geometry = *states.geometry();
    let valid =
        fan.end_rad >= fan.start_rad && fan.origin.x.is_finite() && fan.origin.y.is_finite();
    if geometry.is_empty() || !valid {
        return;
    }
    let rays = ((fan.end_rad - fan.start_rad) / step_rad).ceil().max(0.0) as usize + 1;
    let res = geometry.resolution_m;
    // The fan's origin relative to the layer's corner, so cell centres need no division.
    let ox = fan.origin.x - geometry.origin[0] as f64 * res;
    let oy = fan.origin.y - geometry.origin[1] as f64 * res;
    let min_sq = fan.range_min_m * fan.range_min_m;
    let max_sq = fan.range_max_m * fan.range_max_m;
    for k in 0..rays {
        let angle = (fan.start_rad + step_rad * k as f64).min(fan.end_rad);
        let end = Point2::new(
            fan.origin.x + fan.range_max_m * angle.cos(),
            fan.origin.y + fan.range_max_m * angle.sin(),
        );
        let mut unknown_run = 0;
        raycast::walk(&geometry, fan.origin, end, |index, local, _| {
            match states.state_at(index) {
                Occupancy::Occupied => false,
                Occupancy::Unknown => {
                    unknown_run += 1;
                    unknown_run <= MAX_UNKNOWN_RUN
                }
                Occupancy::Free => {
                    unknown_run = 0;
                    let (dx, dy) = (
                        (local[0] as f64 + 0.5) * res - ox,
                        (local[1] as f64 + 0.5) * res - oy,
                    );
                    let d_sq = dx * dx + dy * dy;
                    if d_sq > max_sq {
                        return false;
                    }
                    if d_sq >= min_sq {
                        let cell = [local[0] + geometry.origin[0], local[1] + geometry.origin[1]];
                        visit(index, cell, d_sq.sqrt());
                    }
                    true
                }
            }
        });
    }
}

/// Working memory of [`count_fan`], kept across fans: a bit per cell of the square around a
/// fan's origin that holds every cell within its range, for counting each cell once.
#[derive(Debug, Clone, Default)]
pub struct FanScratch {
    /// Grid-local cell of the square's corner, and its side in cells.
    x0: i64,
    y0: i64,
    side: usize,
    bits: Vec<u64>,
    /// The words of `bits` not zero: clearing only those keeps a fan's set-up independent of
    /// its range.
    dirty: Vec<usize>,
}

impl FanScratch {
    /// The square centred on the origin cell `(cx, cy)`, `reach` cells each way.
    fn reset(&mut self, cx: i64, cy: i64, reach: i64) {
        for &w in &self.dirty {
            self.bits[w] = 0;
        }
        self.dirty.clear();
        self.x0 = cx - reach;
        self.y0 = cy - reach;
        self.side = (2 * reach + 1) as usize;
        let words = (self.side * self.side).div_ceil(64);
        if self.bits.len() < words {
            self.bits.resize(words, 0);
        }
    }

    /// True the first time it is called for a cell. The cell must be in the square: callers
    /// only stamp cells within the fan's range, and the square holds them all.
    #[inline]
    fn first(&mut self, x: i64, y: i64) -> bool {
        let i = (y - self.y0) as usize * self.side + (x - self.x0) as usize;
        let (word, bit) = (i / 64, 1u64 << (i % 64));
        let old = self.bits[word];
        if old == 0 {
            self.dirty.push(word);
        }
        self.bits[word] = old | bit;
        old & bit == 0
    }
}

/// How many distinct cells with `bit` set [`cast_fan`] would visit on the same cells: the
/// gains' inner loop. The rays are those of [`cast_fan`], cell for cell (the same arithmetic
/// as [`raycast::walk`]), reading one flag byte per cell. A ray is skipped only where `blocks`
/// shows no cell with `bit` anywhere it can reach (the cells between its ends, and one more
/// around: rounding moves a walk by at most a cell, near corners), so the count is the same.
pub fn count_fan(
    cells: &CellFlags,
    blocks: &BlockSums,
    fan: &Fan,
    step_rad: f64,
    bit: u8,
    fan_scratch: &mut FanScratch,
) -> usize {
    let geometry = *cells.geometry();
    let valid =
        fan.end_rad >= fan.start_rad && fan.origin.x.is_finite() && fan.origin.y.is_finite();
    if geometry.is_empty() || !valid {
        return 0;
    }
    let rays = ((fan.end_rad - fan.start_rad) / step_rad).ceil().max(0.0) as usize + 1;
    let res = geometry.resolution_m;
    let ox = fan.origin.x - geometry.origin[0] as f64 * res;
    let oy = fan.origin.y - geometry.origin[1] as f64 * res;
    // `raycast::walk`'s set-up, the same for every ray of the fan.
    let inv = 1.0 / res;
    let (gx, gy) = (geometry.origin[0] as f64, geometry.origin[1] as f64);
    let (fx, fy) = (fan.origin.x * inv - gx, fan.origin.y * inv - gy);
    let (w, h) = (geometry.width as i64, geometry.height as i64);
    let (cx0, cy0) = (fx.floor() as i64, fy.floor() as i64);
    if cx0 < 0 || cy0 < 0 || cx0 >= w || cy0 >= h {
        return 0;
    }
    // A ray ends in the cell of its end point, within range; with a cell of margin for
    // rounding the square holds every cell any ray reaches.
    let range_cells = fan.range_max_m * inv;
    let reach = range_cells.ceil() as i64 + 2;
    let in_range = InRange::new(range_cells);
    fan_scratch.reset(cx0, cy0, reach);
    let mut walk = Walk {
        flags: cells.flags(),
        origin: (ox, oy),
        res,
        bit,
        min_sq: fan.range_min_m * fan.range_min_m,
        max_sq: fan.range_max_m * fan.range_max_m,
        width: w,
        height: h,
        count: 0,
    };
    for k in 0..rays {
        let angle = (fan.start_rad + step_rad * k as f64).min(fan.end_rad);
        let (tx, ty) = (
            (fan.origin.x + fan.range_max_m * angle.cos()) * inv - gx,
            (fan.origin.y + fan.range_max_m * angle.sin()) * inv - gy,
        );
        let (ex, ey) = (tx.floor() as i64, ty.floor() as i64);
        let (x0, y0) = (cx0.min(ex) - 1, cy0.min(ey) - 1);
        let (x1, y1) = (cx0.max(ex) + 1, cy0.max(ey) + 1);
        if !blocks.any_in(x0, y0, x1, y1) {
            continue;
        }
        let (sx, t_max_x, t_dx) = raycast::axis(tx - fx, fx, cx0);
        let (sy, t_max_y, t_dy) = raycast::axis(ty - fy, fy, cy0);
        let steps = (ex - cx0).abs() + (ey - cy0).abs();
        let ray = Ray {
            cell: (cx0, cy0),
            step: (sx, sy),
            t_max: (t_max_x, t_max_y),
            t_delta: (t_dx, t_dy),
            steps,
            near_end: steps - steps_in_range((tx - fx).abs() + (ty - fy).abs(), in_range),
        };
        // Rays that stay a cell inside the grid need no check at each step.
        if x0 >= 0 && y0 >= 0 && x1 < w && y1 < h {
            walk.ray::<false>(&ray, fan_scratch);
        } else {
            walk.ray::<true>(&ray, fan_scratch);
        }
    }
    walk.count
}

/// How many first steps of a ray `range_cells` long, `manhattan_cells` in x plus y, surely
/// reach only cells whose centre is within range, so that the walk need not check.
///
/// The walk's cell after `s` steps is `s` steps (in x plus y) from its first, within a cell in
/// each direction of the exact traversal's (rounding only reorders two steps at a corner),
/// which holds a point of the segment at most `(s + 2) / manhattan` of the way along. Its
/// centre is so at most `(s + 2) range / manhattan + 1.5 sqrt 2` cells from the origin; the
/// count keeps that below the range with a margin for the rounding of distances.
fn steps_in_range(manhattan_cells: f64, in_range: InRange) -> i64 {
    let safe = (manhattan_cells * in_range.0).floor() - 3.0;
    if safe.is_finite() {
        safe.max(0.0) as i64
    } else {
        0
    }
}

/// `(range - 2.2) / range` for a fan `range` cells long (0 if that is not positive), the
/// share of a ray's x-plus-y length that [`steps_in_range`] trusts.
#[derive(Debug, Clone, Copy)]
struct InRange(f64);

impl InRange {
    fn new(range_cells: f64) -> Self {
        let share = (range_cells - 2.2) / range_cells;
        Self(if share > 0.0 { share } else { 0.0 })
    }
}

/// One ray of [`count_fan`]: [`raycast::walk`]'s state after its set-up.
struct Ray {
    cell: (i64, i64),
    step: (i64, i64),
    t_max: (f64, f64),
    t_delta: (f64, f64),
    steps: i64,
    /// With fewer steps than this remaining, cells may be out of range.
    near_end: i64,
}

/// What the rays of [`count_fan`] read, and the count.
struct Walk<'a> {
    flags: &'a [u8],
    /// The fan's origin relative to the grid's corner, in metres, and the cell size.
    origin: (f64, f64),
    res: f64,
    bit: u8,
    min_sq: f64,
    max_sq: f64,
    width: i64,
    height: i64,
    count: usize,
}

impl Walk<'_> {
    /// Walks `ray` as [`cast_fan`] would, counting first visits of `bit` cells in range.
    /// `CHECKED`: stop at the grid's edge (else the ray is known to stay inside).
    #[inline(always)]
    fn ray<const CHECKED: bool>(&mut self, ray: &Ray, fan: &mut FanScratch) {
        let (mut cx, mut cy) = ray.cell;
        let (sx, sy) = ray.step;
        let (mut t_max_x, mut t_max_y) = ray.t_max;
        let (t_dx, t_dy) = ray.t_delta;
        let (step_x, step_y) = (sx, sy * self.width);
        let mut index = cy * self.width + cx;
        let mut remaining = ray.steps;
        let mut unknown_run = 0;
        // Far from the end every cell is in range (see `steps_in_range`), and most are free
        // and not counted: one test each. The last few steps check everything.
        let plain = FREE | OCCUPIED | self.bit;
        let near_end = ray.near_end.max(1);
        loop {
            let f = self.flags[index as usize];
            let far = remaining >= near_end;
            if far && f & plain == FREE {
                unknown_run = 0;
            } else if !self.visit(f, (cx, cy), far, &mut unknown_run, fan) || remaining <= 0 {
                return;
            }
            remaining -= 1;
            // `raycast::walk`'s step.
            if t_max_x < t_max_y {
                cx += sx;
                t_max_x += t_dx;
                index += step_x;
            } else {
                cy += sy;
                t_max_y += t_dy;
                index += step_y;
            }
            if CHECKED && (cx < 0 || cy < 0 || cx >= self.width || cy >= self.height) {
                return;
            }
        }
    }

    /// A cell of a ray with flags `f`, as [`cast_fan`] handles it; false if the ray stops
    /// there. `in_range`: the cell is known to be within range.
    #[inline(always)]
    fn visit(
        &mut self,
        f: u8,
        (cx, cy): (i64, i64),
        in_range: bool,
        unknown_run: &mut u32,
        fan: &mut FanScratch,
    ) -> bool {
        if f & OCCUPIED != 0 {
            return false;
        }
        if f & FREE == 0 {
            *unknown_run += 1;
            return *unknown_run <= MAX_UNKNOWN_RUN;
        }
        *unknown_run = 0;
        if in_range && f & self.bit == 0 {
            return true;
        }
        // As `cast_fan` computes it.
        let (dx, dy) = (
            (cx as f64 + 0.5) * self.res - self.origin.0,
            (cy as f64 + 0.5) * self.res - self.origin.1,
        );
        let d_sq = dx * dx + dy * dy;
        if d_sq > self.max_sq {
            return false;
        }
        if f & self.bit != 0 && d_sq >= self.min_sq && fan.first(cx, cy) {
            self.count += 1;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testgrid::TestGrid;

    #[test]
    fn walls_block_sight_and_range_band_is_respected() {
        // 3 m x 1 m free strip with a wall at x = 2 m.
        let grid = TestGrid::from_ascii(
            0.1,
            &[
                "..............................",
                "....................#.........",
                "....................#.........",
                "..............................",
            ],
        );
        let fan = Fan {
            origin: Point2::new(0.05, 0.15),
            start_rad: 0.0,
            end_rad: 0.0,
            range_min_m: 0.5,
            range_max_m: 3.0,
        };
        let mut seen = Vec::new();
        cast_fan(&grid, &fan, 0.01, |_, cell, d| seen.push((cell, d)));
        assert!(seen.iter().all(|&(_, d)| (0.5..=3.0).contains(&d)));
        assert!(
            seen.iter().all(|&(c, _)| c[0] < 20),
            "saw through the wall: {seen:?}"
        );
        assert_eq!(seen.first().map(|s| s.0), Some([5, 1]));
        assert_eq!(seen.last().map(|s| s.0), Some([19, 1]));
    }

    #[test]
    fn unknown_space_stops_the_ray_after_a_short_gap() {
        let grid = TestGrid::from_ascii(0.1, &["....???.....", "....?......."]);
        let fan = Fan {
            origin: Point2::new(0.05, 0.05),
            start_rad: 0.0,
            end_rad: 0.0,
            range_min_m: 0.0,
            range_max_m: 1.2,
        };
        let mut top = Vec::new();
        cast_fan(&grid, &fan, 0.01, |_, c, _| top.push(c[0]));
        assert_eq!(top.len(), 11, "one unknown cell is a gap, not a wall");
        let fan = Fan {
            origin: Point2::new(0.05, 0.15),
            ..fan
        };
        let mut bottom = Vec::new();
        cast_fan(&grid, &fan, 0.01, |_, c, _| bottom.push(c[0]));
        assert_eq!(bottom, vec![0, 1, 2, 3]);
    }

    #[test]
    fn count_fan_counts_the_cells_cast_fan_visits() {
        use crate::map::cellflags::CAMERA;
        use crate::map::viewmap::ViewMap;
        use crate::planning::blacklist::Blacklist;
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for round in 0..6 {
            // Walls, unknown cells alone and in runs, at 5 cm; a smaller grid than the fans'
            // reach, so rays leave it.
            let rows: Vec<String> = (0..50)
                .map(|_| {
                    (0..70)
                        .map(|_| match rng.random_range(0..200) {
                            0..3 => '#',
                            3..12 => '?',
                            _ => '.',
                        })
                        .collect()
                })
                .collect();
            let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
            let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
            // Seen patches: free cells that do not count, between cells that do.
            let mut view = ViewMap::new(*grid.geometry());
            for _ in 0..30 {
                let at = Point2::new(rng.random_range(0.0..3.5), rng.random_range(0.0..2.5));
                let start_rad = rng.random_range(-4.0..4.0);
                let patch = Fan {
                    origin: at,
                    start_rad,
                    end_rad: start_rad + 0.3,
                    range_min_m: 0.0,
                    range_max_m: rng.random_range(0.2..1.5),
                };
                view.observe(&grid, &patch);
            }
            let mut cells = CellFlags::default();
            cells.rebuild(&grid, Some(&view), &Blacklist::default());
            let mut scratch = FanScratch::default();
            for k in 0..100 {
                let origin = Point2::new(rng.random_range(-0.2..3.7), rng.random_range(-0.2..2.7));
                let start_rad = rng.random_range(-4.0..4.0);
                let fan = Fan {
                    origin,
                    start_rad,
                    end_rad: start_rad + rng.random_range(0.0..4.0),
                    range_min_m: if k % 2 == 0 { 0.0 } else { 0.5 },
                    range_max_m: [0.7, 3.0, 8.0][(k + round) % 3],
                };
                let step = fan.step_for(0.05, 1.0 + (k % 3) as f64);
                let mut visited = std::collections::HashSet::new();
                cast_fan(&grid, &fan, step, |i, _, _| {
                    if cells.flags()[i] & CAMERA != 0 {
                        visited.insert(i);
                    }
                });
                let counted = count_fan(
                    &cells,
                    cells.camera_blocks(),
                    &fan,
                    step,
                    CAMERA,
                    &mut scratch,
                );
                assert_eq!(counted, visited.len(), "round {round} fan {k}: {fan:?}");
            }
        }
    }

    #[test]
    fn cells_before_steps_in_range_are_within_range() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let g = GridGeometry {
            resolution_m: 0.05,
            origin: [-400, -400],
            width: 800,
            height: 800,
        };
        let mut tight = 0;
        for _ in 0..20_000 {
            let range = rng.random_range(0.05..8.0);
            let origin = Point2::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            let a: f64 = rng.random_range(-4.0..4.0);
            let end = Point2::new(origin.x + range * a.cos(), origin.y + range * a.sin());
            let (fx, fy) = (origin.x / 0.05 + 400.0, origin.y / 0.05 + 400.0);
            let (tx, ty) = (end.x / 0.05 + 400.0, end.y / 0.05 + 400.0);
            let range_cells = range / 0.05;
            let safe = steps_in_range((tx - fx).abs() + (ty - fy).abs(), InRange::new(range_cells));
            let mut step = 0;
            raycast::walk(&g, origin, end, |_, local, _| {
                let (dx, dy) = (
                    (local[0] as f64 + 0.5) * 0.05 - (origin.x + 20.0),
                    (local[1] as f64 + 0.5) * 0.05 - (origin.y + 20.0),
                );
                if step < safe {
                    assert!(dx * dx + dy * dy <= range * range, "step {step} of {safe}");
                    // The bound is not loose: some cells it lets through are within seven
                    // cells of the range (it keeps about five in hand).
                    tight += usize::from(dx * dx + dy * dy > (range - 0.35).powi(2));
                }
                step += 1;
                true
            });
        }
        assert!(tight > 0, "the bound is never tested near the range");
    }
}
