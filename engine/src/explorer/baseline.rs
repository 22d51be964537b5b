//! The classical baselines' goal selection (the experiments compare the paper's method with
//! them): every frontier region is a goal, reached at the reachable cell nearest its centroid,
//! and the cheapest wins, by travel distance (nearest frontier, Yamauchi 1997) or by
//! explore_lite's cost. The robot, sensors, sweeps and stop rule are the paper method's.

use drivers::Pose2;
use nalgebra::Point2;

use super::Engine;
use crate::config::GoalSelection;
use crate::decision::scoring::{Candidate, CandidateSource};
use crate::planning::costmap::Traversal;
use crate::planning::path::Path;

/// How far from a region's centroid its goal may lie.
const GOAL_SEARCH_RADIUS_M: f64 = 2.0;
/// Failing the centroid (a long or curved region's centroid may lie in unknown space or
/// behind a wall), this close to one of its cells, probed at most this many times.
const CELL_SEARCH_RADIUS_M: f64 = 1.0;
const CELL_PROBES: usize = 24;
/// A goal this close to the robot is where it already stands: going there gains nothing.
const ALREADY_THERE_M: f64 = 0.3;

impl Engine {
    /// The cheapest frontier goal, its path and how many regions were considered; `None`
    /// when no frontier region has a reachable goal.
    pub(super) fn decide_frontier(&mut self, pose: &Pose2) -> Option<(Candidate, Path, usize)> {
        self.prepare_travel(pose);
        let regions = self
            .scratch
            .cells
            .frontier_regions(self.setup.config.min_frontier_cells);
        let g = *self.map.grid.geometry();
        let mut candidates = Vec::new();
        for region in &regions {
            let step = region.cells.len().div_ceil(CELL_PROBES).max(1);
            let near_a_cell = || {
                region
                    .cells
                    .iter()
                    .step_by(step)
                    .filter_map(|&i| {
                        self.reachable_near(g.center_of(g.cell_at(i)), CELL_SEARCH_RADIUS_M)
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
            };
            let Some((goal, travel_m)) = self
                .reachable_near(region.centroid, GOAL_SEARCH_RADIUS_M)
                .or_else(near_a_cell)
            else {
                continue;
            };
            if (goal - pose.position()).norm() < ALREADY_THERE_M {
                // Standing at it and it is still a frontier: the laser cannot clear it from
                // here. Set it aside like a failed goal, or the robot would stay forever.
                self.blacklist_area(goal);
                continue;
            }
            let to_frontier = region.centroid - goal;
            let theta = if to_frontier.norm() > 1e-6 {
                to_frontier.y.atan2(to_frontier.x)
            } else {
                (goal.y - pose.y).atan2(goal.x - pose.x)
            };
            let cost = match self.setup.config.selection {
                GoalSelection::ExploreLite {
                    potential_scale,
                    gain_scale,
                } => {
                    let distance_m = region
                        .cells
                        .iter()
                        .map(|&i| (g.center_of(g.cell_at(i)) - pose.position()).norm())
                        .fold(f64::INFINITY, f64::min);
                    potential_scale * distance_m * g.resolution_m
                        - gain_scale * region.len() as f64 * g.resolution_m
                }
                GoalSelection::NearestFrontier | GoalSelection::Sampling => travel_m,
            };
            let mut c = Candidate::new(
                Pose2::new(goal.x, goal.y, theta),
                CandidateSource::Global,
                0,
                region.len(),
                travel_m,
            );
            c.score = -cost;
            // Frontier gain is all a baseline scores (so its goals count as frontier-dominated).
            c.s_map = 1.0;
            candidates.push(c);
        }
        let evaluated = candidates.len();
        // The first of equal scores, so that the choice never depends on float noise order.
        let mut best: Option<usize> = None;
        for (i, c) in candidates.iter().enumerate() {
            if best.is_none_or(|b| c.score > candidates[b].score) {
                best = Some(i);
            }
        }
        let result = best.and_then(|i| {
            let c = candidates[i].clone();
            let cells = self.scratch.travel.path_to(c.pose.position())?;
            let path = Path::from_cells(&g, &cells, c.pose.position());
            Some((c, path, evaluated))
        });
        self.scratch.last_candidates = candidates;
        self.scratch.decision_frontiers = regions;
        result
    }

    /// The reachable cell (clear on the costmap, finite travel, not blacklisted) nearest to
    /// `point` within `radius_m`, with its travel cost.
    fn reachable_near(&self, point: Point2<f64>, radius_m: f64) -> Option<(Point2<f64>, f64)> {
        let g = *self.scratch.costmap.geometry();
        let r = nalgebra::Vector2::new(radius_m, radius_m);
        let (lo, hi) = (g.cell_of(point - r), g.cell_of(point + r));
        let mut best: Option<(f64, Point2<f64>, f64)> = None;
        for cy in lo[1]..=hi[1] {
            for cx in lo[0]..=hi[0] {
                let Some(index) = g.index([cx, cy]) else {
                    continue;
                };
                if self.scratch.costmap.traversal(index) != Traversal::Clear {
                    continue;
                }
                let travel_m = self.scratch.travel.cost_at(index);
                if !travel_m.is_finite() {
                    continue;
                }
                let at = g.center_of([cx, cy]);
                let d = (at - point).norm();
                if d > radius_m || self.map.blacklist.contains(at) {
                    continue;
                }
                if best.is_none_or(|(bd, _, _)| d < bd) {
                    best = Some((d, at, f64::from(travel_m)));
                }
            }
        }
        best.map(|(_, at, travel_m)| (at, travel_m))
    }
}
