//! `Slam`: one scan at a time, local SLAM against the submaps, keyframes into the pose
//! graph, loop search against older submaps, confirmed closures into the graph, and the
//! optimisation. Plain synchronous code, deterministic: no clock, no threads, no randomness.

use drivers::{relative_pose, LaserScan, Pose2};
use nalgebra::Matrix3;
use serde::Serialize;

use super::closure::{self, Candidate, Miss, Query, SubmapKeyframes};
use super::optimize::{Levenberg, OptimizeReport};
use super::params::SlamParams;
use super::pose_graph::{diagonal_information, Edge, EdgeKind, PoseGraph};
use super::submaps::Submaps;
use crate::localization::{scan_points, LocalizationParams, Localizer, ScanMatcher};
use crate::map::grid::OccupancyParams;

/// Counts over a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct SlamStats {
    pub scans: u64,
    /// Scans local SLAM matched against a submap, and those it placed by odometry (a
    /// failed match).
    pub matched: u64,
    pub match_failed: u64,
    pub keyframes: u64,
    pub submaps: u64,
    /// Wide searches run, and what came of them.
    pub searches: u64,
    pub no_match: u64,
    pub refinement_failed: u64,
    pub candidates: u64,
    /// Closures in the graph; candidates no later one confirmed; closures the optimisation
    /// check took out again.
    pub closures: u64,
    pub unconfirmed: u64,
    pub rejected_after_optimization: u64,
    pub optimizations: u64,
    /// Keyframes the submaps could not grow to hold.
    pub refused_keyframes: u64,
}

/// What one scan gave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlamStep {
    /// The scan's pose in the local SLAM frame (submaps' frame).
    pub pose_in_local: Pose2,
    /// The scan's pose in the graph's frame, with the latest optimisation.
    pub pose_in_map: Pose2,
    /// The latest keyframe at or before this scan: the scan's final pose is
    /// `node ∘ (node_in_local⁻¹ ∘ pose_in_local)` (see [`Slam::pose_in_map`]).
    pub node: Option<usize>,
    pub optimized: Option<OptimizeReport>,
}

#[derive(Debug, Clone)]
struct Keyframe {
    pose_in_local: Pose2,
    points: Vec<[f64; 2]>,
}

#[derive(Debug, Clone)]
pub struct Slam {
    params: SlamParams,
    refine_params: LocalizationParams,
    localizer: Localizer,
    /// The refinement's matchers, one per submap searched lately (most recent last): a
    /// finished submap never changes, so the next keyframes' searches against it reuse its
    /// fields, also when each keyframe searches several submaps in turn.
    matchers: Vec<(usize, ScanMatcher)>,
    submaps: Submaps,
    graph: PoseGraph,
    keyframes: Vec<Keyframe>,
    /// `map_from_local`, from the latest keyframe's graph pose.
    map_from_local: Pose2,
    /// Candidates waiting for a second, agreeing one.
    pending: Vec<Candidate>,
    /// Confirmed closures that hardly move the graph, waiting to be optimised together.
    batch: Vec<Candidate>,
    /// A confirmed closure in the batch moves the robot more: optimise at once.
    batch_urgent: bool,
    /// The optimisation under way, a few iterations per scan.
    running: Option<Running>,
    /// The keyframes' poses before the latest optimisation that moved them, until taken.
    moved_from: Option<Vec<Pose2>>,
    /// Local-frame travel since the latest closure entered the graph: how far the estimate
    /// may have drifted from the older submaps, which sizes the search window.
    travel_since_closure_m: f64,
    stats: SlamStats,
}

/// An optimisation under way: its run over the graph as it was when it began (the closures
/// included), the closures it tries, where their edges sit in the graph, and whether it is
/// the second try with the closures the first one kept.
#[derive(Debug, Clone)]
struct Running {
    run: Levenberg,
    closures: Vec<Candidate>,
    edges_from: usize,
    retry: bool,
}

