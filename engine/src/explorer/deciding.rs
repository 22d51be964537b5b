//! The decision step (paper, section 4): check the stop rules, then sample candidate poses in
//! the half-disc ahead (or, failing that, around unseen areas and frontier regions anywhere),
//! score them and set off for the best.

use drivers::{ActuatorCommand, Pose2};

use super::{
    Decision, Engine, EngineEvent, GoalOutcome, GoalRecord, Navigation, Outcome, Purpose, State,
    ESCAPE_RADIUS_M,
};
use crate::config::{Planner, Weights};
use crate::decision::gain::GainEvaluator;
use crate::decision::sampling::{all_targets, SampledPose, Sampler};
use crate::decision::scoring::{best, score_all, Candidate, CandidateSource};
use crate::map::components::Component;
use crate::planning::follower::Follower;
use crate::planning::path::Path;

/// When no goal is left and the robot reaches less than this share of the cells it could
/// stand on in its own map, it is shut in: the mission is `exhausted`, not `complete`.
const SHUT_IN_SHARE: f64 = 0.5;

impl Engine {
    /// The mission is complete when every objective with a weight is met: the camera's when it
    /// has seen `camera_coverage_goal` of the known free area (paper, section 4), the laser's
    /// when no frontier is left to gain. Once the camera's is met, the score keeps its weights
    /// (the paper's function does not change) but only candidates that still gain frontier are
    /// eligible, so the robot finishes the laser map instead of polishing the view-map; new
    /// space lowering the coverage brings the camera objective back.
    pub(super) fn decide_and_go(&mut self, pose: &Pose2) -> (State, Vec<ActuatorCommand>) {
        self.scratch
            .cells
            .rebuild(&self.map.grid, Some(&self.map.view), &self.map.blacklist);
        self.apply_boundary();
        self.put_dormant_frontiers_to_sleep();
        let camera_done = self.camera_done();
        let configured = self.setup.config.weights;
        if camera_done && configured.lambda_map == 0.0 {
            return self.end_exploration(Outcome::Complete, pose);
        }
        if self.record.consecutive_failures >= self.setup.config.max_consecutive_failures {
            return self.finish(Outcome::Stalled);
        }
        let w = configured;
        self.record.stats.decisions += 1;
        let plan = self.plan(pose, &w, camera_done);
        self.push_decision(plan.as_ref().map(|(c, _, _)| c));
        let Some((candidate, path, evaluated)) = plan else {
            // A baseline is done when no frontier is left: that is its definition. Frontiers
            // left that it cannot reach leave it exhausted, like the paper's method.
            let baseline_done = self.setup.config.selection.is_baseline()
                && self
                    .scratch
                    .cells
                    .frontier_regions(self.setup.config.min_frontier_cells)
                    .is_empty();
            // A robot shut in by its own map (a doorway it came through closed in it) has not
            // completed anything, whatever its camera has seen so far. (The tour searched
            // the travel map only near the robot.)
            if !self.scratch.travel.is_complete() {
                self.scratch
                    .travel
                    .recompute(&self.scratch.costmap, pose.position());
            }
            let shut_in = self.scratch.travel.reached_share(&self.scratch.costmap) < SHUT_IN_SHARE;
            if shut_in && self.restore_forgotten_trodden() {
                // Decided again with the marks back; it restores at most a few times, so
                // this ends.
                return self.decide_and_go(pose);
            }
            let outcome = if baseline_done || (camera_done && !shut_in) {
                Outcome::Complete
            } else {
                Outcome::Exhausted
            };
            return self.end_exploration(outcome, pose);
        };
        self.record.goals.push(GoalRecord {
            decided_at_s: self.now.now_s,
            dominant: candidate.dominant(&w),
            weights: w,
            candidate: candidate.clone(),
            candidates_evaluated: evaluated,
            outcome: GoalOutcome::Pending,
        });
        if let Some(EngineEvent::Decided(decision)) = self.events.last_mut() {
            decision.goal = Some(self.record.goals.len() - 1);
        }
        let nav = Navigation {
            best_remaining_m: path.length_m(),
            follower: Follower::new(self.setup.follower_params, path, candidate.pose.theta),
            purpose: Purpose::Explore(self.record.goals.len() - 1),
            heading_rad: candidate.pose.theta,
            last_progress_s: self.now.now_s,
            blocked_since_s: None,
            backing_until_s: None,
            precise_until_s: f64::NEG_INFINITY,
        };
        self.navigate(nav, pose)
    }

