//! One decision of the global layer (`Planner::Tour`, docs/engine.md): the paper's sampling
//! and score S still choose the goal, but among the samples ahead of the robot and those
//! around the tour's current region. When none of them is worth going to, the next regions
//! of the tour are sampled, then the leftovers too small to be stops, nearest first, and only
//! then the whole map, as the paper does.

use drivers::{CameraSpec, LaserSpec, Pose2};

use super::deciding::evaluate;
use super::Engine;
use crate::config::Weights;
use crate::decision::gain::GainEvaluator;
use crate::decision::regions::{split_by_tiles, WorkKind, WorkRegion};
use crate::decision::sampling::{all_targets, SampledPose, Sampler, Target};
use crate::decision::scoring::{best, score_all, Candidate, CandidateSource};
use crate::map::components::Component;
use crate::planning::coarse_grid::CoarseGrid;
use crate::planning::coarse_travel::CoarseTravel;
use crate::planning::costmap::Costmap;
use crate::planning::path::Path;
use crate::planning::region_distances::{viewpoint, RegionDistances};
use crate::planning::travel::TravelMap;
use crate::planning::travel_costs::{NearExactFarCoarse, TravelCosts};

/// A local sample counts as near when its path is at most this many times the local radius.
const LOCAL_DETOUR: f64 = 2.0;

/// The exact travel map reaches this many times the local radius (beyond the local samples'
/// detour); past it the coarse copy's costs stand in, and a goal chosen there gets its
/// exact path when it is chosen. On a large floor that is most of the map not searched
/// cell by cell at every decision.
const EXACT_REACH: f64 = 3.0;

/// The global layer's working memory, kept between decisions for its buffers.
#[derive(Debug, Clone, Default)]
pub(crate) struct GlobalScratch {
    pub(super) coarse: CoarseGrid,
    coarse_travel: CoarseTravel,
    pub(super) region_distances: RegionDistances,
}

impl GlobalScratch {
    /// The travel costs a tour decision reads: `exact` near the robot, the coarse pass's
    /// beyond.
    fn travel_costs<'a>(&'a self, exact: &'a TravelMap) -> NearExactFarCoarse<'a> {
        NearExactFarCoarse {
            exact,
            grid: &self.coarse,
            coarse: &self.coarse_travel,
        }
    }
}

/// Travel cost from the robot to the nearest cell of `region`, or, when the robot can stand
/// on none of them (a frontier along a wall lies inside the inflation), to the cell it is
/// reached at; infinite when neither is reached.
fn nearest_travel_m(travel: &dyn TravelCosts, costmap: &Costmap, region: &Component) -> f32 {
    let own = region
        .cells
        .iter()
        .map(|&i| travel.cost_at(i))
        .fold(f32::INFINITY, f32::min);
    if own.is_finite() {
        return own;
    }
    viewpoint(costmap, &region.cells, region.centroid).map_or(f32::INFINITY, |i| travel.cost_at(i))
}

/// The `targets` the robot can reach, nearest first. Only these are work for the tour's
/// fallback passes: unseen floor or frontier in a room behind a gap narrower than the robot
/// is on the map, and counts in the gain of any goal that sees it on the way, but no goal is
/// sampled for it (the tail of a willow.json mission was trips across the building to peer
/// through such gaps, 50-120 m each for a few hundredths of a square metre).
fn reachable_nearest_first<'r>(
    targets: Vec<Target<'r>>,
    travel: &dyn TravelCosts,
    costmap: &Costmap,
) -> Vec<Target<'r>> {
    let mut by_distance: Vec<(f32, Target<'r>)> = targets
        .into_iter()
        .map(|t| (nearest_travel_m(travel, costmap, t.region), t))
        .filter(|(d, _)| d.is_finite())
        .collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0));
    by_distance.into_iter().map(|(_, t)| t).collect()
}

/// Where to stand for a region: the camera's distances for unseen floor, the laser's for a
/// frontier.
fn target_of<'r>(region: &'r WorkRegion, camera: &CameraSpec, laser: &LaserSpec) -> Target<'r> {
    match region.key.kind {
        WorkKind::Unseen => Target::for_camera(&region.area, camera),
        WorkKind::Frontier => Target::for_laser(&region.area, laser),
    }
}

impl Engine {
    /// The tour's decision: the chosen candidate, its path and how many were scored.
    pub(super) fn decide_tour(
        &mut self,
        pose: &Pose2,
        weights: &Weights,
        laser_only: bool,
    ) -> Option<(Candidate, Path, usize)> {
        self.prepare_tour_travel(pose);
        if let Some(decided) = self.choose_on_tour(pose, weights, laser_only) {
            return decided;
        }
        // The goal chosen on the coarse costs has no exact path (the coarse copy joined what
        // the costmap does not), or nothing was chosen: decide again on the whole exact
        // travel map, where every sample's cost is exact. It costs one more decision.
        self.record.stats.coarse_misses += 1;
        if !self.scratch.travel.is_complete() {
            self.scratch
                .travel
                .recompute(&self.scratch.costmap, pose.position());
        }
        self.choose_on_tour(pose, weights, laser_only)
            .unwrap_or_default()
    }