/// Points kept per keyframe for the loop search.
const KEYFRAME_POINTS: usize = 180;

impl Slam {
    pub fn new(
        params: SlamParams,
        localization: LocalizationParams,
        grid: OccupancyParams,
    ) -> Self {
        // The SLAM's own localiser matches against the submaps whatever mode it was given.
        let localization = LocalizationParams {
            mode: crate::localization::LocalizationMode::ScanMatching,
            ..localization
        };
        let refine_params = LocalizationParams {
            search_xy_m: 0.1,
            search_theta_rad: 0.05,
            ..localization
        };
        Self {
            submaps: Submaps::new(
                grid,
                params.submap_travel_m,
                params.submap_keyframes,
                params.levels,
                params.cache_submaps,
            ),
            params,
            refine_params,
            localizer: Localizer::new(localization),
            matchers: Vec::new(),
            graph: PoseGraph::default(),
            keyframes: Vec::new(),
            map_from_local: Pose2::default(),
            pending: Vec::new(),
            batch: Vec::new(),
            batch_urgent: false,
            running: None,
            moved_from: None,
            travel_since_closure_m: 0.0,
            stats: SlamStats::default(),
        }
    }

    /// The keyframes' poses before the latest optimisation (once per optimisation; with
    /// [`graph`](Self::graph)'s nodes, what everything placed in the map must follow).
    pub fn take_moved_from(&mut self) -> Option<Vec<Pose2>> {
        self.moved_from.take()
    }

    /// The correction odometry needs now: `pose_in_map = map_from_odom ∘ pose_in_odom`.
    pub fn map_from_odom(&self) -> Pose2 {
        self.map_from_local.compose(&self.localizer.map_from_odom())
    }

    /// Covariance (x, y, θ) of the latest pose against the map around it: the front end's,
    /// from its last match against the submaps (and odometry since), turned into the graph's
    /// frame. Not the pose's uncertainty in the building, which the pose graph bounds.
    pub fn covariance(&self) -> Matrix3<f64> {
        let local = self.localizer.covariance();
        let (s, c) = self.map_from_local.theta.sin_cos();
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
        r * local * r.transpose()
    }

    pub fn stats(&self) -> SlamStats {
        let local = self.localizer.stats();
        SlamStats {
            matched: local.matched,
            match_failed: local.failed,
            ..self.stats
        }
    }

    pub fn graph(&self) -> &PoseGraph {
        &self.graph
    }

    pub fn localizer(&self) -> &Localizer {
        &self.localizer
    }

    /// The final pose of a scan that `step` reported, with the graph as it is now.
    pub fn pose_in_map(&self, step: &SlamStep) -> Pose2 {
        match step
            .node
            .and_then(|n| Some((self.graph.nodes().get(n)?, self.keyframes.get(n)?)))
        {
            Some((node, keyframe)) => {
                node.compose(&relative_pose(&keyframe.pose_in_local, &step.pose_in_local))
            }
            None => self.map_from_local.compose(&step.pose_in_local),
        }
    }

