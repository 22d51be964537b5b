//! The global layer's tour: an order through the building's remaining regions, as an open path
//! from the robot over path distances, kept from decision to decision. Regions that are still
//! there keep their place, new ones go in where they lengthen the tour least (cheapest
//! insertion), vanished ones drop out, then 2-opt and single-stop moves shorten it. The tour
//! is never longer than the nearest-neighbour order of the same stops: when that order is
//! shorter, it is taken instead (on a large change, such as a whole wing appearing).
//!
//! The idea is TARE's global tour and FUEL's incrementally kept frontier structure; the
//! regions are ours (`decision::regions`), and so are the distances (one multi-source
//! Dijkstra, `planning::region_distances`).

use std::collections::BTreeMap;

use nalgebra::Point2;

use crate::decision::regions::{RegionKey, WorkRegion};

/// Improvement passes at most; each is O(n^2). The tour is kept between decisions, so a few
/// passes per decision converge over a mission.
const MAX_PASSES: usize = 8;
/// Move evaluations per improvement at most, so that a tour of hundreds of stops costs a
/// bounded time per decision (at least one pass is always made).
const MAX_MOVES: usize = 2_000_000;

/// A stop of the kept tour: the region it was, to find it again after the map changed.
#[derive(Debug, Clone, PartialEq)]
struct Stop {
    key: RegionKey,
    centroid: Point2<f64>,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tour {
    stops: Vec<Stop>,
}

impl Tour {
    /// Fits the tour to this decision's `regions` and returns the order, as indices into
    /// `regions`, of those the robot can reach. `distance(a, b)` is the path distance between
    /// nodes, node 0 the robot and node k + 1 region k; infinite when unreachable.
    pub fn update(
        &mut self,
        regions: &[WorkRegion],
        distance: &dyn Fn(usize, usize) -> f64,
    ) -> Vec<usize> {
        let reachable: Vec<usize> = (0..regions.len())
            .filter(|&k| distance(0, k + 1).is_finite())
            .collect();
        let d = |a: Option<usize>, b: usize| distance(a.map_or(0, |a| a + 1), b + 1);
        let mut order = self.matched(regions, &reachable);
        let mut placed = vec![false; regions.len()];
        for &k in &order {
            placed[k] = true;
        }
        let mut missing: Vec<usize> = reachable.iter().copied().filter(|&k| !placed[k]).collect();
        insert_cheapest(&mut order, &mut missing, &d);
        improve(&mut order, &d);
        let mut fresh = nearest_neighbour(&reachable, &d);
        improve(&mut fresh, &d);
        if length(&fresh, &d) < length(&order, &d) - 1e-6 {
            order = fresh;
        }
        self.stops = order
            .iter()
            .map(|&k| Stop {
                key: regions[k].key,
                centroid: regions[k].area.centroid,
            })
            .collect();
        order
    }

