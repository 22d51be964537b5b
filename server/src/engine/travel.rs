//! Travel distances from the robot to every reachable cell (paper, section 4: one Dijkstra
//! pass per decision, so the distance term of any candidate is a lookup), with the parents
//! that give the path to any of them.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use nalgebra::Point2;

use super::costmap::Costmap;
use super::geometry::{Cell, GridGeometry};

const NO_PARENT: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub struct TravelMap {
    geometry: GridGeometry,
    start: Option<usize>,
    /// Cost-weighted distance in metres from the start; infinite when unreachable.
    cost_m: Vec<f32>,
    parent: Vec<u32>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Entry {
    cost: f32,
    index: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Min-heap on cost; ties broken by index so the result is deterministic.
        other
            .cost
            .total_cmp(&self.cost)
            .then_with(|| other.index.cmp(&self.index))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl TravelMap {
    /// Dijkstra over the costmap from the cell containing `start`, 8-connected. Diagonal moves
    /// must not cut the corner of a blocked cell.
    pub fn compute(costmap: &Costmap, start: Point2<f64>) -> Self {
        let geometry = *costmap.geometry();
        let n = geometry.len();
        let mut cost_m = vec![f32::INFINITY; n];
        let mut parent = vec![NO_PARENT; n];
        let start_index = geometry.index(geometry.cell_of(start));
        let Some(s) = start_index else {
            return Self {
                geometry,
                start: None,
                cost_m,
                parent,
            };
        };
        let (w, h) = (geometry.width as i64, geometry.height as i64);
        let res = geometry.resolution_m;
        let mut heap = BinaryHeap::new();
        cost_m[s] = 0.0;
        heap.push(Entry {
            cost: 0.0,
            index: s as u32,
        });
        const STEPS: [(i64, i64, f64); 8] = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, std::f64::consts::SQRT_2),
            (1, -1, std::f64::consts::SQRT_2),
            (-1, 1, std::f64::consts::SQRT_2),
            (-1, -1, std::f64::consts::SQRT_2),
        ];
        while let Some(Entry { cost, index }) = heap.pop() {
            let i = index as usize;
            if cost > cost_m[i] {
                continue;
            }
            let (x, y) = ((i % geometry.width) as i64, (i / geometry.width) as i64);
            let here = costmap.cost_factor(i).min(costmap.params().tight_factor);
            for &(dx, dy, len) in &STEPS {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                let factor = costmap.cost_factor(j);
                if !factor.is_finite() {
                    continue;
                }
                if dx != 0 && dy != 0 {
                    let side_a = (y * w + nx) as usize;
                    let side_b = (ny * w + x) as usize;
                    if !costmap.cost_factor(side_a).is_finite()
                        || !costmap.cost_factor(side_b).is_finite()
                    {
                        continue;
                    }
                }
                let step = (len * res * 0.5 * (here + factor)) as f32;
                let next = cost + step;
                if next < cost_m[j] {
                    cost_m[j] = next;
                    parent[j] = index;
                    heap.push(Entry {
                        cost: next,
                        index: j as u32,
                    });
                }
            }
        }
        Self {
            geometry,
            start: Some(s),
            cost_m,
            parent,
        }
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Travel cost in metres to the cell containing `point`, if reachable.
    pub fn cost_to(&self, point: Point2<f64>) -> Option<f64> {
        let i = self.geometry.index(self.geometry.cell_of(point))?;
        let c = self.cost_m[i];
        c.is_finite().then_some(c as f64)
    }

    #[inline]
    pub fn cost_at(&self, index: usize) -> f32 {
        self.cost_m[index]
    }

    /// Cell path from the start to the cell containing `goal`, start first.
    pub fn path_to(&self, goal: Point2<f64>) -> Option<Vec<Cell>> {
        let start = self.start?;
        let mut i = self.geometry.index(self.geometry.cell_of(goal))?;
        if !self.cost_m[i].is_finite() {
            return None;
        }
        let mut cells = vec![self.geometry.cell_at(i)];
        while i != start {
            let p = self.parent[i];
            if p == NO_PARENT || cells.len() > self.geometry.len() {
                return None;
            }
            i = p as usize;
            cells.push(self.geometry.cell_at(i));
        }
        cells.reverse();
        Some(cells)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::costmap::CostmapParams;
    use crate::engine::testgrid::TestGrid;

    fn costmap(rows: &[&str]) -> Costmap {
        let grid = TestGrid::from_ascii(1.0, rows).to_occupancy();
        let params = CostmapParams {
            squeeze_radius_m: 0.5,
            squeeze_factor: 5.0,
            lethal_radius_m: 0.5,
            inflation_radius_m: 0.5,
            proximity_band_m: 0.0,
            proximity_weight: 0.0,
            tight_factor: 5.0,
        };
        Costmap::build(&grid, params)
    }

    #[test]
    fn distances_go_around_walls() {
        let cm = costmap(&[".....", ".###.", ".#...", ".#.#.", "....."]);
        let t = TravelMap::compute(&cm, Point2::new(2.5, 2.5));
        // From (2,2) to (0,2): around the wall, up and over or down and under.
        let d = t.cost_to(Point2::new(0.5, 2.5)).expect("reachable");
        assert!(d > 4.0, "went through a wall: {d}");
        let path = t.path_to(Point2::new(0.5, 2.5)).expect("path");
        assert_eq!(path.first(), Some(&[2, 2]));
        assert_eq!(path.last(), Some(&[0, 2]));
        for c in &path {
            let i = cm.geometry().index(*c).expect("inside");
            assert!(cm.cost_factor(i).is_finite(), "path through {c:?}");
        }
    }

    #[test]
    fn no_corner_cutting_and_unreachable_is_none() {
        let cm = costmap(&["..#..", "..#..", "#####", "....."]);
        let t = TravelMap::compute(&cm, Point2::new(0.5, 3.5));
        assert!(t.cost_to(Point2::new(4.5, 3.5)).is_none());
        assert!(t.path_to(Point2::new(4.5, 0.5)).is_none());
        assert!(
            (t.cost_to(Point2::new(1.5, 2.5)).expect("reachable") - std::f64::consts::SQRT_2).abs()
                < 1e-6
        );
    }

    #[test]
    fn start_outside_the_grid_reaches_nothing() {
        let cm = costmap(&["..."]);
        let t = TravelMap::compute(&cm, Point2::new(-5.0, 0.5));
        assert!(t.cost_to(Point2::new(0.5, 0.5)).is_none());
    }
}