    pub fn add_scan(&mut self, scan: &LaserScan) -> SlamStep {
        self.stats.scans += 1;
        let empty = crate::map::grid::OccupancyGrid::new(OccupancyParams::default());
        let (grid, version) = self
            .submaps
            .matching_grid(self.params.match_map_refresh_keyframes)
            .unwrap_or((&empty, u64::MAX));
        let pose_in_local = self.localizer.localize_versioned(scan, grid, Some(version));
        let last = self.keyframes.last().map(|k| k.pose_in_local);
        let is_keyframe = match last {
            None => true,
            Some(prev) => {
                let d = relative_pose(&prev, &pose_in_local);
                d.x.hypot(d.y) >= self.params.keyframe_travel_m
                    || drivers::wrap_angle(d.theta).abs() >= self.params.keyframe_turn_rad
            }
        };
        if !is_keyframe {
            let optimized = self.advance();
            return SlamStep {
                pose_in_local,
                pose_in_map: self.map_from_local.compose(&pose_in_local),
                node: self.keyframes.len().checked_sub(1),
                optimized,
            };
        }
        let estimate = self.map_from_local.compose(&pose_in_local);
        let Ok(node) = self.graph.add_node(estimate) else {
            // A non-finite pose: the scan is not a keyframe (the localizer refuses such input
            // upstream; this keeps the graph clean whatever comes).
            return SlamStep {
                pose_in_local,
                pose_in_map: estimate,
                node: self.keyframes.len().checked_sub(1),
                optimized: None,
            };
        };
        if let Some(prev) = last {
            let _ = self
                .graph
                .add_edge(self.sequential_edge(node, &prev, &pose_in_local));
        }
        self.stats.keyframes += 1;
        let points = scan_points(scan, self.refine_params.max_range_m, KEYFRAME_POINTS);
        self.keyframes.push(Keyframe {
            pose_in_local,
            points,
        });
        if self.submaps.insert(node, &pose_in_local, scan).is_err() {
            self.stats.refused_keyframes += 1;
        }
        self.stats.submaps = self.submaps.all().len() as u64;
        let found = self.search_loops(node);
        self.admit(found);
        let optimized = self.advance();
        let map_pose = self.graph.nodes()[node];
        self.map_from_local = map_pose.compose(&closure::inverse(&pose_in_local));
        SlamStep {
            pose_in_local,
            pose_in_map: map_pose,
            node: Some(node),
            optimized,
        }
    }

    fn sequential_edge(&self, node: usize, prev: &Pose2, now: &Pose2) -> Edge {
        let p = &self.params;
        let z = relative_pose(prev, now);
        let d = z.x.hypot(z.y);
        let turn = drivers::wrap_angle(z.theta).abs();
        Edge {
            from: node - 1,
            to: node,
            measurement: z,
            information: diagonal_information(
                p.sequential_sigma_xy_m + p.sequential_sigma_xy_per_m * d,
                p.sequential_sigma_theta_rad
                    + p.sequential_sigma_theta_per_rad * turn
                    + p.sequential_sigma_theta_per_m * d,
            ),
            kind: EdgeKind::Sequential,
        }
    }

    /// Wide searches of keyframe `node` against the nearest finished submaps that are not
    /// its recent past.
    fn search_loops(&mut self, node: usize) -> Vec<Candidate> {
        let estimate = self.graph.nodes()[node];
        // The active submaps and the one finished last are the robot's recent past, what
        // local SLAM matched against: not loops.
        let recent_from = self
            .submaps
            .oldest_active()
            .unwrap_or(self.submaps.all().len())
            .saturating_sub(1);
        let mut near: Vec<(f64, usize)> = self
            .submaps
            .all()
            .iter()
            .enumerate()
            .filter(|(id, s)| s.finished && *id < recent_from)
            .filter_map(|(id, s)| {
                let anchor = *self.graph.nodes().get(s.anchor)?;
                let c = s.centre_in_local();
                let centre = anchor.compose(&relative_pose(
                    &s.anchor_in_local,
                    &Pose2::new(c[0], c[1], s.anchor_in_local.theta),
                ));
                let d = centre.distance_to(&estimate);
                (d <= self.params.search_radius_m).then_some((d, id))
            })
            .collect();
        near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let points = std::mem::take(&mut self.keyframes[node].points);
        let query = Query {
            node,
            points: &points,
            estimate,
            window: self.params.window_for(self.travel_since_closure_m),
        };
        let mut found = Vec::new();
        for (_, id) in near.into_iter().take(self.params.max_searches) {
            self.stats.searches += 1;
            let Some(submap) = self.submaps.all().get(id) else {
                continue;
            };
            // The submap's keyframes a closure may be tied to: all of them, or its anchor.
            let last = match self.params.closure_from_nearest_keyframe {
                true => submap.last_node.min(node),
                false => submap.anchor,
            };
            let first = submap.anchor;
            let poses_in_local: Vec<Pose2> = self.keyframes[first..=last.max(first)]
                .iter()
                .map(|k| k.pose_in_local)
                .collect();
            let keyframes = SubmapKeyframes {
                first,
                poses_in_local: &poses_in_local,
                graph: self.graph.nodes(),
            };
            match closure::search(
                &self.params,
                &self.refine_params,
                matcher_for(&mut self.matchers, id, self.params.max_searches),
                &mut self.submaps,
                id,
                &keyframes,
                &query,
            ) {
                Ok(c) => {
                    self.stats.candidates += 1;
                    found.push(c);
                    if found.len() >= self.params.closures_per_keyframe {
                        break;
                    }
                }
                Err(Miss::NoMatch) => self.stats.no_match += 1,
                Err(Miss::Refinement) => self.stats.refinement_failed += 1,
            }
        }
        self.keyframes[node].points = points;
        found
    }