    /// The kept stops found again among `regions`, in the kept order: the same key, the
    /// nearest centroid, each region used once.
    fn matched(&self, regions: &[WorkRegion], reachable: &[usize]) -> Vec<usize> {
        let mut by_key: BTreeMap<RegionKey, Vec<usize>> = BTreeMap::new();
        for &k in reachable {
            by_key.entry(regions[k].key).or_default().push(k);
        }
        let mut used = vec![false; regions.len()];
        let mut order = Vec::with_capacity(reachable.len());
        for stop in &self.stops {
            let Some(same_key) = by_key.get(&stop.key) else {
                continue;
            };
            let found = same_key
                .iter()
                .copied()
                .filter(|&k| !used[k])
                .min_by(|&a, &b| {
                    let da = (regions[a].area.centroid - stop.centroid).norm();
                    let db = (regions[b].area.centroid - stop.centroid).norm();
                    da.total_cmp(&db)
                });
            if let Some(k) = found {
                used[k] = true;
                order.push(k);
            }
        }
        order
    }
}

/// A short open path from the robot through stops `0..stops` (`d` as for [`length`]): the
/// nearest-neighbour order, then 2-opt and single-stop moves. For a set of stops made
/// afresh at each use (the improvement phase's viewing poses), with no kept order to update.
pub fn open_path(stops: usize, d: &dyn Fn(Option<usize>, usize) -> f64) -> Vec<usize> {
    let all: Vec<usize> = (0..stops).collect();
    let mut order = nearest_neighbour(&all, d);
    improve(&mut order, d);
    order
}

/// Total length of the open path from the robot through `order`.
pub fn length(order: &[usize], d: &dyn Fn(Option<usize>, usize) -> f64) -> f64 {
    let mut total = 0.0;
    let mut at = None;
    for &k in order {
        total += d(at, k);
        at = Some(k);
    }
    total
}

/// Puts each missing stop, nearest to the robot first, where it adds least to the tour.
/// O(missing x tour): a whole wing appearing at once stays cheap.
fn insert_cheapest(
    order: &mut Vec<usize>,
    missing: &mut Vec<usize>,
    d: &dyn Fn(Option<usize>, usize) -> f64,
) {
    missing.sort_by(|&a, &b| d(None, a).total_cmp(&d(None, b)).then(a.cmp(&b)));
    for k in missing.drain(..) {
        let mut best = (f64::INFINITY, order.len());
        for position in 0..=order.len() {
            let before = position.checked_sub(1).map(|p| order[p]);
            let added = match order.get(position) {
                Some(&after) => d(before, k) + d(Some(k), after) - d(before, after),
                None => d(before, k),
            };
            if added < best.0 {
                best = (added, position);
            }
        }
        order.insert(best.1, k);
    }
}

/// The nearest-neighbour order from the robot.
fn nearest_neighbour(stops: &[usize], d: &dyn Fn(Option<usize>, usize) -> f64) -> Vec<usize> {
    let mut left = stops.to_vec();
    let mut order = Vec::with_capacity(left.len());
    let mut at = None;
    while !left.is_empty() {
        let (m, _) = left
            .iter()
            .enumerate()
            .map(|(m, &k)| (m, d(at, k)))
            .fold((0, f64::INFINITY), |b, c| if c.1 < b.1 { c } else { b });
        let k = left.remove(m);
        order.push(k);
        at = Some(k);
    }
    order
}

/// 2-opt (reverse a stretch) and or-opt (move one stop elsewhere) on the open path, the robot
/// fixed at its start, while either shortens it.
fn improve(order: &mut Vec<usize>, d: &dyn Fn(Option<usize>, usize) -> f64) {
    let n = order.len();
    if n < 2 {
        return;
    }
    let passes = (MAX_MOVES / (2 * n * n)).clamp(1, MAX_PASSES);
    for _ in 0..passes {
        let mut better = false;
        for i in 0..n {
            for j in i + 1..n {
                let before = i.checked_sub(1).map(|p| order[p]);
                let (a, b) = (order[i], order[j]);
                let after = order.get(j + 1).copied();
                let old = d(before, a) + after.map_or(0.0, |c| d(Some(b), c));
                let new = d(before, b) + after.map_or(0.0, |c| d(Some(a), c));
                if new < old - 1e-6 {
                    order[i..=j].reverse();
                    better = true;
                }
            }
        }
        for i in 0..n {
            let k = order[i];
            let before = i.checked_sub(1).map(|p| order[p]);
            let after = order.get(i + 1).copied();
            let removed = d(before, k) + after.map_or(0.0, |c| d(Some(k), c))
                - after.map_or(0.0, |c| d(before, c));
            let mut rest = order.clone();
            rest.remove(i);
            let mut best = (removed - 1e-6, None);
            for position in 0..=rest.len() {
                let b = position.checked_sub(1).map(|p| rest[p]);
                let added = match rest.get(position) {
                    Some(&c) => d(b, k) + d(Some(k), c) - d(b, c),
                    None => d(b, k),
                };
                if added < best.0 {
                    best = (added, Some(position));
                }
            }
            if let Some(position) = best.1 {
                rest.insert(position, k);
                *order = rest;
                better = true;
            }
        }
        if !better {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decision::regions::WorkKind;
    use crate::map::components::Component;

    fn region(x: f64, y: f64) -> WorkRegion {
        WorkRegion {
            key: RegionKey {
                kind: WorkKind::Unseen,
                tile: [(x / 4.0).floor() as i64, (y / 4.0).floor() as i64],
            },
            area: Component {
                cells: vec![0],
                centroid: Point2::new(x, y),
            },
        }
    }

    /// Straight-line distances, the robot at `robot`.
    fn euclid(regions: &[WorkRegion], robot: Point2<f64>) -> impl Fn(usize, usize) -> f64 + '_ {
        move |a, b| {
            let p = |n: usize| {
                if n == 0 {
                    robot
                } else {
                    regions[n - 1].area.centroid
                }
            };
            (p(a) - p(b)).norm()
        }
    }

    fn tour_length(regions: &[WorkRegion], robot: Point2<f64>, order: &[usize]) -> f64 {
        let e = euclid(regions, robot);
        length(order, &|a, b| e(a.map_or(0, |a| a + 1), b + 1))
    }

    fn is_permutation(order: &[usize], n: usize) -> bool {
        let mut seen = vec![false; n];
        order.len() == n
            && order
                .iter()
                .all(|&k| k < n && !std::mem::replace(&mut seen[k], true))
    }

    /// The classic trap of greedy orders: the nearest stop first leads away from a line of
    /// stops on the other side and back.
    fn trap() -> (Vec<WorkRegion>, Point2<f64>) {
        let mut regions = vec![region(1.0, 0.0)];
        for k in 1..=6 {
            regions.push(region(-1.5 * k as f64, 0.0));
        }
        regions.push(region(12.0, 0.0));
        (regions, Point2::new(0.0, 0.0))
    }

    /// The improvement phase's trips: on the trap, the open path leaves the near stop on the
    /// far side for the end instead of going back for it, and is shorter than the greedy
    /// order by that detour.
    #[test]
    fn an_open_path_through_fresh_stops_avoids_the_greedy_detour() {
        let (regions, robot) = trap();
        let e = euclid(&regions, robot);
        let d = |a: Option<usize>, b: usize| e(a.map_or(0, |a| a + 1), b + 1);
        let order = open_path(regions.len(), &d);
        assert!(is_permutation(&order, regions.len()), "{order:?}");
        let all: Vec<usize> = (0..regions.len()).collect();
        let greedy = nearest_neighbour(&all, &d);
        // Greedy: 1 m right, 10 m left along the line, 21 m back right: 32 m. Best: the
        // line first (9 m), then right (21 m): 30 m.
        assert!(
            (length(&greedy, &d) - 32.0).abs() < 1e-9,
            "{}",
            length(&greedy, &d)
        );
        assert!((length(&order, &d) - 30.0).abs() < 1e-9, "{order:?}");
        assert!(open_path(0, &d).is_empty());
    }

    #[test]
    fn the_tour_visits_every_reachable_region_once() {
        let (regions, robot) = trap();
        let mut tour = Tour::default();
        let order = tour.update(&regions, &euclid(&regions, robot));
        assert!(is_permutation(&order, regions.len()), "{order:?}");
    }

    #[test]
    fn the_tour_is_no_longer_than_the_nearest_neighbour_order() {
        let cases = [
            trap(),
            (
                (0..5)
                    .flat_map(|i| (0..4).map(move |j| region(3.0 * i as f64, 2.5 * j as f64)))
                    .collect(),
                Point2::new(5.0, 4.0),
            ),
            (
                vec![
                    region(2.0, 0.0),
                    region(-3.0, 0.0),
                    region(4.0, 0.0),
                    region(-8.0, 0.5),
                ],
                Point2::new(0.0, 0.0),
            ),
        ];
        for (regions, robot) in cases {
            let e = euclid(&regions, robot);
            let d = |a: Option<usize>, b: usize| e(a.map_or(0, |a| a + 1), b + 1);
            let all: Vec<usize> = (0..regions.len()).collect();
            let greedy = length(&nearest_neighbour(&all, &d), &d);
            let order = Tour::default().update(&regions, &e);
            let ours = tour_length(&regions, robot, &order);
            assert!(ours <= greedy + 1e-9, "{ours} > nearest neighbour {greedy}");
        }
        // On the trap it is strictly shorter: the one stop behind the robot comes first.
        let (regions, robot) = trap();
        let e = euclid(&regions, robot);
        let d = |a: Option<usize>, b: usize| e(a.map_or(0, |a| a + 1), b + 1);
        let all: Vec<usize> = (0..regions.len()).collect();
        let greedy = length(&nearest_neighbour(&all, &d), &d);
        let order = Tour::default().update(&regions, &e);
        assert!(tour_length(&regions, robot, &order) < greedy - 1.0);
    }

    #[test]
    fn the_tour_stays_valid_and_keeps_its_order_as_regions_change() {
        let mut regions: Vec<WorkRegion> = (0..8).map(|i| region(4.0 * i as f64, 0.0)).collect();
        let robot = Point2::new(-2.0, 0.0);
        let mut tour = Tour::default();
        let first = tour.update(&regions, &euclid(&regions, robot));
        assert_eq!(first, (0..8).collect::<Vec<_>>());
        // Nothing changed: the same order.
        assert_eq!(tour.update(&regions, &euclid(&regions, robot)), first);
        // Two vanish, one shrinks (its centroid moves within its tile), one appears.
        regions.remove(5);
        regions.remove(0);
        regions[2].area.centroid.x += 0.5;
        regions.push(region(10.0, 3.0));
        let order = tour.update(&regions, &euclid(&regions, robot));
        assert!(is_permutation(&order, regions.len()), "{order:?}");
        let kept: Vec<f64> = order
            .iter()
            .map(|&k| regions[k].area.centroid)
            .filter(|c| c.y == 0.0)
            .map(|c| c.x)
            .collect();
        assert!(kept.windows(2).all(|w| w[0] <= w[1]), "{kept:?}");
        // An unreachable region is left out.
        let unreachable = regions.len() - 1;
        let e = euclid(&regions, robot);
        let cut = |a: usize, b: usize| {
            if a == unreachable + 1 || b == unreachable + 1 {
                f64::INFINITY
            } else {
                e(a, b)
            }
        };
        let order = tour.update(&regions, &cut);
        assert_eq!(order.len(), regions.len() - 1);
        assert!(!order.contains(&unreachable));
    }
}
