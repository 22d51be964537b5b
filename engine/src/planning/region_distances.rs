//! Path distances between the robot and every region of remaining work, from one Dijkstra
//! pass: all regions grow at once over the costmap (a multi-source Dijkstra, each cell
//! owned by the source that reaches it first), and where two owners meet, the cheapest
//! crossing is an edge between them. Shortest paths over that small graph give each pair's
//! distance. A pair whose shortest path crosses a third region's territory is measured
//! through that region's cells, which a tour visits on the way anyway; that overestimate is
//! the price of one pass instead of one per region.

use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};

use crate::planning::costmap::{padded_index, Costmap};

/// A cell's owner before any source reached it.
const NO_OWNER: u32 = 0x7fff_ffff;
/// Set in a slot's owner once the cell is settled.
const SETTLED: u32 = 0x8000_0000;

/// What the pass knows of one cell, together: a step reads and writes a neighbour's cost,
/// owner and settledness at once, and on a large map each separate array was a cache miss
/// of its own (this pass is memory-bound).
#[derive(Debug, Clone, Copy)]
struct Slot {
    cost_m: f32,
    /// The node that reached the cell first ([`NO_OWNER`] before), and [`SETTLED`].
    owner: u32,
}

const UNREACHED: Slot = Slot {
    cost_m: f32::INFINITY,
    owner: NO_OWNER,
};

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
    slots: Vec<Slot>,
    heap: BinaryHeap<Reverse<(u32, u32)>>,
}

impl RegionDistances {
    pub fn nodes(&self) -> usize {
        self.nodes
    }

    /// Path distance between nodes `a` and `b` (0 the robot, k + 1 region k).
    pub fn between(&self, a: usize, b: usize) -> f64 {
        f64::from(self.distance_m[a * self.nodes + b])
    }

    /// Recomputes for the robot's cell `robot` and the regions' cells (dense indices).
    pub fn compute(&mut self, costmap: &Costmap, robot: usize, regions: &[&[usize]]) {
        let g = *costmap.geometry();
        let factor = costmap.padded_factors();
        let pw = g.width + 2;
        self.nodes = regions.len() + 1;
        self.slots.clear();
        self.slots.resize(factor.len(), UNREACHED);
        self.heap.clear();
        let mut seed = |p: usize, node: u32, heap: &mut BinaryHeap<Reverse<(u32, u32)>>| {
            if factor[p].is_finite() && self.slots[p].owner == NO_OWNER {
                self.slots[p] = Slot {
                    cost_m: 0.0,
                    owner: node,
                };
                heap.push(Reverse((0, p as u32)));
            }
        };
        let mut heap = std::mem::take(&mut self.heap);
        if robot < g.len() {
            seed(padded_index(robot, g.width), 0, &mut heap);
        }
        for (k, cells) in regions.iter().enumerate() {
            let node = (k + 1) as u32;
            let before = heap.len();
            for &i in cells.iter().filter(|&&i| i < g.len()) {
                seed(padded_index(i, g.width), node, &mut heap);
            }
            if heap.len() == before {
                for p in access_cells(costmap, cells) {
                    seed(p, node, &mut heap);
                }
            }
        }
        let res = g.resolution_m;
        let tight = costmap.params().tight_factor;
        let mut edges: BTreeMap<(u32, u32), f32> = BTreeMap::new();
        while let Some(Reverse((bits, p))) = heap.pop() {
            let (cost, i) = (f32::from_bits(bits), p as usize);
            let slot = self.slots[i];
            if slot.owner & SETTLED != 0 || cost > slot.cost_m {
                continue;
            }
            self.slots[i].owner |= SETTLED;
            let me = slot.owner;
            let here = f64::from(factor[i]).min(tight);
            for (j, length) in neighbours(i, pw) {
                let f = factor[j];
                if !f.is_finite() || (length > 1.0 && !corner_free(factor, i, j, pw)) {
                    continue;
                }
                let step = (0.5 * length * res * (here + f64::from(f))) as f32;
                let there = self.slots[j];
                if there.owner & SETTLED != 0 {
                    let other = there.owner & !SETTLED;
                    if other != me {
                        let pair = (me.min(other), me.max(other));
                        let d = cost + step + there.cost_m;
                        let e = edges.entry(pair).or_insert(f32::INFINITY);
                        *e = e.min(d);
                    }
                    continue;
                }
                let next = cost + step;
                if next < there.cost_m {
                    self.slots[j] = Slot {
                        cost_m: next,
                        owner: me,
                    };
                    heap.push(Reverse((next.to_bits(), j as u32)));
                }
            }
        }
        self.heap = heap;
        self.all_pairs(&edges);
    }

    /// Shortest paths over the owners' graph, from every node.
    fn all_pairs(&mut self, edges: &BTreeMap<(u32, u32), f32>) {
        let n = self.nodes;
        let mut adjacency: Vec<Vec<(usize, f32)>> = vec![Vec::new(); n];
        for (&(a, b), &d) in edges {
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

/// The 8 neighbours of padded index `i` and their step lengths in cells. Grid cells are never
/// on the padding ring, so all of them are in the slice.
fn neighbours(i: usize, pw: usize) -> [(usize, f64); 8] {
    let d = std::f64::consts::SQRT_2;
    [
        (i + 1, 1.0),
        (i - 1, 1.0),
        (i + pw, 1.0),
        (i - pw, 1.0),
        (i + pw + 1, d),
        (i + pw - 1, d),
        (i - pw + 1, d),
        (i - pw - 1, d),
    ]
}

/// A diagonal step needs both cells beside it passable: no cutting corners.
fn corner_free(factor: &[f32], i: usize, j: usize, pw: usize) -> bool {
    let (xi, yi) = (i % pw, i / pw);
    let (xj, yj) = (j % pw, j / pw);
    factor[yi * pw + xj].is_finite() && factor[yj * pw + xi].is_finite()
}

/// Passable cells near a region that has none of its own (padded indices), nearest rings
/// first, at most one ring's worth past the first found.
fn access_cells(costmap: &Costmap, cells: &[usize]) -> Vec<usize> {
    let g = costmap.geometry();
    let factor = costmap.padded_factors();
    let mut found = Vec::new();
    // A sample of the region is enough to find its surroundings; the cap bounds the work.
    let step = (cells.len() / 64).max(1);
    for reach in 1..=ACCESS_REACH_CELLS {
        for &i in cells.iter().step_by(step) {
            let c = g.cell_at(i);
            for dy in -reach..=reach {
                for dx in -reach..=reach {
                    if dx.abs() != reach && dy.abs() != reach {
                        continue;
                    }
                    if let Some(j) = g.index([c[0] + dx, c[1] + dy]) {
                        let p = padded_index(j, g.width);
                        if factor[p].is_finite() {
                            found.push(p);
                        }
                    }
                }
            }
        }
        if !found.is_empty() {
            found.sort_unstable();
            found.dedup();
            return found;
        }
    }
    found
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
        d.compute(&cm, left, &[&[right][..]]);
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
        d.compute(&cm, robot, &[&[near][..], &[sealed][..]]);
        assert!((d.between(0, 1) - 1.0).abs() < 0.3, "{}", d.between(0, 1));
        assert!(d.between(0, 2).is_infinite());
        assert!(d.between(1, 2).is_infinite());
    }
}
