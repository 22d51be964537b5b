//! Travel distances from the robot to every reachable cell (paper, section 4: one Dijkstra
//! pass per decision, so the distance term of any candidate is a lookup), with the parents
//! that give the path to any of them.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use nalgebra::Point2;

use crate::map::geometry::{Cell, GridGeometry};
use crate::planning::bucket_queue::BucketQueue;
use crate::planning::costmap::{padded_index, Costmap, Traversal};
use crate::planning::dijkstra_queue::{key, Buckets, DijkstraQueue, Heap};

const NO_PARENT: u32 = u32::MAX;

#[derive(Debug, Clone)]
pub struct TravelMap {
    geometry: GridGeometry,
    /// Start cell, in the padded layout.
    start: Option<usize>,
    /// Cost-weighted distance in metres from the start; infinite when unreachable. In the
    /// padded layout of [`Costmap::padded_factors`], as are the parents.
    cost_m: Vec<f32>,
    parent: Vec<u32>,
    /// Every cell this cheap or cheaper has its final cost, and the others are unreached;
    /// infinite after a whole pass (see [`TravelMap::recompute_within`] and
    /// [`TravelMap::recompute_to`]).
    complete_to_m: f32,
    /// The queues' memory, kept for the next computation.
    buckets: BucketQueue,
    heap: BinaryHeap<Reverse<u64>>,
}

impl Default for TravelMap {
    fn default() -> Self {
        Self::new()
    }
}

impl TravelMap {
    /// Dijkstra over the costmap from the cell containing `start`, 8-connected. Diagonal moves
    /// must not cut the corner of a blocked cell.
    pub fn compute(costmap: &Costmap, start: Point2<f64>) -> Self {
        let mut travel = Self::new();
        travel.recompute(costmap, start);
        travel
    }

    /// Reaches nothing until [`TravelMap::recompute`]d; its buffers are then reused.
    pub fn new() -> Self {
        Self {
            geometry: GridGeometry::EMPTY,
            start: None,
            cost_m: Vec::new(),
            parent: Vec::new(),
            complete_to_m: f32::INFINITY,
            buckets: BucketQueue::default(),
            heap: BinaryHeap::new(),
        }
    }

    /// [`TravelMap::compute`] into this map's buffers.
    pub fn recompute(&mut self, costmap: &Costmap, start: Point2<f64>) {
        self.compute_into(costmap, start, None, f32::INFINITY);
    }

    /// [`TravelMap::recompute`], but only as far as `limit_m`: the cells that cost at most
    /// that have the whole map's costs and paths, the others are unreached (see
    /// [`TravelMap::is_complete`]). A decision that looks near first needs nothing more.
    pub fn recompute_within(&mut self, costmap: &Costmap, start: Point2<f64>, limit_m: f32) {
        self.compute_into(costmap, start, None, limit_m);
    }

    /// Whether the last pass reached everything reachable: an unreached cell is unreachable.
    pub fn is_complete(&self) -> bool {
        self.complete_to_m == f32::INFINITY
    }

    /// How far the last pass's costs are complete (see [`TravelMap::recompute_within`]).
    pub fn complete_to_m(&self) -> f32 {
        self.complete_to_m
    }

    /// [`TravelMap::recompute`], but only as far as `goal`: its cost and [`TravelMap::path_to`]
    /// it are those of the whole map (every cell on the way is settled before it), other cells
    /// may be unreached. A replan needs nothing more.
    pub fn recompute_to(&mut self, costmap: &Costmap, start: Point2<f64>, goal: Point2<f64>) {
        self.compute_into(costmap, start, Some(goal), f32::INFINITY);
    }

