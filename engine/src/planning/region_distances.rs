//! Path distances between the robot and every region of remaining work, from one Dijkstra
//! pass over the costmap's coarse copy (`coarse_grid.rs`). Each region stands for one
//! viewpoint: its passable cell nearest its centroid (or, for a region with none, the nearest
//! passable cell around it). All viewpoints grow at once over the blocks (a multi-source
//! Dijkstra, each block owned by the source that reaches it first), and where two owners
//! meet, the cheapest crossing is an edge between them. Shortest paths over that small graph
//! give each pair's distance. A pair whose shortest path crosses a third region's territory
//! is measured through that region's viewpoint, which a tour visits on the way anyway; that
//! overestimate is the price of one pass instead of one per region.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::Point2;

use crate::planning::coarse_grid::{CoarseGrid, NO_OWNER};
use crate::planning::costmap::{padded_index, Costmap};
use crate::planning::dijkstra_queue::Queues;

/// How far (in cells) a region without a passable cell looks for one around it: frontier
/// cells along a wall lie inside the inflation.
const ACCESS_REACH_CELLS: i64 = 8;

/// Distances between nodes: node 0 is the robot, node k + 1 the k-th region.
#[derive(Debug, Clone, Default)]
pub struct RegionDistances {
    nodes: usize,
    /// `nodes * nodes`, metres, infinite when not connected.
    distance_m: Vec<f32>,
    // Working memory, kept for the next computation.
    cost_m: Vec<f32>,
    owner: Vec<u32>,
    queue: Queues,
}

impl RegionDistances {
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Path distance between nodes `a` and `b` (0 the robot, k + 1 region k).
    pub fn between(&self, a: usize, b: usize) -> f64 {
        f64::from(self.distance_m[a * self.nodes + b])
    }

    /// Recomputes for the robot's cell `robot` and the regions' viewpoints (dense indices,
    /// see [`viewpoint`]; `None`: the region has no passable cell near it, and is unreachable),
    /// over the costmap's coarse copy ([`CoarseGrid`]): a tour's order needs distances to
    /// a block, not to a cell, and a block of 3 x 3 cells is a ninth of the work.
    /// `coarse` must be the copy of the costmap the indices are on, as rebuilt last.
    pub fn compute(&mut self, coarse: &CoarseGrid, robot: usize, viewpoints: &[Option<usize>]) {
        let factor = coarse.factors();
        self.nodes = viewpoints.len() + 1;
        let mut edges: Vec<(u32, u32, f32)> = Vec::new();
        let mut seeds: Vec<(usize, f32, u32)> = Vec::with_capacity(self.nodes);
        let mut first_in: std::collections::BTreeMap<usize, u32> = Default::default();
        let sources = std::iter::once(Some(robot)).chain(viewpoints.iter().copied());
        for (node, cell) in sources.enumerate() {
            let Some(p) = cell.and_then(|i| coarse.index_of(i)) else {
                continue;
            };
            let node = node as u32;
            if !factor[p].is_finite() {
                continue;
            }
            match first_in.entry(p) {
                std::collections::btree_map::Entry::Vacant(v) => {
                    v.insert(node);
                    seeds.push((p, 0.0, node));
                }
                // Two viewpoints in one block: the first keeps it, the second is joined to it.
                std::collections::btree_map::Entry::Occupied(o) => {
                    let first = *o.get();
                    edges.push((first.min(node), first.max(node), 0.0));
                }
            }
        }
        coarse.expand(
            &mut self.queue,
            &seeds,
            &mut self.cost_m,
            Some(&mut self.owner),
        );
        // Where two territories meet, with every cost final: the cheapest crossing per pair.
        for i in 0..factor.len() {
            let me = self.owner[i];
            if me == NO_OWNER {
                continue;
            }
            for (j, diagonal) in coarse.neighbours(i) {
                let other = self.owner[j];
                if other != me && other != NO_OWNER {
                    let d = self.cost_m[i] + coarse.step_cost(diagonal, i, j) + self.cost_m[j];
                    edges.push((me.min(other), me.max(other), d));
                }
            }
        }
        edges.sort_unstable_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)).then(a.2.total_cmp(&b.2)));
        edges.dedup_by(|later, first| (later.0, later.1) == (first.0, first.1));
        self.all_pairs(&edges);
    }

    /// Shortest paths over the owners' graph, from every node.
    fn all_pairs(&mut self, edges: &[(u32, u32, f32)]) {
        let n = self.nodes;
        let mut adjacency: Vec<Vec<(usize, f32)>> = vec![Vec::new(); n];
        for &(a, b, d) in edges {
            adjacency[a as usize].push((b as usize, d));
            adjacency[b as usize].push((a as usize, d));
        }
        self.distance_m.clear();
        self.distance_m.resize(n * n, f32::INFINITY);
        let mut heap = BinaryHeap::new();
        for s in 0..n {
            let row = &mut self.distance_m[s * n..(s + 1) * n];
            row[s] = 0.0;
            heap.push(Reverse((0u32, s as u32)));
            while let Some(Reverse((bits, u))) = heap.pop() {
                let (d, u) = (f32::from_bits(bits), u as usize);
                if d > row[u] {
                    continue;
                }
                for &(v, w) in &adjacency[u] {
                    let next = d + w;
                    if next < row[v] {
                        row[v] = next;
                        heap.push(Reverse((next.to_bits(), v as u32)));
                    }
                }
            }
        }
    }
}