    /// One pass of the tour's choice on the travel costs as they are; `None` when its goal,
    /// scored on a coarse cost, turned out to have no exact path, or when it found nothing
    /// before the exact map was complete.
    fn choose_on_tour(
        &mut self,
        pose: &Pose2,
        weights: &Weights,
        laser_only: bool,
    ) -> Option<Option<(Candidate, Path, usize)>> {
        let (w, n) = (*weights, self.setup.config.candidates);
        let frontier_regions = self
            .scratch
            .cells
            .frontier_regions(self.setup.config.min_frontier_cells);
        let unseen = if w.lambda_obj > 0.0 && !laser_only {
            self.scratch
                .cells
                .unseen_areas(self.setup.config.min_region_cells)
        } else {
            Vec::new()
        };
        let regions = self.tour_regions(&unseen, &frontier_regions, &w);
        let order = self.update_tour(pose, &regions);
        self.scratch.last_tour = order
            .iter()
            .map(|&k| {
                let c = regions[k].area.centroid;
                [c.x, c.y]
            })
            .collect();
        let config = &self.setup.config;

        let (camera, laser) = (&self.setup.spec.camera, &self.setup.spec.laser);
        let target_of = |region| target_of(region, camera, laser);
        // Every leftover, unseen floor and (when the laser objective has weight) frontier.
        let travel = self.scratch.global.travel_costs(&self.scratch.travel);
        let leftovers = reachable_nearest_first(
            all_targets(&unseen, &frontier_regions, w.lambda_map, camera, laser),
            &travel,
            &self.scratch.costmap,
        );
        let stops = config.tour.lookahead_stops;
        let current: Vec<Target<'_>> = order
            .iter()
            .take(1)
            .map(|&k| target_of(&regions[k]))
            .collect();
        let ahead: Vec<Target<'_>> = order
            .iter()
            .take(stops)
            .map(|&k| target_of(&regions[k]))
            .collect();
        let nearest: Vec<Target<'_>> = leftovers.iter().take(stops).copied().collect();

        let sampler = Sampler {
            costmap: &self.scratch.costmap,
            travel: &travel,
            blacklist: &self.map.blacklist,
        };
        let rng = &mut self.scratch.rng;
        let mut gains = GainEvaluator::new(&self.scratch.cells, camera, laser);

        // Near first: the paper's half-disc ahead and the tour's current region, together.
        // A sample a few metres away but far by path (behind a wall) is not near.
        let mut local = sampler.local(pose, config.local_radius_m, n.div_ceil(2), rng);
        local.retain(|s| s.travel_m <= LOCAL_DETOUR * config.local_radius_m);
        // A goal where the robot already stands shows nothing the scan did not: reaching it at
        // once and deciding again would loop on gain that does not go away (a frontier the
        // laser cannot resolve from here).
        let min_hop_m = config.tour.min_hop_m;
        let far_enough = |s: &SampledPose| s.travel_m >= min_hop_m;
        local.retain(far_enough);
        let mut candidates = evaluate(&mut gains, &local, CandidateSource::Local, &w);
        let mut around = sampler.global(&current, n / 2, rng);
        around.retain(far_enough);
        candidates.extend(evaluate(&mut gains, &around, CandidateSource::Global, &w));
        score_all(&mut candidates, &w);
        let mut chosen = best(&candidates, &w, config.local_min_gain_cells, laser_only);
        // Then, each only when the one before found nothing worth it: the tour's next stops,
        // the nearest leftovers, everything.
        for targets in [&ahead, &nearest, &leftovers] {
            if chosen.is_some() || targets.is_empty() {
                continue;
            }
            let mut more = sampler.global(targets, n, rng);
            more.retain(far_enough);
            candidates.extend(evaluate(&mut gains, &more, CandidateSource::Global, &w));
            score_all(&mut candidates, &w);
            chosen = best(&candidates, &w, config.min_gain_cells, laser_only);
        }

        if !self.has_exact_path(pose, chosen.map(|i| &candidates[i])) {
            return None;
        }
        Some(self.conclude(candidates, chosen, frontier_regions))
    }

    /// The exact travel map near the robot, the coarse copy and its travel for the rest.
    fn prepare_tour_travel(&mut self, pose: &Pose2) {
        self.prepare_costmap(pose);
        let limit_m = (EXACT_REACH * self.setup.config.local_radius_m) as f32;
        let costmap = &self.scratch.costmap;
        self.scratch
            .travel
            .recompute_within(costmap, pose.position(), limit_m);
        let global = &mut self.scratch.global;
        global.coarse.update(costmap);
        global
            .coarse_travel
            .compute(&global.coarse, &self.scratch.travel);
    }

