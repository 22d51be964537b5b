//! The smoothed map a scan is matched against: how likely a beam ending at a point is,
//! `exp(-d² / 2σ²)` of its distance `d` to the nearest wall (0 beyond 3σ), over a window of
//! the map, at the grid's resolution or a coarser one.
//!
//! Walls are the points of `walls.rs` (where the beams ended inside each occupied cell, with
//! the wall's normal there), not the cells' centres: walls lie anywhere in a cell, and a field
//! peaking at centres pulled each match by up to half a cell (the map then crept: with exact
//! odometry the matcher alone made 0.12 m of error). Each cell of a level keeps the wall point
//! nearest its centre; a sample is the exact Gaussian of the distance across that point's
//! wall, so value and gradient peak on the wall itself, with no interpolation between
//! centres (whose maxima sit on centres too). Coarse levels give the optimiser a wide basin;
//! the fine level gives precision.

use nalgebra::Point2;

use super::walls::WallPoint;

/// One level of the smoothed map.
#[derive(Debug, Clone, Default)]
pub struct LikelihoodField {
    resolution_m: f64,
    /// This level's cell index of column 0, row 0.
    origin: [i64; 2],
    width: usize,
    height: usize,
    /// `1 / 2σ²`, the cut-off `(3σ)²`, and how far along a wall from its point a beam end
    /// still counts as on the wall (the spacing of wall points).
    inv_two_sigma2: f64,
    cutoff2_m2: f64,
    along_slack_m: f64,
    /// Per cell, the value at its centre (the coarse search's lookup).
    values: Vec<f32>,
    /// Per cell, the wall point nearest its centre (none within reach: `NO_WALL`) and its
    /// squared distance to the centre.
    nearest: Vec<u32>,
    nearest_d2: Vec<f32>,
    walls: Vec<WallPoint>,
}

/// A sample of the field: its value and gradient (per metre), and what the refinement's
/// point-to-wall residual needs: the offset from the wall whose length is the distance, and
/// the projector onto the directions that distance measures (`[xx, xy, yy]`; across the wall
/// only, where the point is beside it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub value: f64,
    pub gradient: [f64; 2],
    pub offset_m: [f64; 2],
    pub projector: [f64; 3],
}

/// Most cells a window may hold: far above what an indoor scan needs (a 100 m window at
/// 0.05 m), low enough to bound the memory a strange scan can make us allocate.
const MAX_WINDOW_CELLS: usize = 16_000_000;
const NO_WALL: u32 = u32::MAX;
const NONE: Sample = Sample {
    value: 0.0,
    gradient: [0.0, 0.0],
    offset_m: [0.0, 0.0],
    projector: [0.0, 0.0, 0.0],
};