/// The cell a region is reached at: its passable cell nearest its centroid, or, when it has
/// none (frontier cells along a wall lie inside the inflation), the passable cell nearest the
/// centroid within [`ACCESS_REACH_CELLS`] of the region. `None` when there is none.
pub fn viewpoint(costmap: &Costmap, cells: &[usize], centroid: Point2<f64>) -> Option<usize> {
    let g = costmap.geometry();
    let factor = costmap.padded_factors();
    let passable = |i: usize| factor[padded_index(i, g.width)].is_finite();
    let distance = |i: usize| (g.center_of(g.cell_at(i)) - centroid).norm_squared();
    let nearest = |found: &mut dyn Iterator<Item = usize>| {
        found.min_by(|&a, &b| distance(a).total_cmp(&distance(b)).then(a.cmp(&b)))
    };
    let own = nearest(
        &mut cells
            .iter()
            .copied()
            .filter(|&i| i < g.len() && passable(i)),
    );
    if own.is_some() {
        return own;
    }
    // A sample of the region is enough to find its surroundings; the cap bounds the work.
    let step = (cells.len() / 64).max(1);
    for reach in 1..=ACCESS_REACH_CELLS {
        let ring = cells.iter().step_by(step).flat_map(|&i| {
            let c = g.cell_at(i);
            (-reach..=reach).flat_map(move |dy| {
                (-reach..=reach)
                    .filter(move |dx| dx.abs() == reach || dy.abs() == reach)
                    .map(move |dx| [c[0] + dx, c[1] + dy])
            })
        });
        let found = nearest(&mut ring.filter_map(|c| g.index(c)).filter(|&i| passable(i)));
        if found.is_some() {
            return found;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planning::costmap::CostmapParams;
    use crate::testgrid::TestGrid;

    /// A U: two 1 m wide arms joined at the bottom, 10 cm cells, wall between the arms.
    fn u_shape() -> Costmap {
        let mut rows = vec!["#".repeat(32)];
        for _ in 0..40 {
            rows.push(format!(
                "#{}{}{}#",
                ".".repeat(10),
                "#".repeat(10),
                ".".repeat(10)
            ));
        }
        for _ in 0..10 {
            rows.push(format!("#{}#", ".".repeat(30)));
        }
        rows.push("#".repeat(32));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.1, &refs).to_occupancy();
        Costmap::build(&grid, CostmapParams::for_robot(0.2))
    }

    fn coarse(costmap: &Costmap) -> CoarseGrid {
        let mut coarse = CoarseGrid::default();
        coarse.rebuild(costmap);
        coarse
    }

    fn cell(costmap: &Costmap, x: f64, y: f64) -> usize {
        let g = costmap.geometry();
        g.index(g.cell_of(nalgebra::Point2::new(x, y)))
            .expect("inside")
    }

    #[test]
    fn distances_follow_the_path_around_the_wall_not_through_it() {
        let cm = u_shape();
        // Text rows run top to bottom; find the arms' tops by their free cells.
        let g = *cm.geometry();
        let top = g.origin_m()[1] + (g.height as f64 - 6.0) * 0.1;
        let left = cell(&cm, g.origin_m()[0] + 0.6, top);
        let right = cell(&cm, g.origin_m()[0] + 2.6, top);
        let mut d = RegionDistances::default();
        d.compute(&coarse(&cm), left, &[Some(right)]);
        let around = d.between(0, 1);
        // Straight line 2 m; around the wall about 11 m, weighted by the cost factors of a 1 m
        // wide arm.
        assert!(around > 8.0 && around < 20.0, "{around}");
        assert_eq!(d.between(1, 0), d.between(0, 1));
    }

    #[test]
    fn an_unreachable_region_is_infinitely_far_and_the_others_are_not() {
        // Two rooms 2 m apart behind solid wall.
        let mut rows = vec!["#".repeat(62)];
        for _ in 0..20 {
            rows.push(format!(
                "#{}{}{}#",
                ".".repeat(20),
                "#".repeat(20),
                ".".repeat(20)
            ));
        }
        rows.push("#".repeat(62));
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.1, &refs).to_occupancy();
        let cm = Costmap::build(&grid, CostmapParams::for_robot(0.2));
        let o = cm.geometry().origin_m();
        let robot = cell(&cm, o[0] + 0.6, o[1] + 1.0);
        let near = cell(&cm, o[0] + 1.6, o[1] + 1.0);
        let sealed = cell(&cm, o[0] + 5.0, o[1] + 1.0);
        let mut d = RegionDistances::default();
        d.compute(&coarse(&cm), robot, &[Some(near), Some(sealed), None]);
        assert!((d.between(0, 1) - 1.0).abs() < 0.3, "{}", d.between(0, 1));
        assert!(d.between(0, 2).is_infinite());
        assert!(d.between(1, 2).is_infinite());
        assert!(d.between(0, 3).is_infinite());
    }

    #[test]
    fn a_region_inside_the_inflation_is_reached_at_the_nearest_passable_cell() {
        let cm = u_shape();
        let g = *cm.geometry();
        let o = g.origin_m();
        // A frontier-like strip along the left wall, inside the inflation.
        let strip: Vec<usize> = (10..30)
            .map(|k| cell(&cm, o[0] + 0.15, o[1] + 0.1 * k as f64))
            .collect();
        let centroid = nalgebra::Point2::new(o[0] + 0.15, o[1] + 2.0);
        let at = viewpoint(&cm, &strip, centroid).expect("a passable cell near the strip");
        let p = g.center_of(g.cell_at(at));
        assert!((p - centroid).norm() < 0.6, "{p:?}");
        assert!(cm.padded_factors()[padded_index(at, g.width)].is_finite());
    }
}
