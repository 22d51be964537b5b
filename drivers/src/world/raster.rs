//! Rasterises a world into a [`TruthGrid`]: blocked cells, then a flood fill from the start.

use super::geometry::{point_in_polygon, segment_segment_distance};
use super::limits::MAX_TRUTH_CELLS;
use super::pixels::PixelGrid;
use super::{TruthGrid, World};

/// Tolerance, in pixels, so that a cell edge lying on a pixel edge does not overlap the
/// neighbouring pixel through rounding.
const PIXEL_EDGE_EPS: f64 = 1e-6;

/// Blocked cells, plus blocked cell edges: a wall lying exactly on a cell edge blocks the
/// passage between the two cells but neither cell, so a room whose walls are on cell edges
/// keeps all of its floor.
struct Blocked {
    origin: [i64; 2],
    width: usize,
    height: usize,
    cells: Vec<bool>,
    /// Edge between cell (x, y) and (x + 1, y).
    east: Vec<bool>,
    /// Edge between cell (x, y) and (x, y + 1).
    north: Vec<bool>,
}

impl Blocked {
    fn new(origin: [i64; 2], width: usize, height: usize) -> Self {
        Self {
            origin,
            width,
            height,
            cells: vec![false; width * height],
            east: vec![false; width * height],
            north: vec![false; width * height],
        }
    }

    fn index(&self, cell: [i64; 2]) -> Option<usize> {
        let (x, y) = (cell[0] - self.origin[0], cell[1] - self.origin[1]);
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| y as usize * self.width + x as usize)
    }

    fn mark(&mut self, cell: [i64; 2]) {
        if let Some(i) = self.index(cell) {
            self.cells[i] = true;
        }
    }
}

fn cell(v: f64, res: f64) -> i64 {
    (v / res).floor() as i64
}

/// A coordinate in cell units, snapped onto a cell edge when rounding put it a hair off.
fn units(v: f64, res: f64) -> f64 {
    let u = v / res;
    let r = u.round();
    if (u - r).abs() < 1e-9 * r.abs().max(1.0) {
        r
    } else {
        u
    }
}

/// Cells whose open interval `(k, k + 1)` meets the closed interval `[lo, hi]` (cell units).
fn open_cells(lo: f64, hi: f64) -> std::ops::RangeInclusive<i64> {
    lo.floor() as i64..=hi.ceil() as i64 - 1
}

/// Blocks every cell whose interior the segment enters, and every cell edge it runs along.
/// What remains free is connected only through gaps the segment leaves open, so a 4-connected
/// flood fill cannot cross it.
fn mark_segment(blocked: &mut Blocked, a: [f64; 2], b: [f64; 2], res: f64) {
    let (a, b) = (
        [units(a[0], res), units(a[1], res)],
        [units(b[0], res), units(b[1], res)],
    );
    let (a, b) = if a[0] <= b[0] { (a, b) } else { (b, a) };
    let (ymin, ymax) = (a[1].min(b[1]), a[1].max(b[1]));
    if a[0] == b[0] && a[0].fract() == 0.0 {
        // Along a vertical cell edge: block crossings between column x - 1 and x.
        let x = a[0] as i64;
        for row in open_cells(ymin, ymax) {
            if let Some(i) = blocked.index([x - 1, row]) {
                blocked.east[i] = true;
            }
        }
        return;
    }
    if a[1] == b[1] && a[1].fract() == 0.0 {
        let y = a[1] as i64;
        for col in open_cells(a[0], b[0]) {
            if let Some(i) = blocked.index([col, y - 1]) {
                blocked.north[i] = true;
            }
        }
        return;
    }
    let slope = if b[0] > a[0] {
        (b[1] - a[1]) / (b[0] - a[0])
    } else {
        0.0
    };
    for col in open_cells(a[0], b[0]) {
        let (y0, y1) = if b[0] > a[0] {
            let x0 = a[0].max(col as f64);
            let x1 = b[0].min((col + 1) as f64);
            (a[1] + slope * (x0 - a[0]), a[1] + slope * (x1 - a[0]))
        } else {
            (ymin, ymax)
        };
        for row in open_cells(y0.min(y1), y0.max(y1)) {
            blocked.mark([col, row]);
        }
    }
}

