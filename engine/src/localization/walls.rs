//! The walls a scan is matched against, as points: per occupied cell of the grid, where the
//! beams ended in it (`OccupancyGrid::hit_point_at_index`) and, where the occupied cells
//! around it line up, the wall's normal there.
//!
//! The normal lets the field measure a beam end's distance across the wall only: measured to
//! the nearest wall point, a straight wall is a row of bumps one cell apart, which gives the
//! optimiser information along the wall that the wall does not hold (a featureless corridor
//! looked well constrained along its axis, and every match was pulled toward the bumps).

use nalgebra::{Matrix2, Point2};

use super::quality::eigen_2x2;
use crate::map::grid::{Occupancy, OccupancyGrid};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallPoint {
    pub position: [f64; 2],
    /// Unit normal of the wall through the point, `None` at corners, ends and lone cells.
    pub normal: Option<[f64; 2]>,
}

/// Cells on each side of a cell whose points give its wall direction (a 5 x 5 block, 0.25 m
/// at 0.05 m: straight enough for a wall, short enough for a corner to spoil few points).
const NEIGHBOURHOOD_CELLS: i64 = 2;
/// Fewest points that make a direction.
const MIN_NEIGHBOURS: usize = 3;
/// Largest ratio of the spread across to the spread along (variances) that still is a line.
const MAX_FLATNESS: f64 = 0.05;

/// The wall points of the occupied cells of `grid` within the world box `[min, max]`.
pub fn gather(grid: &OccupancyGrid, min: Point2<f64>, max: Point2<f64>, out: &mut Vec<WallPoint>) {
    out.clear();
    let g = *grid.geometry();
    if g.is_empty() {
        return;
    }
    let (lo, hi) = (g.cell_of(min), g.cell_of(max));
    let (x0, y0) = (lo[0].max(g.origin[0]), lo[1].max(g.origin[1]));
    let (x1, y1) = (
        hi[0].min(g.origin[0] + g.width as i64 - 1),
        hi[1].min(g.origin[1] + g.height as i64 - 1),
    );
    if x0 > x1 || y0 > y1 {
        return;
    }
    let log_odds = grid.log_odds();
    let occupied_index = |x: i64, y: i64| -> Option<usize> {
        if x < g.origin[0] || y < g.origin[1] {
            return None;
        }
        let (cx, cy) = ((x - g.origin[0]) as usize, (y - g.origin[1]) as usize);
        if cx >= g.width || cy >= g.height {
            return None;
        }
        let index = cy * g.width + cx;
        (grid.classify(log_odds[index]) == Occupancy::Occupied).then_some(index)
    };
    let n = NEIGHBOURHOOD_CELLS;
    for y in y0..=y1 {
        for x in x0..=x1 {
            let Some(index) = occupied_index(x, y) else {
                continue;
            };
            let p = grid.hit_point_at_index(index);
            // Scatter of the neighbours' points about this one's.
            let (mut count, mut sx, mut sy) = (0usize, 0.0, 0.0);
            let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
            for ny in y - n..=y + n {
                for nx in x - n..=x + n {
                    if let Some(i) = occupied_index(nx, ny) {
                        let q = grid.hit_point_at_index(i);
                        let (dx, dy) = (q.x - p.x, q.y - p.y);
                        count += 1;
                        sx += dx;
                        sy += dy;
                        sxx += dx * dx;
                        sxy += dx * dy;
                        syy += dy * dy;
                    }
                }
            }
            let normal = (count >= MIN_NEIGHBOURS)
                .then(|| {
                    let k = count as f64;
                    let (mx, my) = (sx / k, sy / k);
                    let scatter = Matrix2::new(
                        sxx / k - mx * mx,
                        sxy / k - mx * my,
                        sxy / k - mx * my,
                        syy / k - my * my,
                    );
                    let (along, across, direction) = eigen_2x2(&scatter);
                    (along > 0.0 && across <= MAX_FLATNESS * along)
                        .then_some([-direction[1], direction[0]])
                })
                .flatten();
            out.push(WallPoint {
                position: [p.x, p.y],
                normal,
            });
        }
    }
}