    fn compute_into(
        &mut self,
        costmap: &Costmap,
        start: Point2<f64>,
        goal: Option<Point2<f64>>,
        limit_m: f32,
    ) {
        self.geometry = *costmap.geometry();
        self.complete_to_m = f32::INFINITY;
        self.start = self.padded_index_of(start);
        let goal = goal.and_then(|g| self.padded_index_of(g));
        let Some(s) = self.start else {
            self.reset(costmap.padded_factors().len());
            return;
        };
        let res = self.geometry.resolution_m;
        let tight = costmap.params().tight_factor;
        let space = Space {
            factor: costmap.padded_factors(),
            stride: self.geometry.width + 2,
            tight,
            // A step costs its length times the mean of its two cells' factors; these are
            // `length * resolution * 0.5`, multiplied in that order as they always were.
            straight: res * 0.5,
            diagonal: std::f64::consts::SQRT_2 * res * 0.5,
            start: s,
            goal,
            limit_m,
        };
        // Bounds on a step's cost; the start cell's own factor counts at most `tight`.
        let (least, most) = costmap.factor_range();
        let min_step = (space.straight * (least.min(tight) + least)) as f32;
        let max_step = (space.diagonal * (most.max(tight) + most)) as f32;
        self.reset(space.factor.len());
        if self
            .buckets
            .start(f64::from(min_step), f64::from(max_step), s as u32)
        {
            let mut queue = Buckets(&mut self.buckets);
            match expand(&space, &mut queue, &mut self.cost_m, &mut self.parent, true) {
                Expanded::Refused => self.reset(space.factor.len()),
                done => return self.finish(done),
            }
        }
        let mut queue = Heap(&mut self.heap);
        queue.0.clear();
        queue.0.push(Reverse(key(0.0, s)));
        let done = expand(
            &space,
            &mut queue,
            &mut self.cost_m,
            &mut self.parent,
            false,
        );
        self.finish(done);
    }

    /// Records how far a pass settled the costs: a cell that cost more has a tentative cost,
    /// which no lookup reads.
    fn finish(&mut self, done: Expanded) {
        if let Expanded::Settled(cost) = done {
            self.complete_to_m = cost;
        }
    }

    /// `cost` if it is final, else infinite.
    #[inline]
    fn settled(&self, cost: f32) -> f32 {
        if cost <= self.complete_to_m {
            cost
        } else {
            f32::INFINITY
        }
    }

    fn reset(&mut self, len: usize) {
        self.cost_m.clear();
        self.cost_m.resize(len, f32::INFINITY);
        self.parent.clear();
        self.parent.resize(len, NO_PARENT);
    }

    /// Index in the padded layout of the grid cell containing `point`, if there is one.
    fn padded_index_of(&self, point: Point2<f64>) -> Option<usize> {
        let g = &self.geometry;
        let i = g.index(g.cell_of(point))?;
        Some(padded_index(i, g.width))
    }

    /// The grid cell at padded index `p`.
    fn cell_at_padded(&self, p: usize) -> Cell {
        let pw = self.geometry.width + 2;
        [
            self.geometry.origin[0] + (p % pw) as i64 - 1,
            self.geometry.origin[1] + (p / pw) as i64 - 1,
        ]
    }

    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    /// Travel cost in metres to the cell containing `point`, if reachable.
    pub fn cost_to(&self, point: Point2<f64>) -> Option<f64> {
        let c = self.settled(self.cost_m[self.padded_index_of(point)?]);
        c.is_finite().then_some(c as f64)
    }

    /// Travel cost in metres to the cell of dense index `index`; infinite when unreachable.
    #[inline]
    pub fn cost_at(&self, index: usize) -> f32 {
        self.settled(self.cost_m[padded_index(index, self.geometry.width)])
    }

    /// The costs of the grid's row `y`, west to east, infinite where not reached.
    pub fn row_costs(&self, y: usize) -> impl Iterator<Item = f32> + '_ {
        let w = self.geometry.width;
        let start = (y + 1) * (w + 2) + 1;
        let row = self.cost_m.get(start..start + w).unwrap_or(&[]);
        row.iter().map(|&c| self.settled(c))
    }

    /// The share of the cells the costmap lets the robot stand on that this pass reached
    /// (1 on an empty map). Far under 1 the robot is shut in by its own map: a doorway it
    /// came through has closed in it.
    pub fn reached_share(&self, costmap: &Costmap) -> f64 {
        let g = *costmap.geometry();
        if g != self.geometry {
            return 1.0;
        }
        let (mut passable, mut reached) = (0usize, 0usize);
        for i in 0..g.len() {
            if costmap.traversal(i) != Traversal::Blocked {
                passable += 1;
                reached += usize::from(self.cost_at(i).is_finite());
            }
        }
        if passable == 0 {
            1.0
        } else {
            reached as f64 / passable as f64
        }
    }

    /// Cell path from the start to the cell containing `goal`, start first.
    pub fn path_to(&self, goal: Point2<f64>) -> Option<Vec<Cell>> {
        let start = self.start?;
        let mut i = self.padded_index_of(goal)?;
        if !self.settled(self.cost_m[i]).is_finite() {
            return None;
        }
        let mut cells = vec![self.cell_at_padded(i)];
        while i != start {
            let p = self.parent[i];
            if p == NO_PARENT || cells.len() > self.geometry.len() {
                return None;
            }
            i = p as usize;
            cells.push(self.cell_at_padded(i));
        }
        cells.reverse();
        Some(cells)
    }
}