impl LikelihoodField {
    /// Rebuilds the field over the world box `[min, max]` from `walls` (the map's wall points,
    /// spaced `wall_spacing_m`), with cells of `resolution_m` and smoothing `sigma_m`; the
    /// values at cell centres (`nearest`) only if `centre_values`. Buffers are kept between
    /// calls.
    #[allow(clippy::too_many_arguments)]
    pub fn rebuild(
        &mut self,
        centre_values: bool,
        walls: &[WallPoint],
        wall_spacing_m: f64,
        resolution_m: f64,
        sigma_m: f64,
        min: Point2<f64>,
        max: Point2<f64>,
    ) {
        self.resolution_m = resolution_m.max(1e-3);
        let res = self.resolution_m;
        let sigma = sigma_m.max(1e-3);
        self.inv_two_sigma2 = 1.0 / (2.0 * sigma * sigma);
        self.cutoff2_m2 = 9.0 * sigma * sigma;
        self.along_slack_m = wall_spacing_m.max(0.0);
        let lo = [(min.x / res).floor() as i64, (min.y / res).floor() as i64];
        let hi = [(max.x / res).floor() as i64, (max.y / res).floor() as i64];
        let width = (hi[0] - lo[0] + 1).max(0) as usize;
        let height = (hi[1] - lo[1] + 1).max(0) as usize;
        let (width, height) = if width.saturating_mul(height) > MAX_WINDOW_CELLS {
            (0, 0)
        } else {
            (width, height)
        };
        self.origin = lo;
        self.width = width;
        self.height = height;
        let cells = width * height;
        self.values.clear();
        self.values.resize(cells, 0.0);
        self.nearest.clear();
        self.nearest.resize(cells, NO_WALL);
        // Within reach of a cell: the wall points within 3σ of some point of it (a beam end
        // beside a wall is at most the slack along it from the wall's nearest point).
        let reach_m = 3.0 * sigma + 0.5 * res.max(self.along_slack_m);
        self.nearest_d2.clear();
        let reach2 = reach_m * reach_m;
        self.nearest_d2.resize(cells, reach2 as f32);
        self.walls.clear();
        if cells == 0 || walls.len() >= NO_WALL as usize {
            return;
        }
        self.walls.extend_from_slice(walls);
        // Each wall point claims the cells within reach whose centre it is nearest to.
        let radius = (reach_m / res).ceil() as i64;
        let (w, h) = (width as i64, height as i64);
        let inv_res = 1.0 / res;
        for (k, wall) in walls.iter().enumerate() {
            let p = wall.position;
            let (px, py) = (
                floor_i64(p[0] * inv_res) - lo[0],
                floor_i64(p[1] * inv_res) - lo[1],
            );
            if px < -radius || py < -radius || px > w - 1 + radius || py > h - 1 + radius {
                continue;
            }
            for y in (py - radius).max(0)..=(py + radius).min(h - 1) {
                let cy = (y + lo[1]) as f64 * res + 0.5 * res - p[1];
                let left2 = reach2 - cy * cy;
                if left2 <= 0.0 {
                    continue;
                }
                // Only the cells whose centre is within reach on this row (a disc, not the
                // square around it: a third fewer cells), with a cell of slack each side
                // (truncation for the ceiling: no library call in this loop).
                let half = ((left2.sqrt() * inv_res) as i64 + 2).min(radius);
                let (x0, x1) = ((px - half).max(0), (px + half).min(w - 1));
                if x0 > x1 {
                    continue;
                }
                let row = y as usize * width;
                let span = row + x0 as usize..=row + x1 as usize;
                let mut cx = (x0 + lo[0]) as f64 * res + 0.5 * res - p[0];
                let cy2 = cy * cy;
                for (best_d2, best) in self.nearest_d2[span.clone()]
                    .iter_mut()
                    .zip(&mut self.nearest[span])
                {
                    let d2 = (cx * cx + cy2) as f32;
                    if d2 < *best_d2 {
                        *best_d2 = d2;
                        *best = k as u32;
                    }
                    cx += res;
                }
            }
        }
        if !centre_values {
            return;
        }
        for slot in 0..cells {
            if self.nearest[slot] != NO_WALL {
                let (x, y) = ((slot % width) as i64, (slot / width) as i64);
                let centre = [
                    (x + lo[0]) as f64 * res + 0.5 * res,
                    (y + lo[1]) as f64 * res + 0.5 * res,
                ];
                self.values[slot] = self.evaluate(slot, centre[0], centre[1]).value as f32;
            }
        }
    }

    pub fn resolution_m(&self) -> f64 {
        self.resolution_m
    }

    /// The smoothing's variance σ².
    pub fn sigma2_m2(&self) -> f64 {
        0.5 / self.inv_two_sigma2.max(1e-12)
    }

    #[inline]
    fn slot(&self, x_m: f64, y_m: f64) -> Option<usize> {
        let [u, v] = self.to_cells(x_m, y_m);
        // Truncation is the floor for the non-negative; the negative are off the field.
        if !(u >= 0.0 && v >= 0.0) {
            return None;
        }
        let (x, y) = (u as usize, v as usize);
        (x < self.width && y < self.height).then(|| y * self.width + x)
    }

    /// The value at `(x, y)` from the wall point of cell `slot`: the Gaussian of the distance
    /// across the wall, plus whatever lies beyond the slack along it (the distance to the
    /// point where no normal is known).
    #[inline]
    fn evaluate(&self, slot: usize, x_m: f64, y_m: f64) -> Sample {
        let Some(wall) = self.walls.get(self.nearest[slot] as usize) else {
            return NONE;
        };
        let (dx, dy) = (x_m - wall.position[0], y_m - wall.position[1]);
        // The offset whose length is the distance, as a vector.
        let (ex, ey, projector) = match wall.normal {
            Some([nx, ny]) => {
                let across = nx * dx + ny * dy;
                let along = -ny * dx + nx * dy;
                let beyond = (along.abs() - self.along_slack_m).max(0.0) * along.signum();
                let projector = if beyond == 0.0 {
                    [nx * nx, nx * ny, ny * ny]
                } else {
                    [1.0, 0.0, 1.0]
                };
                (
                    across * nx - beyond * ny,
                    across * ny + beyond * nx,
                    projector,
                )
            }
            None => (dx, dy, [1.0, 0.0, 1.0]),
        };
        let d2 = ex * ex + ey * ey;
        if d2 >= self.cutoff2_m2 {
            return NONE;
        }
        let value = (-d2 * self.inv_two_sigma2).exp();
        let k = -2.0 * self.inv_two_sigma2 * value;
        Sample {
            value,
            gradient: [k * ex, k * ey],
            offset_m: [ex, ey],
            projector,
        }
    }

