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
use crate::planning::path::Path;
use crate::planning::region_distances::viewpoint;
use crate::planning::travel::TravelMap;

/// A local sample counts as near when its path is at most this many times the local radius.
const LOCAL_DETOUR: f64 = 2.0;

/// Travel cost from the robot to the nearest cell of `region`, infinite when none is reached.
fn nearest_travel_m(travel: &TravelMap, region: &Component) -> f32 {
    region
        .cells
        .iter()
        .map(|&i| travel.cost_at(i))
        .fold(f32::INFINITY, f32::min)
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
        self.prepare_travel(pose);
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
        let leftovers = all_targets(&unseen, &frontier_regions, w.lambda_map, camera, laser);
        let travel = &self.scratch.travel;
        let mut nearest: Vec<(f32, Target<'_>)> = leftovers
            .iter()
            .map(|t| (nearest_travel_m(travel, t.region), *t))
            .filter(|(d, _)| d.is_finite())
            .collect();
        nearest.sort_by(|a, b| a.0.total_cmp(&b.0));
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
        let nearest: Vec<Target<'_>> = nearest.iter().take(stops).map(|(_, t)| *t).collect();

        let sampler = Sampler {
            costmap: &self.scratch.costmap,
            travel,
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

        self.conclude(candidates, chosen, frontier_regions)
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
        let distances = &mut self.scratch.region_distances;
        distances.compute(costmap, robot, &viewpoints);
        let distances = &*distances;
        self.map
            .tour
            .update(regions, &|a, b| distances.between(a, b))
    }
}