    /// Puts confirmed candidates into the graph and optimises. A candidate is confirmed by
    /// the graph (it hardly moves the robot) or by another candidate that agrees with it;
    /// the rest wait a few keyframes for one.
    fn admit(&mut self, found: Vec<Candidate>) {
        let p = self.params;
        let newest = self.keyframes.len().saturating_sub(1);
        let before = self.pending.len();
        self.pending
            .retain(|c| c.node + p.confirm_keyframes >= newest);
        self.stats.unconfirmed += (before - self.pending.len()) as u64;
        let mut urgent = false;
        for c in found {
            let (m, rad) = c.innovation();
            let small = m <= p.agree_xy_m && rad <= p.agree_theta_rad;
            let partners: Vec<usize> = (0..self.pending.len())
                .filter(|&i| {
                    self.pending[i].agrees_with(&c, &p) && c.agrees_with(&self.pending[i], &p)
                })
                .collect();
            if small {
                self.batch.push(c);
            } else if !partners.is_empty() {
                for &i in partners.iter().rev() {
                    self.batch.push(self.pending.remove(i));
                }
                self.batch.push(c);
                urgent = true;
            } else {
                self.pending.push(c);
            }
        }
        self.batch_urgent |= urgent;
        self.start_if_due();
    }

    /// Starts optimising the batch when it is due and no optimisation is under way.
    /// Closures that agree with the graph change it little: they wait for company, so that
    /// the graph is optimised once per `optimize_batch` of them, not per keyframe.
    fn start_if_due(&mut self) {
        let due = !self.batch.is_empty()
            && (self.batch_urgent || self.batch.len() >= self.params.optimize_batch);
        if self.running.is_some() || !due {
            return;
        }
        self.batch_urgent = false;
        let closures = std::mem::take(&mut self.batch);
        self.start(closures, false);
    }

    /// Adds `closures` to the graph and starts optimising it.
    fn start(&mut self, closures: Vec<Candidate>, retry: bool) {
        let edges_from = self.graph.edges().len();
        for c in &closures {
            let _ = self.graph.add_edge(c.edge);
        }
        self.stats.optimizations += 1;
        self.running = Some(Running {
            run: Levenberg::new(
                self.graph.nodes().to_vec(),
                self.graph.edges().to_vec(),
                &self.params.optimizer,
            ),
            closures,
            edges_from,
            retry,
        });
    }

    /// Spends this scan's iterations (`optimize_iterations_per_scan`) on the optimisation
    /// under way, puts its result into the graph once it is done, and starts the next when
    /// the batch is due.
    fn advance(&mut self) -> Option<OptimizeReport> {
        let budget = match self.params.optimize_iterations_per_scan {
            0 => usize::MAX,
            n => n,
        };
        let report = self.spend(budget);
        if self.running.is_none() {
            self.start_if_due();
        }
        report
    }