    /// The value at the centre of the cell holding `p`: the coarse search's lookup.
    #[inline]
    pub fn nearest(&self, x_m: f64, y_m: f64) -> f64 {
        self.slot(x_m, y_m).map_or(0.0, |i| self.values[i] as f64)
    }

    /// `(x, y)` in this level's cell units from its first column and row: cell `(i, j)`
    /// holds `[i, i + 1) x [j, j + 1)`. For [`nearest_in_cells`](Self::nearest_in_cells),
    /// which a search that visits many offsets of one point calls without a division.
    #[inline]
    pub fn to_cells(&self, x_m: f64, y_m: f64) -> [f64; 2] {
        [
            x_m / self.resolution_m - self.origin[0] as f64,
            y_m / self.resolution_m - self.origin[1] as f64,
        ]
    }

    /// [`nearest`](Self::nearest) at a point given in cell units ([`to_cells`](Self::to_cells)).
    #[inline]
    pub fn nearest_in_cells(&self, u: f64, v: f64) -> f64 {
        // Truncation is the floor for the non-negative; the negative are off the field (a
        // library `floor` call per lookup was a tenth of a log replay's time).
        if !(u >= 0.0 && v >= 0.0) {
            return 0.0;
        }
        let (x, y) = (u as usize, v as usize);
        if x < self.width && y < self.height {
            self.values[y * self.width + x] as f64
        } else {
            0.0
        }
    }

    /// The value at `p`, with its gradient.
    #[inline]
    pub fn sample(&self, x_m: f64, y_m: f64) -> Sample {
        self.slot(x_m, y_m)
            .map_or(NONE, |slot| self.evaluate(slot, x_m, y_m))
    }
}

/// `v.floor() as i64` without the library call (`floor` is one on x86-64 without SSE4.1).
#[inline]
fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    if (t as f64) > v {
        t - 1
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_field_peaks_on_the_wall_and_falls_off_across_it_only() {
        // A wall along x at y = 0.512 (off any cell centre), points 0.05 m apart, and a lone
        // point at (2, 2).
        let mut walls: Vec<WallPoint> = (0..20)
            .map(|i| WallPoint {
                position: [0.013 + 0.05 * i as f64, 0.512],
                normal: Some([0.0, 1.0]),
            })
            .collect();
        walls.push(WallPoint {
            position: [2.0, 2.0],
            normal: None,
        });
        let mut field = LikelihoodField::default();
        let (lo, hi) = (Point2::new(-0.5, -0.5), Point2::new(2.5, 2.5));
        field.rebuild(true, &walls, 0.05, 0.05, 0.05, lo, hi);
        // On the wall anywhere along it: 1, and no slope along it.
        for x in [0.2, 0.237, 0.26, 0.5] {
            let on = field.sample(x, 0.512);
            assert!((on.value - 1.0).abs() < 1e-9, "{x}: {on:?}");
            assert!(on.gradient[0].abs() < 1e-9);
        }
        // One sigma off it: exp(-1/2), the gradient pointing back to the wall.
        let off = field.sample(0.3, 0.562);
        assert!((off.value - (-0.5f64).exp()).abs() < 1e-9, "{off:?}");
        assert!(off.gradient[1] < 0.0 && off.gradient[0].abs() < 1e-9);
        // Past the wall's end the distance counts again.
        assert!(field.sample(1.1, 0.512).value < 0.5);
        // The lone point: a round peak.
        assert!((field.sample(2.0, 2.0).value - 1.0).abs() < 1e-9);
        assert!((field.sample(2.05, 2.0).value - (-0.5f64).exp()).abs() < 1e-9);
        assert_eq!(field.nearest(1.5, 1.0), 0.0);
        // A coarse level (0.1 m cells, sigma 0.1): the cell of (0.52, 0.52), centre y 0.55, is
        // 0.038 m across the wall.
        field.rebuild(true, &walls, 0.05, 0.1, 0.1, lo, hi);
        let expected = (-(0.038f64).powi(2) / (2.0 * 0.01)).exp();
        assert!((field.nearest(0.52, 0.52) - expected).abs() < 1e-6);
        assert!((field.sample(0.525, 0.512).value - 1.0).abs() < 1e-9);
    }
}
