//! One decision of the global layer (`Planner::Tour`, docs/engine.md): the paper's sampling
//! and score S still choose the goal, but among the samples ahead of the robot and those
//! around the tour's current region; when none of them is worth going to, the next regions
//! of the tour are sampled, in order, and only when the tour has nothing left worth it is the
//! whole map sampled as the paper does.

use drivers::Pose2;

use super::deciding::evaluate;
use super::Engine;
use crate::config::Weights;
use crate::decision::gain::GainEvaluator;
use crate::decision::regions::{split_by_tiles, WorkKind, WorkRegion};
use crate::decision::sampling::{Sampler, Target};
use crate::decision::scoring::{best, score_all, Candidate, CandidateSource};
use crate::map::components::Component;
use crate::planning::path::Path;
use crate::planning::travel::TravelMap;

/// Travel cost from the robot to the nearest cell of `region`, infinite when none is reached.
fn nearest_travel_m(travel: &TravelMap, region: &Component) -> f32 {
    region
        .cells
        .iter()
        .map(|&i| travel.cost_at(i))
        .fold(f32::INFINITY, f32::min)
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
        let config = &self.setup.config;
        let (w, n) = (*weights, config.candidates);
        let frontier_regions = self
            .scratch
            .cells
            .frontier_regions(config.min_frontier_cells);
        let unseen = if w.lambda_obj > 0.0 && !laser_only {
            self.scratch.cells.unseen_areas(config.min_region_cells)
        } else {
            Vec::new()
        };
        let regions = self.tour_regions(&unseen, &frontier_regions, &w);
        let order = self.update_tour(pose, &regions);

        let camera = &self.setup.spec.camera;
        fn target_of<'r>(
            region: &'r WorkRegion,
            camera: &drivers::CameraSpec,
            laser_range_m: f64,
        ) -> Target<'r> {
            match region.key.kind {
                WorkKind::Unseen => Target {
                    region: &region.area,
                    distance_min_m: camera.perception_min_m + 0.1,
                    distance_max_m: (camera.perception_max_m - 0.3)
                        .max(camera.perception_min_m + 0.2),
                },
                WorkKind::Frontier => Target {
                    region: &region.area,
                    distance_min_m: 0.4,
                    distance_max_m: 2.5_f64.min(laser_range_m),
                },
            }
        }
        let laser_range_m = self.setup.spec.laser.range_max_m;
        let sampler = Sampler {
            costmap: &self.scratch.costmap,
            travel: &self.scratch.travel,
            blacklist: &self.map.blacklist,
        };
        let rng = &mut self.scratch.rng;
        let mut gains = GainEvaluator::new(
            &self.scratch.cells,
            &self.setup.spec.camera,
            &self.setup.spec.laser,
        );
        let config = &self.setup.config;

        // Near first: the paper's half-disc ahead and the tour's current region, together.
        let local = sampler.local(pose, config.local_radius_m, n.div_ceil(2), rng);
        let mut candidates = evaluate(&mut gains, &local, CandidateSource::Local, &w);
        if let Some(&current) = order.first() {
            let around = sampler.global(
                &[target_of(&regions[current], camera, laser_range_m)],
                n / 2,
                rng,
            );
            candidates.extend(evaluate(&mut gains, &around, CandidateSource::Global, &w));
        }
        score_all(&mut candidates, &w);
        let mut chosen = best(&candidates, &w, config.local_min_gain_cells, laser_only);

        // Then along the tour, as far as its look-ahead.
        if chosen.is_none() && !order.is_empty() {
            let ahead: Vec<Target<'_>> = order
                .iter()
                .take(config.tour.lookahead_stops)
                .map(|&k| target_of(&regions[k], camera, laser_range_m))
                .collect();
            let along = sampler.global(&ahead, n, rng);
            candidates.extend(evaluate(&mut gains, &along, CandidateSource::Global, &w));
            score_all(&mut candidates, &w);
            chosen = best(&candidates, &w, config.min_gain_cells, laser_only);
        }

        // Last, the leftovers too small to be stops, nearest first: the paper's fallback
        // samples them all at once and crosses the building between them.
        if chosen.is_none() {
            let mut targets: Vec<(f32, Target<'_>)> = unseen
                .iter()
                .map(|region| Target {
                    region,
                    distance_min_m: camera.perception_min_m + 0.1,
                    distance_max_m: (camera.perception_max_m - 0.3)
                        .max(camera.perception_min_m + 0.2),
                })
                .chain(
                    frontier_regions
                        .iter()
                        .filter(|_| w.lambda_map > 0.0)
                        .map(|region| Target {
                            region,
                            distance_min_m: 0.4,
                            distance_max_m: 2.5_f64.min(laser_range_m),
                        }),
                )
                .map(|t| (nearest_travel_m(&self.scratch.travel, t.region), t))
                .filter(|(d, _)| d.is_finite())
                .collect();
            targets.sort_by(|a, b| a.0.total_cmp(&b.0));
            let nearest: Vec<Target<'_>> = targets
                .iter()
                .take(config.tour.lookahead_stops)
                .map(|(_, t)| *t)
                .collect();
            let global = sampler.global(&nearest, n, rng);
            candidates.extend(evaluate(&mut gains, &global, CandidateSource::Global, &w));
            score_all(&mut candidates, &w);
            chosen = best(&candidates, &w, config.min_gain_cells, laser_only);
        }
        // Then everything, as the paper does, before giving up.
        if chosen.is_none() {
            let all: Vec<Target<'_>> = unseen
                .iter()
                .map(|region| Target {
                    region,
                    distance_min_m: camera.perception_min_m + 0.1,
                    distance_max_m: (camera.perception_max_m - 0.3)
                        .max(camera.perception_min_m + 0.2),
                })
                .chain(
                    frontier_regions
                        .iter()
                        .filter(|_| w.lambda_map > 0.0)
                        .map(|region| Target {
                            region,
                            distance_min_m: 0.4,
                            distance_max_m: 2.5_f64.min(laser_range_m),
                        }),
                )
                .collect();
            let global = sampler.global(&all, n, rng);
            candidates.extend(evaluate(&mut gains, &global, CandidateSource::Global, &w));
            score_all(&mut candidates, &w);
            chosen = best(&candidates, &w, config.min_gain_cells, laser_only);
        }

        let evaluated = candidates.len();
        let result = chosen.and_then(|i| {
            let c = candidates[i].clone();
            let cells = self.scratch.travel.path_to(c.pose.position())?;
            let path = Path::from_cells(self.map.grid.geometry(), &cells, c.pose.position());
            Some((c, path, evaluated))
        });
        self.scratch.last_candidates = candidates;
        self.scratch.decision_frontiers = frontier_regions;
        result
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
        let cells: Vec<&[usize]> = regions.iter().map(|r| r.area.cells.as_slice()).collect();
        let distances = &mut self.scratch.region_distances;
        distances.compute(&self.scratch.costmap, robot, &cells);
        let distances = &*distances;
        self.map
            .tour
            .update(regions, &|a, b| distances.between(a, b))
    }
}