/// What Dijkstra expands over: padded cost factors (see [`Costmap::padded_factors`]).
struct Space<'a> {
    factor: &'a [f32],
    stride: usize,
    tight: f64,
    straight: f64,
    diagonal: f64,
    start: usize,
    /// Stop once this cell is settled.
    goal: Option<usize>,
    /// Stop once every cell this cheap is settled.
    limit_m: f32,
}

/// How a pass ended.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Expanded {
    /// Every reachable cell is settled.
    Done,
    /// Every cell up to this cost is settled, the others may not be: the goal was, or a pop
    /// went past the limit. With either queue, a pop comes after every cell cheaper than it
    /// (a bucket's cells all have their final costs), and a cell as cheap as the goal has
    /// all of its way there settled.
    Settled(f32),
    /// The queue refused an entry; the maps are half done.
    Refused,
}

/// Dijkstra from `space.start` (already in `queue` at cost 0), until the queue is empty,
/// `space.goal` is settled or a pop costs more than `space.limit_m`.
///
/// The result must not depend on the queue. The costs do not: each is the cheapest over all
/// paths, float rounding included (rounded addition is monotone). A parent does: of the
/// neighbours giving a cell its cost, the exact order of (cost, index) makes the first one
/// popped its parent, which is the one with the lowest (cost, index). With `ties` set, a tie
/// goes to that neighbour explicitly, so a queue that pops in another order within equal
/// costs' reach gives the same parents. Without it, a cell keeps the first parent found, as
/// with an exact queue, whatever the steps cost.
fn expand<Q: DijkstraQueue>(
    space: &Space<'_>,
    queue: &mut Q,
    cost_m: &mut [f32],
    parent: &mut [u32],
    ties: bool,
) -> Expanded {
    let factor = space.factor;
    let pw = space.stride;
    let (straight, diagonal) = (space.straight, space.diagonal);
    let half_length = [
        straight, straight, straight, straight, diagonal, diagonal, diagonal, diagonal,
    ];
    cost_m[space.start] = 0.0;
    while let Some((cost, i)) = queue.pop() {
        if cost > cost_m[i] {
            continue;
        }
        if space.goal == Some(i) && cost < queue.settles_below() {
            return Expanded::Settled(cost);
        }
        if cost > space.limit_m {
            return Expanded::Settled(space.limit_m);
        }
        let here = f64::from(factor[i]).min(space.tight);
        // Grid cells are never on the padding ring, so all 8 neighbours are in the slice.
        let (east, west, north, south) = (i + 1, i - 1, i + pw, i - pw);
        let (fe, fw, fn_, fs) = (factor[east], factor[west], factor[north], factor[south]);
        // A diagonal move needs both cells beside it free: no cutting corners.
        let corner = |a: f32, b: f32, j: usize| {
            if a.is_finite() && b.is_finite() {
                factor[j]
            } else {
                f32::INFINITY
            }
        };
        let neighbours = [
            east,
            west,
            north,
            south,
            north + 1,
            south + 1,
            north - 1,
            south - 1,
        ];
        let factors = [
            fe,
            fw,
            fn_,
            fs,
            corner(fe, fn_, north + 1),
            corner(fe, fs, south + 1),
            corner(fw, fn_, north - 1),
            corner(fw, fs, south - 1),
        ];
        // First which neighbours get cheaper, as a mask, then those: whether one does is a
        // coin toss that a branch per neighbour would mispredict half the time.
        let mut cheaper = 0u32;
        let mut costs = [0.0f32; 8];
        for k in 0..8 {
            let j = neighbours[k];
            // Infinite when the neighbour is blocked: never cheaper.
            let next = cost + (half_length[k] * (here + f64::from(factors[k]))) as f32;
            let known = cost_m[j];
            costs[k] = next;
            cheaper |= u32::from(next < known) << k;
            if ties && next == known && known.is_finite() && j != space.start {
                let p = parent[j] as usize;
                if key(cost, i) < key(cost_m[p], p) {
                    parent[j] = i as u32;
                }
            }
        }
        while cheaper != 0 {
            let k = cheaper.trailing_zeros() as usize;
            cheaper &= cheaper - 1;
            let j = neighbours[k];
            cost_m[j] = costs[k];
            parent[j] = i as u32;
            if !queue.push(costs[k], j) {
                return Expanded::Refused;
            }
        }
    }
    Expanded::Done
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::grid::OccupancyGrid;
    use crate::planning::costmap::CostmapParams;
    use crate::testgrid::TestGrid;

    fn costmap(rows: &[&str]) -> Costmap {
        let grid = TestGrid::from_ascii(1.0, rows).to_occupancy();
        let params = CostmapParams {
            squeeze_radius_m: 0.5,
            trodden_radius_m: 0.5,
            squeeze_factor: 5.0,
            trodden_depth_weight: 0.0,
            lethal_radius_m: 0.5,
            inflation_radius_m: 0.5,
            proximity_band_m: 0.0,
            proximity_weight: 0.0,
            tight_factor: 5.0,
        };
        Costmap::build(&grid, params)
    }

    #[test]
    fn a_robot_behind_a_closed_door_reaches_only_its_room() {
        let rooms = [
            ".....#..........",
            ".....#..........",
            ".....#..........",
            ".....#..........",
        ];
        let cm = costmap(&rooms);
        let shut = TravelMap::compute(&cm, Point2::new(1.5, 1.5));
        let share = shut.reached_share(&cm);
        assert!((share - 5.0 / 15.0).abs() < 1e-9, "{share}");
        let open = [
            ".....#..........",
            ".....#..........",
            "................",
            ".....#..........",
        ];
        let cm = costmap(&open);
        assert!(
            (TravelMap::compute(&cm, Point2::new(1.5, 1.5)).reached_share(&cm) - 1.0).abs() < 1e-9
        );
    }

    /// A maze of 1 m cells: rooms and walls enough that costs and paths have many ties.
    fn maze() -> Costmap {
        costmap(&[
            "..........#.........",
            ".######.#.#.######..",
            ".#......#...#.......",
            ".#.######.###.####.#",
            "...#......#......#..",
            "##.#.####.#.####.#..",
            "...#....#...#....#..",
            ".#####..#####..####.",
            "....................",
        ])
    }

    #[test]
    fn a_pass_within_a_limit_has_the_whole_maps_costs_and_paths_up_to_it_and_none_past_it() {
        let cm = maze();
        let start = Point2::new(0.5, 0.5);
        let whole = TravelMap::compute(&cm, start);
        assert!(whole.is_complete());
        let g = *cm.geometry();
        for limit in [0.0f32, 3.0, 7.5, 12.0, 1e6] {
            let mut near = TravelMap::new();
            near.recompute_within(&cm, start, limit);
            assert_eq!(near.is_complete(), limit > 100.0);
            let (mut inside, mut outside) = (0, 0);
            for i in 0..g.len() {
                let all = whole.cost_at(i);
                if all <= limit {
                    inside += 1;
                    assert_eq!(near.cost_at(i), all, "cell {i}, limit {limit}");
                    let p = g.center_of(g.cell_at(i));
                    assert_eq!(near.path_to(p), whole.path_to(p), "cell {i}");
                } else {
                    outside += usize::from(all.is_finite());
                    assert!(near.cost_at(i).is_infinite(), "cell {i}, limit {limit}");
                    assert_eq!(near.path_to(g.center_of(g.cell_at(i))), None);
                }
            }
            assert!(inside > 0);
            assert!(
                limit > 100.0 || outside > 0,
                "the maze is longer than {limit} m"
            );
        }
    }

    #[test]
    fn a_pass_to_a_goal_reads_no_cost_it_did_not_settle() {
        let cm = maze();
        let (start, goal) = (Point2::new(0.5, 0.5), Point2::new(2.5, 4.5));
        let whole = TravelMap::compute(&cm, start);
        let mut to_goal = TravelMap::new();
        to_goal.recompute_to(&cm, start, goal);
        let d = to_goal.cost_to(goal).expect("reachable");
        assert_eq!(Some(d), whole.cost_to(goal));
        assert_eq!(to_goal.path_to(goal), whole.path_to(goal));
        assert!(!to_goal.is_complete());
        let g = *cm.geometry();
        for i in 0..g.len() {
            let c = to_goal.cost_at(i);
            assert!(c.is_infinite() || c == whole.cost_at(i), "cell {i}");
            assert!(c.is_infinite() || f64::from(c) <= d);
        }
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

    /// The planner as first written: a binary heap over (cost, index), first parent kept.
    fn reference(cm: &Costmap, start: Point2<f64>) -> (Vec<f32>, Vec<u32>) {
        let g = *cm.geometry();
        let (w, h) = (g.width as i64, g.height as i64);
        let mut cost = vec![f32::INFINITY; g.len()];
        let mut parent = vec![NO_PARENT; g.len()];
        let Some(s) = g.index(g.cell_of(start)) else {
            return (cost, parent);
        };
        let mut heap = BinaryHeap::new();
        cost[s] = 0.0;
        heap.push(Reverse(key(0.0, s)));
        let steps = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, std::f64::consts::SQRT_2),
            (1, -1, std::f64::consts::SQRT_2),
            (-1, 1, std::f64::consts::SQRT_2),
            (-1, -1, std::f64::consts::SQRT_2),
        ];
        while let Some(Reverse(k)) = heap.pop() {
            let (c, i) = (f32::from_bits((k >> 32) as u32), (k & 0xffff_ffff) as usize);
            if c > cost[i] {
                continue;
            }
            let (x, y) = ((i % g.width) as i64, (i / g.width) as i64);
            let here = cm.cost_factor(i).min(cm.params().tight_factor);
            for &(dx, dy, len) in &steps {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let j = (ny * w + nx) as usize;
                let f = cm.cost_factor(j);
                let side = |a: i64, b: i64| cm.cost_factor((b * w + a) as usize).is_finite();
                if !f.is_finite() || (dx != 0 && dy != 0 && !(side(nx, y) && side(x, ny))) {
                    continue;
                }
                let next = c + (len * g.resolution_m * 0.5 * (here + f)) as f32;
                if next < cost[j] {
                    cost[j] = next;
                    parent[j] = i as u32;
                    heap.push(Reverse(key(next, j)));
                }
            }
        }
        (cost, parent)
    }

    /// Random walls and unknown cells at 5 cm, with the default robot's costmap.
    fn random_map(seed: u64, params: CostmapParams) -> (OccupancyGrid, Costmap) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let rows: Vec<String> = (0..70)
            .map(|_| {
                (0..90)
                    .map(|_| match rng.random_range(0..100) {
                        0..3 => '#',
                        3..5 => '?',
                        _ => '.',
                    })
                    .collect()
            })
            .collect();
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let costmap = Costmap::build(&grid, params);
        (grid, costmap)
    }

    #[test]
    fn costs_and_paths_are_those_of_a_binary_heap_dijkstra() {
        let robot = CostmapParams::for_robot(0.05);
        // Steps all cost the same: no bucket width fits, the heap is used.
        let flat = CostmapParams {
            squeeze_factor: 0.0,
            ..robot
        };
        for (seed, params) in [(1, robot), (2, robot), (3, flat)] {
            let (grid, mut cm) = random_map(seed, params);
            let start = Point2::new(2.2, 1.7);
            cm.open_escape(&grid, start, 0.05, 0.1);
            let t = TravelMap::compute(&cm, start);
            let (cost, parent) = reference(&cm, start);
            let g = *cm.geometry();
            let mut reached = 0;
            for i in 0..g.len() {
                assert_eq!(t.cost_at(i).to_bits(), cost[i].to_bits(), "cost at {i}");
                let c = g.center_of(g.cell_at(i));
                let path = t.path_to(c);
                assert_eq!(path.is_some(), cost[i].is_finite());
                if let Some(path) = path {
                    reached += 1;
                    // Each cell's parent is the reference's.
                    let last = path.len() - 1;
                    if last > 0 {
                        let p = g.index(path[last - 1]).expect("inside");
                        assert_eq!(p as u32, parent[i], "parent of {i}");
                    }
                }
            }
            assert!(reached > 1000, "{reached}");
        }
    }

    #[test]
    fn a_replan_to_one_goal_finds_the_whole_map_s_path() {
        let (grid, mut cm) = random_map(5, CostmapParams::for_robot(0.05));
        let start = Point2::new(2.2, 1.7);
        cm.open_escape(&grid, start, 0.05, 0.1);
        let full = TravelMap::compute(&cm, start);
        let mut partial = TravelMap::new();
        let g = *cm.geometry();
        let mut found = 0;
        for i in (0..g.len()).step_by(37) {
            let goal = g.center_of(g.cell_at(i));
            partial.recompute_to(&cm, start, goal);
            assert_eq!(partial.path_to(goal), full.path_to(goal), "to {goal:?}");
            assert_eq!(partial.cost_to(goal), full.cost_to(goal));
            found += usize::from(full.path_to(goal).is_some());
        }
        assert!(found > 50, "{found}");
    }
}