/// Blocks every cell that comes closer than `half_m` to the segment: the cells a wall of
/// thickness `2 * half_m` centred on it covers. A face lying on a cell edge (a wall 0.1 m thick
/// on a line of the 5 cm grid) blocks neither neighbour of that edge: the cell outside is all
/// floor, as for a wall of no thickness. Works in cell units, where cell edges are integers.
fn mark_capsule(blocked: &mut Blocked, a: [f64; 2], b: [f64; 2], half_m: f64, res: f64) {
    let (a, b) = (
        [units(a[0], res), units(a[1], res)],
        [units(b[0], res), units(b[1], res)],
    );
    let half = half_m / res;
    // Clamped to the grid so that no wall can mean an absurd loop.
    let (ox, oy) = (blocked.origin[0], blocked.origin[1]);
    let (ex, ey) = (ox + blocked.width as i64, oy + blocked.height as i64);
    let cols = ((a[0].min(b[0]) - half).floor() as i64).max(ox)
        ..=((a[0].max(b[0]) + half).ceil() as i64).min(ex);
    let rows = ((a[1].min(b[1]) - half).floor() as i64).max(oy)
        ..=((a[1].max(b[1]) + half).ceil() as i64).min(ey);
    for row in rows {
        for col in cols.clone() {
            let (x0, y0) = (col as f64, row as f64);
            let corners = [
                [x0, y0],
                [x0 + 1.0, y0],
                [x0 + 1.0, y0 + 1.0],
                [x0, y0 + 1.0],
            ];
            let d = if point_in_polygon(a, &corners) {
                0.0
            } else {
                (0..4)
                    .map(|k| segment_segment_distance(a, b, corners[k], corners[(k + 1) % 4]))
                    .fold(f64::INFINITY, f64::min)
            };
            if d < half - 1e-9 {
                blocked.mark([col, row]);
            }
        }
    }
}

fn mark_pixels(blocked: &mut Blocked, pixels: &PixelGrid, res: f64) {
    let integral = pixels.integral();
    let (pres, o) = (pixels.resolution_m, pixels.origin_m);
    let span = |lo: f64, hi: f64, origin: f64| {
        (
            ((lo - origin) / pres + PIXEL_EDGE_EPS).floor() as i64,
            ((hi - origin) / pres - PIXEL_EDGE_EPS).ceil() as i64 - 1,
        )
    };
    for y in 0..blocked.height {
        let j = blocked.origin[1] + y as i64;
        let (py0, py1) = span(j as f64 * res, (j + 1) as f64 * res, o[1]);
        for x in 0..blocked.width {
            let i = blocked.origin[0] + x as i64;
            let (px0, px1) = span(i as f64 * res, (i + 1) as f64 * res, o[0]);
            if integral.any_solid(px0, py0, px1, py1) {
                blocked.cells[y * blocked.width + x] = true;
            }
        }
    }
}

fn mark_disc(blocked: &mut Blocked, center: [f64; 2], radius: f64, res: f64) {
    // Clamped to the grid so that an absurd radius cannot mean an absurd loop.
    let (ox, oy) = (blocked.origin[0], blocked.origin[1]);
    let (ex, ey) = (ox + blocked.width as i64, oy + blocked.height as i64);
    let rows = cell(center[1] - radius, res).max(oy)..=cell(center[1] + radius, res).min(ey);
    for row in rows {
        let cols = cell(center[0] - radius, res).max(ox)..=cell(center[0] + radius, res).min(ex);
        for col in cols {
            let cx = (col as f64 + 0.5) * res;
            let cy = (row as f64 + 0.5) * res;
            if (cx - center[0]).hypot(cy - center[1]) < radius {
                blocked.mark([col, row]);
            }
        }
    }
}

