//! A planned path as world points, with arc length for the follower's progress.

use nalgebra::Point2;

use crate::map::geometry::{Cell, GridGeometry};

#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    points: Vec<Point2<f64>>,
    /// Arc length from the first point to each point.
    along_m: Vec<f64>,
}

impl Path {
    /// From the planner's cells (start first); the last point is replaced by the exact goal.
    pub fn from_cells(geometry: &GridGeometry, cells: &[Cell], goal: Point2<f64>) -> Self {
        let mut points: Vec<Point2<f64>> = cells.iter().map(|&c| geometry.center_of(c)).collect();
        match points.last_mut() {
            Some(last) => *last = goal,
            None => points.push(goal),
        }
        Self::from_points(points)
    }

    pub fn from_points(points: Vec<Point2<f64>>) -> Self {
        let mut along_m = Vec::with_capacity(points.len());
        let mut total = 0.0;
        for (i, p) in points.iter().enumerate() {
            if i > 0 {
                total += (p - points[i - 1]).norm();
            }
            along_m.push(total);
        }
        Self { points, along_m }
    }

    /// The same path with every point moved by `f` (the map moved under it).
    pub fn moved(&self, f: impl Fn(&Point2<f64>) -> Point2<f64>) -> Self {
        Self::from_points(self.points.iter().map(f).collect())
    }

    pub fn points(&self) -> &[Point2<f64>] {
        &self.points
    }

    pub fn length_m(&self) -> f64 {
        self.along_m.last().copied().unwrap_or(0.0)
    }

    pub fn goal(&self) -> Option<Point2<f64>> {
        self.points.last().copied()
    }

    /// Arc length of the point of the path closest to `p`, searching forward from arc length
    /// `from_m` within `window_m`, so that a path passing by itself is not short-cut.
    pub fn project(&self, p: Point2<f64>, from_m: f64, window_m: f64) -> f64 {
        let limit = from_m + window_m;
        let mut best_m = from_m.clamp(0.0, self.length_m());
        let mut best_d = (self.point_at(best_m) - p).norm_squared();
        for i in 1..self.points.len() {
            let (s0, s1) = (self.along_m[i - 1], self.along_m[i]);
            if s1 < from_m {
                continue;
            }
            if s0 > limit {
                break;
            }
            let (a, b) = (self.points[i - 1], self.points[i]);
            let ab = b - a;
            let len_sq = ab.norm_squared();
            let t = if len_sq > 0.0 {
                ((p - a).dot(&ab) / len_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let along = (s0 + t * (s1 - s0)).clamp(from_m, limit);
            let d = (self.point_at(along) - p).norm_squared();
            if d < best_d {
                best_d = d;
                best_m = along;
            }
        }
        best_m
    }

    /// Arc length left from arc length `at_m` to the end.
    pub fn remaining_m(&self, at_m: f64) -> f64 {
        (self.length_m() - at_m).max(0.0)
    }

    /// Index of the last path point at or before arc length `at_m`.
    pub fn index_at(&self, at_m: f64) -> usize {
        self.along_m
            .partition_point(|&s| s <= at_m)
            .saturating_sub(1)
    }

    /// The point at arc length `at_m` (clamped to the path).
    pub fn point_at(&self, at_m: f64) -> Point2<f64> {
        let Some(&first) = self.points.first() else {
            return Point2::origin();
        };
        if at_m <= 0.0 {
            return first;
        }
        let i = self.along_m.partition_point(|&s| s < at_m);
        if i >= self.points.len() {
            return self.points[self.points.len() - 1];
        }
        let (a, b) = (self.points[i - 1], self.points[i]);
        let seg = self.along_m[i] - self.along_m[i - 1];
        let t = if seg > 0.0 {
            (at_m - self.along_m[i - 1]) / seg
        } else {
            1.0
        };
        a + (b - a) * t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn l_path() -> Path {
        Path::from_points(vec![
            Point2::new(0.0, 0.0),
            Point2::new(1.0, 0.0),
            Point2::new(2.0, 0.0),
            Point2::new(2.0, 1.0),
        ])
    }

    #[test]
    fn arc_length_and_points_interpolate() {
        let p = l_path();
        assert_eq!(p.length_m(), 3.0);
        assert_eq!(p.remaining_m(1.0), 2.0);
        assert!((p.point_at(2.5) - Point2::new(2.0, 0.5)).norm() < 1e-12);
        assert_eq!(p.point_at(10.0), Point2::new(2.0, 1.0));
        assert_eq!(p.point_at(-1.0), Point2::new(0.0, 0.0));
        assert_eq!(p.index_at(1.5), 1);
        assert_eq!(p.index_at(3.0), 3);
    }

    #[test]
    fn projection_moves_forward_only_and_within_its_window() {
        let p = l_path();
        assert!((p.project(Point2::new(1.5, 0.2), 0.0, 10.0) - 1.5).abs() < 1e-12);
        assert!((p.project(Point2::new(2.3, 0.5), 0.0, 10.0) - 2.5).abs() < 1e-12);
        assert_eq!(p.project(Point2::new(0.0, 0.0), 2.0, 10.0), 2.0);
        assert_eq!(p.project(Point2::new(2.0, 1.0), 0.0, 1.5), 1.5);
    }

    #[test]
    fn goal_replaces_last_cell_centre() {
        let g = GridGeometry {
            resolution_m: 0.5,
            origin: [0, 0],
            width: 4,
            height: 4,
        };
        let p = Path::from_cells(&g, &[[0, 0], [1, 0]], Point2::new(0.6, 0.3));
        assert_eq!(
            p.points(),
            &[Point2::new(0.25, 0.25), Point2::new(0.6, 0.3)]
        );
    }
}