    /// The decision just made, as an event: its candidates, the chosen one, its frontiers.
    fn push_decision(&mut self, chosen: Option<&Candidate>) {
        let g = *self.map.grid.geometry();
        let frontiers_in_map = self
            .scratch
            .decision_frontiers
            .iter()
            .map(|region| {
                region
                    .cells
                    .iter()
                    .map(|&i| {
                        let c = g.center_of(g.cell_at(i));
                        [c.x, c.y]
                    })
                    .collect()
            })
            .collect();
        let chosen = chosen.and_then(|c| {
            self.scratch
                .last_candidates
                .iter()
                .position(|k| k.pose == c.pose)
        });
        self.events.push(EngineEvent::Decided(Box::new(Decision {
            t_s: self.now.now_s,
            number: self.record.stats.decisions,
            candidates: self.scratch.last_candidates.clone(),
            chosen,
            goal: None,
            frontiers_in_map,
            tour_in_map: std::mem::take(&mut self.scratch.last_tour),
        })));
    }

    /// One decision as the engine makes it (cells rebuilt, costmap, travel, sampling,
    /// scoring, or a baseline's selection), returning the chosen candidate without setting off
    /// for it. For benchmarks and tools; the mission itself decides through `handle`.
    pub fn decide_once(&mut self) -> Option<Candidate> {
        let pose = self.now.pose?;
        self.scratch
            .cells
            .rebuild(&self.map.grid, Some(&self.map.view), &self.map.blacklist);
        self.apply_boundary();
        let camera_done = self.camera_done();
        let w = self.setup.config.weights;
        let plan = self.plan(&pose, &w, camera_done);
        plan.map(|(candidate, _, _)| candidate)
    }

    /// The goal as the configured selection and planner choose it.
    fn plan(
        &mut self,
        pose: &Pose2,
        w: &Weights,
        laser_only: bool,
    ) -> Option<(Candidate, Path, usize)> {
        if self.setup.config.selection.is_baseline() {
            self.decide_frontier(pose)
        } else if self.setup.config.planner == Planner::Tour {
            self.decide_tour(pose, w, laser_only)
        } else {
            self.decide(pose, w, laser_only)
        }
    }

    /// The costmap of the current grid (opened around the robot, see `ESCAPE_RADIUS_M`) and
    /// travel distances from the robot over it: what every goal choice starts from.
    pub(super) fn prepare_travel(&mut self, pose: &Pose2) {
        self.prepare_costmap(pose);
        self.scratch
            .travel
            .recompute(&self.scratch.costmap, pose.position());
    }

    /// The costmap from the grid as it is, with the robot's escape opened.
    pub(super) fn prepare_costmap(&mut self, pose: &Pose2) {
        self.scratch.costmap.set_keepouts(&self.map.keepouts);
        self.apply_zones_to_costmap();
        self.scratch.costmap.update(&self.map.grid);
        self.scratch.costmap.open_escape(
            &self.map.grid,
            pose.position(),
            self.setup.spec.radius_m,
            ESCAPE_RADIUS_M,
        );
        self.open_zone_escape(pose);
    }

    /// Whether the camera has seen `camera_coverage_goal` of the known free area, on the cells
    /// as last rebuilt.
    /// The tour's rule (decision/dormant.rs): the look from the goal reached last counted,
    /// frontier cells looked at often enough are no work. Baselines and the paper's planner
    /// keep every frontier.
    fn put_dormant_frontiers_to_sleep(&mut self) {
        let config = &self.setup.config;
        let after = config.tour.dormant_after_looks;
        if config.selection.is_baseline() || config.planner != Planner::Tour || after == 0 {
            return;
        }
        let (grid, cells, looks) = (
            &self.map.grid,
            &mut self.scratch.cells,
            &mut self.map.frontier_looks,
        );
        looks.look_if_pending(grid, cells, config.tour.dormant_look_radius_m);
        cells.put_to_sleep(|i| looks.is_dormant(grid, i, after));
    }

