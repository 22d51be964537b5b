//! Sparse nonlinear least squares on the pose graph: Levenberg-Marquardt over (x, y, θ) of
//! every node but the first (the gauge), loop closures under a Huber kernel (iteratively
//! reweighted), the normal equations factored by a sparse Cholesky over the poses' 3×3
//! blocks (`block_cholesky.rs`) in a minimum-degree order (`ordering.rs`).
//!
//! Why our own Levenberg-Marquardt and not a factor-graph crate: `factrs` and `tiny-solver`
//! bring `faer` and its build time (CI has 2 cores and a budget), while a planar pose graph
//! needs one residual type whose Jacobians fit in twenty lines; nalgebra is already the
//! engine's linear algebra.

use drivers::Pose2;
use nalgebra::{Matrix2x3, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::block_cholesky::{BlockCholesky, BlockMatrix, BlockPattern};
use super::ordering::minimum_degree;
use super::pose_graph::{Edge, EdgeKind, PoseGraph};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimizerParams {
    /// Levenberg-Marquardt iterations at most. Default 10.
    pub max_iterations: usize,
    /// The Huber kernel's width on a loop closure's Mahalanobis distance. Default 1 (a
    /// closure more than one sigma off counts linearly, not quadratically).
    pub huber_k: f64,
    /// Stop when the cost falls by less than this fraction in an iteration. Default 1e-4.
    pub relative_tolerance: f64,
}

impl Default for OptimizerParams {
    fn default() -> Self {
        Self {
            max_iterations: 10,
            huber_k: 1.0,
            relative_tolerance: 1e-4,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OptimizeReport {
    pub iterations: usize,
    pub initial_cost: f64,
    pub final_cost: f64,
    /// Whether a factorisation failed (the graph is left as the last good step made it).
    pub failed: bool,
}

/// The robust cost of an edge's χ²: quadratic for sequential edges, Huber for closures.
fn robust(edge: &Edge, chi2: f64, k: f64) -> (f64, f64) {
    if edge.kind == EdgeKind::Sequential || chi2 <= k * k {
        (chi2, 1.0)
    } else {
        let r = chi2.sqrt();
        (2.0 * k * r - k * k, k / r)
    }
}

fn cost(graph_nodes: &[Pose2], edges: &[Edge], k: f64) -> f64 {
    edges
        .iter()
        .map(|e| robust(e, e.chi2(&graph_nodes[e.from], &graph_nodes[e.to]), k).0)
        .sum()
}

/// Jacobians of [`Edge::residual`] with respect to `from` and `to` (x, y, θ each).
fn jacobians(edge: &Edge, from: &Pose2, to: &Pose2) -> (Matrix3<f64>, Matrix3<f64>) {
    let (si, ci) = from.theta.sin_cos();
    let (sz, cz) = edge.measurement.theta.sin_cos();
    let rz_t = nalgebra::Matrix2::new(cz, sz, -sz, cz);
    let ri_t = nalgebra::Matrix2::new(ci, si, -si, ci);
    let dri_t = nalgebra::Matrix2::new(-si, ci, -ci, -si);
    let d = nalgebra::Vector2::new(to.x - from.x, to.y - from.y);
    let rot = rz_t * ri_t;
    let dtheta = rz_t * dri_t * d;
    let mut a = Matrix3::zeros();
    let mut b = Matrix3::zeros();
    let top_a: Matrix2x3<f64> = Matrix2x3::new(
        -rot[(0, 0)],
        -rot[(0, 1)],
        dtheta.x,
        -rot[(1, 0)],
        -rot[(1, 1)],
        dtheta.y,
    );
    let top_b: Matrix2x3<f64> =
        Matrix2x3::new(rot[(0, 0)], rot[(0, 1)], 0.0, rot[(1, 0)], rot[(1, 1)], 0.0);
    a.fixed_view_mut::<2, 3>(0, 0).copy_from(&top_a);
    b.fixed_view_mut::<2, 3>(0, 0).copy_from(&top_b);
    a[(2, 2)] = -1.0;
    b[(2, 2)] = 1.0;
    (a, b)
}

/// Optimises `graph`'s node poses in place.
pub fn optimize(graph: &mut PoseGraph, params: &OptimizerParams) -> OptimizeReport {
    let mut run = Levenberg::new(graph.nodes().to_vec(), graph.edges().to_vec(), params);
    while run.iterate() {}
    let (nodes, report) = run.finish();
    graph.set_nodes(nodes);
    report
}

/// A Levenberg-Marquardt run that can be taken one iteration at a time, so that a large
/// graph's optimisation can be spread over several steps of the caller (`Slam`): the nodes
/// and edges are its own copies, and the graph is changed only by whoever reads
/// [`finish`](Self::finish).
#[derive(Debug, Clone)]
pub struct Levenberg {
    nodes: Vec<Pose2>,
    edges: Vec<Edge>,
    params: OptimizerParams,
    /// `position[v]` is variable v's (node v + 1's) block in elimination order.
    position: Vec<usize>,
    pattern: BlockPattern,
    lambda: f64,
    current: f64,
    report: OptimizeReport,
    done: bool,
}

impl Levenberg {
    /// Orders the variables and finds the factor's structure (the same at every iteration).
    pub fn new(nodes: Vec<Pose2>, edges: Vec<Edge>, params: &OptimizerParams) -> Self {
        let n = nodes.len();
        let initial_cost = cost(&nodes, &edges, params.huber_k);
        let report = OptimizeReport {
            iterations: 0,
            initial_cost,
            final_cost: initial_cost,
            failed: false,
        };
        let variables = n.saturating_sub(1);
        let order = minimum_degree(
            variables,
            edges
                .iter()
                .filter(|e| e.from > 0 && e.to > 0)
                .map(|e| (e.from - 1, e.to - 1)),
        );
        let mut position = vec![0usize; variables];
        for (p, &v) in order.iter().enumerate() {
            position[v] = p;
        }
        let mut structure: Vec<Vec<usize>> = vec![Vec::new(); variables];
        for e in &edges {
            if e.from > 0 && e.to > 0 && e.from < n && e.to < n {
                let (i, j) = (position[e.from - 1], position[e.to - 1]);
                structure[i.min(j)].push(i.max(j));
            }
        }
        Self {
            done: n < 2 || edges.is_empty() || params.max_iterations == 0,
            pattern: BlockPattern::new(&structure),
            nodes,
            edges,
            params: *params,
            position,
            lambda: 1e-4,
            current: initial_cost,
            report,
        }
    }

    /// Node `node`'s block, none for the gauge.
    fn block(&self, node: usize) -> Option<usize> {
        (node > 0).then(|| self.position[node - 1])
    }

    /// One iteration; whether another is due.
    pub fn iterate(&mut self) -> bool {
        if self.done {
            return false;
        }
        self.report.iterations += 1;
        let k = self.params.huber_k;
        let n = self.nodes.len();
        let blocks = n - 1;
        // Normal equations H Δ = -g at the current poses, with the closures' IRLS weights.
        let mut diagonal = vec![Matrix3::<f64>::zeros(); n];
        let mut lower: Vec<Vec<(usize, Matrix3<f64>)>> = vec![Vec::new(); blocks];
        let mut gradient = vec![Vector3::<f64>::zeros(); blocks];
        for e in &self.edges {
            let (from, to) = (&self.nodes[e.from], &self.nodes[e.to]);
            let r = e.residual(from, to);
            let chi2 = (r.transpose() * e.information * r)[(0, 0)];
            let (_, w) = robust(e, chi2, k);
            let omega = e.information * w;
            let (a, b) = jacobians(e, from, to);
            let (at_o, bt_o) = (a.transpose() * omega, b.transpose() * omega);
            diagonal[e.from] += at_o * a;
            diagonal[e.to] += bt_o * b;
            if let (Some(i), Some(j)) = (self.block(e.from), self.block(e.to)) {
                // The lower triangle's block (row > column): H_ij = Aᵀ Ω B.
                if i > j {
                    lower[j].push((i, at_o * b));
                } else {
                    lower[i].push((j, bt_o * a));
                }
            }
            for (node, g) in [(e.from, at_o * r), (e.to, bt_o * r)] {
                if let Some(i) = self.block(node) {
                    gradient[i] += g;
                }
            }
        }
        let mut accepted = false;
        // Raise the damping until a step lowers the cost (a few tries, then stop).
        for _ in 0..8 {
            let mut h = BlockMatrix {
                diagonal: vec![Matrix3::zeros(); blocks],
                lower: lower.clone(),
            };
            for (node, d) in diagonal.iter().enumerate().skip(1) {
                let mut damped = *d;
                for c in 0..3 {
                    damped[(c, c)] += self.lambda * d[(c, c)] + 1e-9;
                }
                h.diagonal[self.position[node - 1]] = damped;
            }
            let Some(cholesky) = BlockCholesky::factor(&self.pattern, &h) else {
                self.report.failed = true;
                self.lambda *= 10.0;
                continue;
            };
            let mut step: Vec<Vector3<f64>> = gradient.iter().map(|g| -g).collect();
            cholesky.solve(&mut step);
            let mut trial = self.nodes.clone();
            for (node, pose) in trial.iter_mut().enumerate().skip(1) {
                let d = step[self.position[node - 1]];
                pose.x += d.x;
                pose.y += d.y;
                pose.theta = drivers::wrap_angle(pose.theta + d.z);
            }
            let trial_cost = cost(&trial, &self.edges, k);
            if trial_cost.is_finite() && trial_cost <= self.current {
                self.report.failed = false;
                let gain = (self.current - trial_cost) / self.current.max(1e-12);
                self.nodes = trial;
                self.current = trial_cost;
                self.lambda = (self.lambda * 0.3).max(1e-9);
                accepted = gain > self.params.relative_tolerance;
                break;
            }
            self.lambda *= 10.0;
        }
        self.done = !accepted || self.report.iterations >= self.params.max_iterations;
        !self.done
    }

    /// Whether no iteration is due any more.
    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The optimised poses (as many as were given) and the report.
    pub fn finish(mut self) -> (Vec<Pose2>, OptimizeReport) {
        self.report.final_cost = self.current;
        (self.nodes, self.report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::pose_graph::diagonal_information;
    use drivers::relative_pose;

    fn edge(graph: &PoseGraph, from: usize, to: usize, truth: &[Pose2], kind: EdgeKind) -> Edge {
        let _ = graph;
        Edge {
            from,
            to,
            measurement: relative_pose(&truth[from], &truth[to]),
            information: diagonal_information(0.05, 0.01),
            kind,
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let e = Edge {
            from: 0,
            to: 1,
            measurement: Pose2::new(0.7, -0.2, 0.3),
            information: Matrix3::identity(),
            kind: EdgeKind::Sequential,
        };
        let (from, to) = (Pose2::new(1.0, 2.0, 0.4), Pose2::new(1.5, 2.9, 1.1));
        let (a, b) = jacobians(&e, &from, &to);
        let h = 1e-6;
        for c in 0..3 {
            let mut f = from;
            let mut t = to;
            match c {
                0 => (f.x += h, t.x += h),
                1 => (f.y += h, t.y += h),
                _ => (f.theta += h, t.theta += h),
            };
            let da = (e.residual(&f, &to) - e.residual(&from, &to)) / h;
            let db = (e.residual(&from, &t) - e.residual(&from, &to)) / h;
            for r in 0..3 {
                assert!(
                    (da[r] - a[(r, c)]).abs() < 1e-4,
                    "A[{r},{c}]: {} vs {}",
                    da[r],
                    a[(r, c)]
                );
                assert!(
                    (db[r] - b[(r, c)]).abs() < 1e-4,
                    "B[{r},{c}]: {} vs {}",
                    db[r],
                    b[(r, c)]
                );
            }
        }
    }

    /// A square loop of 4 × 10 m driven with a heading drift: odometry alone ends metres
    /// off; one closure back to the start pulls every node to within a cell of the truth.
    #[test]
    fn a_square_loop_with_known_drift_closes_to_within_a_cell() {
        let mut truth = Vec::new();
        for side in 0..4 {
            for step in 0..20 {
                let (x, y) = match side {
                    0 => (step as f64 * 0.5, 0.0),
                    1 => (10.0, step as f64 * 0.5),
                    2 => (10.0 - step as f64 * 0.5, 10.0),
                    _ => (0.0, 10.0 - step as f64 * 0.5),
                };
                truth.push(Pose2::new(x, y, side as f64 * std::f64::consts::FRAC_PI_2));
            }
        }
        let mut graph = PoseGraph::default();
        // Odometry: every step's true motion with 0.01 rad of heading drift added.
        let mut pose = truth[0];
        graph.add_node(pose).unwrap();
        for k in 1..truth.len() {
            let d = relative_pose(&truth[k - 1], &truth[k]);
            let drifted = Pose2::new(d.x, d.y, d.theta + 0.01);
            pose = pose.compose(&drifted);
            graph.add_node(pose).unwrap();
            graph
                .add_edge(Edge {
                    from: k - 1,
                    to: k,
                    measurement: drifted,
                    information: diagonal_information(0.02, 0.01),
                    kind: EdgeKind::Sequential,
                })
                .unwrap();
        }
        let before = graph
            .nodes()
            .last()
            .unwrap()
            .distance_to(truth.last().unwrap());
        assert!(before > 1.0, "the drift is metres: {before}");
        // The closure: the last node seen from the first, as the truth has it.
        let last = truth.len() - 1;
        graph
            .add_edge(edge(&graph, 0, last, &truth, EdgeKind::LoopClosure))
            .unwrap();
        let report = optimize(&mut graph, &OptimizerParams::default());
        assert!(
            !report.failed && report.final_cost < report.initial_cost,
            "{report:?}"
        );
        let end_error = graph.nodes()[last].distance_to(&truth[last]);
        assert!(end_error < 0.05, "the loop's end is {end_error} m off");
        let worst = graph
            .nodes()
            .iter()
            .zip(&truth)
            .map(|(a, b)| a.distance_to(b))
            .fold(0.0, f64::max);
        // Drift spread over the loop: the worst node is off by the odometry's inconsistency
        // shared out, well under a metre; without the closure it was `before`.
        assert!(
            worst < before / 3.0,
            "worst node {worst} m, drift {before} m"
        );
    }

    #[test]
    fn a_graph_without_edges_is_left_alone() {
        let mut graph = PoseGraph::default();
        graph.add_node(Pose2::new(1.0, 2.0, 0.0)).unwrap();
        graph.add_node(Pose2::new(3.0, 2.0, 0.0)).unwrap();
        let report = optimize(&mut graph, &OptimizerParams::default());
        assert_eq!(report.iterations, 0);
        assert_eq!(graph.nodes()[1], Pose2::new(3.0, 2.0, 0.0));
    }
}