    /// Runs the optimisation under way and any retry it leads to, at most `budget`
    /// iterations in all; the report of the last one concluded.
    fn spend(&mut self, mut budget: usize) -> Option<OptimizeReport> {
        let mut report = None;
        while let Some(running) = self.running.as_mut() {
            if !running.run.is_done() {
                if budget == 0 {
                    break;
                }
                budget -= 1;
                running.run.iterate();
                continue;
            }
            if let Some(r) = self.conclude() {
                report = Some(r);
            }
        }
        report
    }

    /// A finished run: takes out any closure whose χ² stays above the limit (then the graph,
    /// never changed by the run, is optimised again with the rest), or moves the graph's
    /// nodes to the run's; nodes added since it began follow the last one it knew.
    fn conclude(&mut self) -> Option<OptimizeReport> {
        let Running {
            run,
            closures,
            edges_from,
            retry,
        } = self.running.take()?;
        let (optimized, report) = run.finish();
        // Once the graph moved or was tried, waiting candidates no longer compare with it.
        self.pending.clear();
        let keep: Vec<Candidate> = closures
            .iter()
            .filter(|c| {
                retry
                    || c.edge.chi2(&optimized[c.edge.from], &optimized[c.edge.to])
                        <= self.params.max_closure_chi2
            })
            .copied()
            .collect();
        if keep.len() < closures.len() || report.failed {
            self.stats.rejected_after_optimization += (closures.len() - keep.len()) as u64;
            self.graph
                .remove_edges(edges_from..edges_from + closures.len());
            if !keep.is_empty() && !report.failed && !retry {
                self.start(keep, true);
            }
            return None;
        }
        self.stats.closures += keep.len() as u64;
        self.travel_since_closure_m = 0.0;
        let before = self.graph.nodes().to_vec();
        let known = optimized.len();
        let mut after = optimized;
        if let (Some(old_last), Some(new_last)) = (before.get(known.wrapping_sub(1)), after.last())
        {
            let new_last = *new_last;
            after.extend(
                before[known..]
                    .iter()
                    .map(|p| new_last.compose(&relative_pose(old_last, p))),
            );
        }
        self.graph.set_nodes(after);
        if let (Some(node), Some(keyframe)) = (self.graph.nodes().last(), self.keyframes.last()) {
            self.map_from_local = node.compose(&closure::inverse(&keyframe.pose_in_local));
        }
        self.moved_from = Some(before);
        Some(report)
    }

    /// Finishes the optimisation under way and optimises the closures still waiting in the
    /// batch (at the end of a run, or before the trajectory is read).
    pub fn flush(&mut self) -> Option<OptimizeReport> {
        let report = self.spend(usize::MAX);
        // Whatever waits in the batch is due now.
        self.batch_urgent = !self.batch.is_empty();
        self.start_if_due();
        self.spend(usize::MAX).or(report)
    }

    #[cfg(test)]
    pub(crate) fn submaps(&self) -> &Submaps {
        &self.submaps
    }

    /// Offers a closure as if the search had found it (tests: an injected false closure).
    #[cfg(test)]
    pub(crate) fn offer(&mut self, found: Vec<Candidate>) -> Option<OptimizeReport> {
        self.admit(found);
        self.spend(usize::MAX)
    }
}

/// The matcher kept for submap `id`, made (dropping the least recently used past `keep`) if
/// there is none.
fn matcher_for(
    matchers: &mut Vec<(usize, ScanMatcher)>,
    id: usize,
    keep: usize,
) -> &mut ScanMatcher {
    let entry = match matchers.iter().position(|(s, _)| *s == id) {
        Some(at) => matchers.remove(at),
        None => {
            if matchers.len() >= keep.max(1) {
                matchers.remove(0);
            }
            (id, ScanMatcher::default())
        }
    };
    matchers.push(entry);
    let last = matchers.len() - 1;
    &mut matchers[last].1
}