    fn camera_done(&self) -> bool {
        let (seen, free) = self.scratch.cells.coverage();
        free > 0 && seen as f64 >= self.setup.config.camera_coverage_goal * free as f64
    }

    /// The decision's end, whichever planner made it: the chosen candidate with its path and
    /// the number scored, the candidates and frontiers kept for the decision event.
    pub(super) fn conclude(
        &mut self,
        candidates: Vec<Candidate>,
        chosen: Option<usize>,
        frontier_regions: Vec<Component>,
    ) -> Option<(Candidate, Path, usize)> {
        let evaluated = candidates.len();
        let result = chosen.and_then(|i| {
            let c = candidates[i].clone();
            let cells = self.scratch.travel.path_to(c.pose.position())?;
            let path = self.path_along(&cells, c.pose.position());
            Some((c, path, evaluated))
        });
        self.scratch.last_candidates = candidates;
        self.scratch.decision_frontiers = frontier_regions;
        result
    }

    /// One decision: the best candidate, its path and how many candidates were scored.
    fn decide(
        &mut self,
        pose: &Pose2,
        weights: &Weights,
        laser_only: bool,
    ) -> Option<(Candidate, Path, usize)> {
        self.prepare_travel(pose);
        let (costmap, travel) = (&self.scratch.costmap, &self.scratch.travel);
        let frontier_regions = self
            .scratch
            .cells
            .frontier_regions(self.setup.config.min_frontier_cells);
        let w = *weights;
        let sampler = Sampler {
            costmap,
            travel,
            blacklist: &self.map.blacklist,
        };
        let n = self.setup.config.candidates;
        let local = sampler.local(
            pose,
            self.setup.config.local_radius_m,
            n,
            &mut self.scratch.rng,
        );
        let mut candidates = evaluate(
            &mut GainEvaluator::new(
                &self.scratch.cells,
                &self.setup.spec.camera,
                &self.setup.spec.laser,
            ),
            &local,
            CandidateSource::Local,
            &w,
        );
        score_all(&mut candidates, &w);
        let mut chosen = best(
            &candidates,
            &w,
            self.setup.config.local_min_gain_cells,
            laser_only,
        );
        if chosen.is_none() {
            let unseen = if w.lambda_obj > 0.0 && !laser_only {
                self.scratch
                    .cells
                    .unseen_areas(self.setup.config.min_region_cells)
            } else {
                Vec::new()
            };
            let targets = all_targets(
                &unseen,
                &frontier_regions,
                w.lambda_map,
                &self.setup.spec.camera,
                &self.setup.spec.laser,
            );
            let global = sampler.global(&targets, n, &mut self.scratch.rng);
            candidates.extend(evaluate(
                &mut GainEvaluator::new(
                    &self.scratch.cells,
                    &self.setup.spec.camera,
                    &self.setup.spec.laser,
                ),
                &global,
                CandidateSource::Global,
                &w,
            ));
            score_all(&mut candidates, &w);
            chosen = best(
                &candidates,
                &w,
                self.setup.config.min_gain_cells,
                laser_only,
            );
        }
        self.conclude(candidates, chosen, frontier_regions)
    }
}

pub(super) fn evaluate(
    gains: &mut GainEvaluator<'_>,
    poses: &[SampledPose],
    source: CandidateSource,
    w: &Weights,
) -> Vec<Candidate> {
    poses
        .iter()
        .map(|s| {
            let obj = if w.lambda_obj > 0.0 {
                gains.camera_gain(&s.pose)
            } else {
                0
            };
            let map = if w.lambda_map > 0.0 {
                gains.laser_gain(&s.pose)
            } else {
                0
            };
            Candidate::new(s.pose, source, obj, map, s.travel_m)
        })
        .collect()
}
