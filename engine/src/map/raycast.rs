//! Exact grid traversal of a ray (Amanatides & Woo): every cell the segment passes through,
//! in order, starting with the cell of the origin.

use nalgebra::Point2;

use crate::map::geometry::{Cell, GridGeometry};

/// Walks the cells of the segment `from -> to` that lie in `geometry`, in order, calling
/// `visit(dense_index, [column, row], is_last)`; stops when `visit` returns false, at the end
/// cell, or at the first cell outside the layer. The hot loop of scan integration and line of sight, so
/// it steps dense indices directly instead of going through world cells.
#[inline]
pub fn walk(
    geometry: &GridGeometry,
    from: Point2<f64>,
    to: Point2<f64>,
    mut visit: impl FnMut(usize, [i64; 2], bool) -> bool,
) {
    let inv = 1.0 / geometry.resolution_m;
    let (ox, oy) = (geometry.origin[0] as f64, geometry.origin[1] as f64);
    let (fx, fy) = (from.x * inv - ox, from.y * inv - oy);
    let (tx, ty) = (to.x * inv - ox, to.y * inv - oy);
    let (w, h) = (geometry.width as i64, geometry.height as i64);
    let (mut cx, mut cy) = (fx.floor() as i64, fy.floor() as i64);
    let (ex, ey) = (tx.floor() as i64, ty.floor() as i64);
    let (dx, dy) = (tx - fx, ty - fy);
    let (sx, mut t_max_x, t_dx) = axis(dx, fx, cx);
    let (sy, mut t_max_y, t_dy) = axis(dy, fy, cy);
    let mut remaining = (ex - cx).abs() + (ey - cy).abs();
    if cx < 0 || cy < 0 || cx >= w || cy >= h {
        return;
    }
    let mut index = (cy * w + cx) as usize;
    let (step_x, step_y) = (sx as isize, (sy * w) as isize);
    loop {
        let last = remaining <= 0;
        if !visit(index, [cx, cy], last) || last {
            return;
        }
        remaining -= 1;
        if t_max_x < t_max_y {
            cx += sx;
            if cx < 0 || cx >= w {
                return;
            }
            t_max_x += t_dx;
            index = index.wrapping_add_signed(step_x);
        } else {
            cy += sy;
            if cy < 0 || cy >= h {
                return;
            }
            t_max_y += t_dy;
            index = index.wrapping_add_signed(step_y);
        }
    }
}

/// Step direction, parameter of the first cell boundary, parameter between boundaries.
#[inline]
pub(super) fn axis(d: f64, f: f64, c: i64) -> (i64, f64, f64) {
    if d > 0.0 {
        (1, ((c + 1) as f64 - f) / d, 1.0 / d)
    } else if d < 0.0 {
        (-1, (f - c as f64) / -d, -1.0 / d)
    } else {
        (0, f64::INFINITY, f64::INFINITY)
    }
}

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
        assert_eq!(
            cells((0.5, 0.5), (3.5, 0.5)),
            vec![[0, 0], [1, 0], [2, 0], [3, 0]]
        );
    }

    #[test]
    fn negative_direction_and_coordinates() {
        assert_eq!(
            cells((0.5, 0.5), (-1.5, 0.5)),
            vec![[0, 0], [-1, 0], [-2, 0]]
        );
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
    fn walk_visits_the_same_cells_as_the_cell_iterator() {
        let g = GridGeometry {
            resolution_m: 0.5,
            origin: [-10, -10],
            width: 20,
            height: 20,
        };
        for &(a, b) in &[
            ((0.1, 0.2), (3.7, -2.9)),
            ((-4.9, 4.9), (4.9, -4.9)),
            ((1.0, 1.0), (1.0, -3.0)),
            ((0.3, 0.3), (0.4, 0.2)),
        ] {
            let (a, b) = (Point2::new(a.0, a.1), Point2::new(b.0, b.1));
            let expected: Vec<usize> = RayCells::new(a, b, 0.5)
                .map(|c| g.index(c).expect("inside"))
                .collect();
            let mut got = Vec::new();
            let mut last_flags = Vec::new();
            walk(&g, a, b, |i, _, last| {
                got.push(i);
                last_flags.push(last);
                true
            });
            assert_eq!(got, expected);
            assert_eq!(last_flags.iter().filter(|&&l| l).count(), 1);
            assert_eq!(last_flags.last(), Some(&true));
        }
    }

    #[test]
    fn walk_stops_at_the_layer_edge_and_when_told() {
        let g = GridGeometry {
            resolution_m: 1.0,
            origin: [0, 0],
            width: 4,
            height: 1,
        };
        let mut got = Vec::new();
        walk(
            &g,
            Point2::new(0.5, 0.5),
            Point2::new(10.5, 0.5),
            |i, local, _| {
                assert_eq!(local, [i as i64, 0]);
                got.push(i);
                true
            },
        );
        assert_eq!(got, vec![0, 1, 2, 3]);
        got.clear();
        walk(
            &g,
            Point2::new(0.5, 0.5),
            Point2::new(10.5, 0.5),
            |i, _, _| {
                got.push(i);
                i < 1
            },
        );
        assert_eq!(got, vec![0, 1]);
        let mut none = true;
        walk(
            &g,
            Point2::new(-3.0, 0.5),
            Point2::new(2.5, 0.5),
            |_, _, _| {
                none = false;
                true
            },
        );
        assert!(none, "a ray starting outside the layer visits nothing");
    }

    #[test]
    fn zero_length_ray_is_its_cell() {
        assert_eq!(cells((2.5, 2.5), (2.6, 2.4)), vec![[2, 2]]);
    }
}