/// Cell range covering the world, one spare cell on each side.
fn extent(world: &World) -> ([f64; 2], [f64; 2]) {
    if let Some(p) = &world.pixels {
        let max = [
            p.origin_m[0] + p.width as f64 * p.resolution_m,
            p.origin_m[1] + p.height as f64 * p.resolution_m,
        ];
        return (p.origin_m, max);
    }
    let s = [world.start.x, world.start.y];
    let (mut min, mut max) = (s, s);
    let half = world.wall_half_thickness_m();
    for p in world.walls.iter().flatten() {
        for k in 0..2 {
            min[k] = min[k].min(p[k] - half);
            max[k] = max[k].max(p[k] + half);
        }
    }
    (min, max)
}

pub(crate) fn truth_grid(world: &World, res: f64) -> Result<TruthGrid, String> {
    if !(res.is_finite() && res > 0.0) {
        return Err(format!("resolution must be positive, got {res}"));
    }
    let (min, max) = extent(world);
    if !(min.iter().chain(&max).all(|v| v.is_finite())) {
        return Err("world coordinates are not finite".to_owned());
    }
    // Sized in floating point first: with far-out coordinates the cell indices below would
    // saturate or wrap, and a wrapped size passed this check (walls at 1e18 m looped forever).
    let cells_f = ((max[0] - min[0]) / res + 3.0) * ((max[1] - min[1]) / res + 3.0);
    let span_ok = min
        .iter()
        .chain(&max)
        .all(|v| (v / res).abs() < (1u64 << 52) as f64);
    if !(span_ok && cells_f <= MAX_TRUTH_CELLS as f64) {
        return Err(format!(
            "a truth grid of {:.0} x {:.0} m at {res} m would be more than {MAX_TRUTH_CELLS} cells",
            max[0] - min[0],
            max[1] - min[1]
        ));
    }
    let origin = [cell(min[0], res) - 1, cell(min[1], res) - 1];
    let width = (cell(max[0], res) + 2 - origin[0]) as usize;
    let height = (cell(max[1], res) + 2 - origin[1]) as usize;
    if width.saturating_mul(height) > MAX_TRUTH_CELLS {
        return Err(format!(
            "a {width}x{height} truth grid at {res} m would be more than {MAX_TRUTH_CELLS} cells"
        ));
    }
    let mut blocked = Blocked::new(origin, width, height);
    match &world.pixels {
        Some(pixels) => mark_pixels(&mut blocked, pixels, res),
        None => {
            let half = world.wall_half_thickness_m();
            for w in &world.walls {
                mark_segment(&mut blocked, w[0], w[1], res);
                if half > 0.0 {
                    mark_capsule(&mut blocked, w[0], w[1], half, res);
                }
            }
        }
    }
    for o in &world.objects {
        mark_disc(&mut blocked, [o.x, o.y], o.radius, res);
    }
    Ok(flood(
        blocked,
        [cell(world.start.x, res), cell(world.start.y, res)],
        res,
    ))
}

fn flood(blocked: Blocked, start: [i64; 2], res: f64) -> TruthGrid {
    let w = blocked.width;
    let mut free = vec![false; blocked.cells.len()];
    let mut stack = Vec::new();
    if let Some(i) = blocked.index(start).filter(|&i| !blocked.cells[i]) {
        free[i] = true;
        stack.push(start);
    }
    while let Some(c @ [x, y]) = stack.pop() {
        let Some(here) = blocked.index(c) else {
            continue;
        };
        let moves = [
            ([x + 1, y], blocked.east[here]),
            ([x, y + 1], blocked.north[here]),
            (
                [x - 1, y],
                blocked.index([x - 1, y]).is_none_or(|i| blocked.east[i]),
            ),
            (
                [x, y - 1],
                blocked.index([x, y - 1]).is_none_or(|i| blocked.north[i]),
            ),
        ];
        for (n, edge_blocked) in moves {
            if edge_blocked {
                continue;
            }
            if let Some(i) = blocked.index(n) {
                if !blocked.cells[i] && !free[i] {
                    free[i] = true;
                    stack.push(n);
                }
            }
        }
    }
    TruthGrid {
        resolution_m: res,
        origin_cell: blocked.origin,
        width: w,
        height: blocked.height,
        free,
    }
}
