//! Exact grid traversal of a ray (Amanatides & Woo): every cell the segment passes through,
//! in order, starting with the cell of the origin.

use nalgebra::Point2;

use super::geometry::Cell;

/// Iterator over the cells a segment crosses, origin first, end cell last.
#[derive(Debug, Clone)]
pub struct RayCells {
    cell: Cell,
    end: Cell,
    step: [i64; 2],
    t_max: [f64; 2],
    t_delta: [f64; 2],
    remaining: usize,
    done: bool,
}

impl RayCells {
    pub fn new(from: Point2<f64>, to: Point2<f64>, resolution_m: f64) -> Self {
        let inv = 1.0 / resolution_m;
        let (fx, fy) = (from.x * inv, from.y * inv);
        let (tx, ty) = (to.x * inv, to.y * inv);
        let cell = [fx.floor() as i64, fy.floor() as i64];
        let end = [tx.floor() as i64, ty.floor() as i64];
        let (dx, dy) = (tx - fx, ty - fy);
        let axis = |d: f64, f: f64, c: i64| -> (i64, f64, f64) {
            if d > 0.0 {
                (1, ((c + 1) as f64 - f) / d, 1.0 / d)
            } else if d < 0.0 {
                (-1, (f - c as f64) / -d, -1.0 / d)
            } else {
                (0, f64::INFINITY, f64::INFINITY)
            }
        };
        let (sx, tmx, tdx) = axis(dx, fx, cell[0]);
        let (sy, tmy, tdy) = axis(dy, fy, cell[1]);
        let remaining = ((end[0] - cell[0]).abs() + (end[1] - cell[1]).abs()) as usize + 1;
        Self {
            cell,
            end,
            step: [sx, sy],
            t_max: [tmx, tmy],
            t_delta: [tdx, tdy],
            remaining,
            done: false,
        }
    }

    pub fn end_cell(&self) -> Cell {
        self.end
    }
}

impl Iterator for RayCells {
    type Item = Cell;

    fn next(&mut self) -> Option<Cell> {
        if self.done {
            return None;
        }
        let current = self.cell;
        // `remaining` bounds the walk even when floating point rounding would miss `end`.
        self.remaining = self.remaining.saturating_sub(1);
        if current == self.end || self.remaining == 0 {
            self.done = true;
            return Some(current);
        }
        if self.t_max[0] < self.t_max[1] {
            self.cell[0] += self.step[0];
            self.t_max[0] += self.t_delta[0];
        } else {
            self.cell[1] += self.step[1];
            self.t_max[1] += self.t_delta[1];
        }
        Some(current)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(a: (f64, f64), b: (f64, f64)) -> Vec<Cell> {
        RayCells::new(Point2::new(a.0, a.1), Point2::new(b.0, b.1), 1.0).collect()
    }

    #[test]
    fn horizontal_ray_visits_each_cell_once() {
        assert_eq!(cells((0.5, 0.5), (3.5, 0.5)), vec![[0, 0], [1, 0], [2, 0], [3, 0]]);
    }

    #[test]
    fn negative_direction_and_coordinates() {
        assert_eq!(cells((0.5, 0.5), (-1.5, 0.5)), vec![[0, 0], [-1, 0], [-2, 0]]);
    }

    #[test]
    fn diagonal_ray_is_four_connected_and_ends_at_end() {
        let c = cells((0.2, 0.3), (3.7, 2.9));
        assert_eq!(c.first(), Some(&[0, 0]));
        assert_eq!(c.last(), Some(&[3, 2]));
        for w in c.windows(2) {
            let d = (w[1][0] - w[0][0]).abs() + (w[1][1] - w[0][1]).abs();
            assert_eq!(d, 1, "cells {:?} -> {:?} not 4-adjacent", w[0], w[1]);
        }
    }

    #[test]
    fn zero_length_ray_is_its_cell() {
        assert_eq!(cells((2.5, 2.5), (2.6, 2.4)), vec![[2, 2]]);
    }
}