    /// Whether the choice stands on the exact travel map: a goal beyond the exact map's
    /// reach was scored on its coarse cost, and the map is searched as far as it; that
    /// nothing is worth going to, only the whole exact map may say (the coarse copy may have
    /// missed a way, and the mission would end).
    fn has_exact_path(&mut self, pose: &Pose2, chosen: Option<&Candidate>) -> bool {
        let Some(goal) = chosen.map(|c| c.pose.position()) else {
            return self.scratch.travel.is_complete();
        };
        let (costmap, travel) = (&self.scratch.costmap, &mut self.scratch.travel);
        if travel.cost_to(goal).is_none() && !travel.is_complete() {
            travel.recompute_to(costmap, pose.position(), goal);
        }
        travel.cost_to(goal).is_some()
    }

    /// The remaining work as the tour's regions: unseen floor (when the camera objective has
    /// weight) and frontier (when the laser's has), cut by tiles, without pieces too small to
    /// be worth a stop.
    fn tour_regions(
        &self,
        unseen: &[Component],
        frontier_regions: &[Component],
        w: &Weights,
    ) -> Vec<WorkRegion> {
        let g = *self.scratch.cells.geometry();
        let tour = &self.setup.config.tour;
        let mut regions = Vec::new();
        let min_unseen_cells = (tour.min_unseen_m2 / (g.resolution_m * g.resolution_m)).ceil();
        split_by_tiles(
            &g,
            unseen,
            WorkKind::Unseen,
            tour.tile_m,
            (min_unseen_cells as usize).max(1),
            &mut regions,
        );
        if w.lambda_map > 0.0 {
            split_by_tiles(
                &g,
                frontier_regions,
                WorkKind::Frontier,
                tour.tile_m,
                tour.min_frontier_cells,
                &mut regions,
            );
        }
        regions
    }

    /// Path distances from the robot and between the regions, and the tour through them.
    /// From the robot, the travel costs the sampler will find; between regions, the coarse
    /// pass's.
    fn update_tour(&mut self, pose: &Pose2, regions: &[WorkRegion]) -> Vec<usize> {
        let g = *self.scratch.costmap.geometry();
        let Some(robot) = g.index(g.cell_of(pose.position())) else {
            return Vec::new();
        };
        let costmap = &self.scratch.costmap;
        let viewpoints: Vec<Option<usize>> = regions
            .iter()
            .map(|r| viewpoint(costmap, &r.area.cells, r.area.centroid))
            .collect();
        let global = &mut self.scratch.global;
        let travel = global.travel_costs(&self.scratch.travel);
        let from_robot: Vec<f64> = std::iter::once(0.0)
            .chain(
                viewpoints
                    .iter()
                    .map(|v| v.map_or(f64::INFINITY, |i| f64::from(travel.cost_at(i)))),
            )
            .collect();
        let distances = &mut global.region_distances;
        distances.compute(&global.coarse, robot, &viewpoints);
        let distances = &*distances;
        let between = |a: usize, b: usize| {
            if a == 0 || b == 0 {
                return from_robot[a.max(b)];
            }
            let coarse = distances.between(a, b);
            // Two regions the robot reaches are joined through it at worst: a link the
            // coarse copy missed (a diagonal between blocks) does not cut the tour.
            if coarse.is_finite() {
                coarse
            } else {
                from_robot[a] + from_robot[b]
            }
        };
        self.map.tour.update(regions, &between)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::map::components::Component;
    use crate::planning::costmap::CostmapParams;
    use crate::testgrid::TestGrid;

    /// A corridor (bottom) and a room (top) behind a wall with a 0.2 m slot, a 0.25 m robot.
    #[test]
    fn work_behind_a_slot_the_robot_does_not_fit_is_no_target_and_the_rest_comes_nearest_first() {
        let mut rows = vec![format!("#{}#", ".".repeat(58)); 14];
        rows.push(format!("{}....{}", "#".repeat(28), "#".repeat(28)));
        rows.extend(vec![format!("#{}#", ".".repeat(58)); 14]);
        let refs: Vec<&str> = rows.iter().map(String::as_str).collect();
        let grid = TestGrid::from_ascii(0.05, &refs).to_occupancy();
        let costmap = Costmap::build(&grid, CostmapParams::for_robot(0.25));
        let g = *costmap.geometry();
        let travel = TravelMap::compute(&costmap, g.center_of([5, 7]));
        let region = |x: i64, y: i64| {
            let cells: Vec<usize> = (x..x + 4)
                .flat_map(|cx| (y..y + 4).map(move |cy| [cx, cy]))
                .filter_map(|c| g.index(c))
                .collect();
            Component {
                centroid: g.center_of([x + 2, y + 2]),
                cells,
            }
        };
        let (far, behind, near) = (region(50, 5), region(28, 22), region(12, 5));
        let targets = [&far, &behind, &near]
            .into_iter()
            .map(|r| Target {
                region: r,
                distance_min_m: 0.5,
                distance_max_m: 3.0,
            })
            .collect();
        let kept = reachable_nearest_first(targets, &travel, &costmap);
        let centroids: Vec<_> = kept.iter().map(|t| t.region.centroid).collect();
        assert_eq!(centroids, vec![near.centroid, far.centroid]);
    }
}
