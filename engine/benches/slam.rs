//! What one pose-graph optimisation costs a mission (`cargo bench -p engine --bench slam`):
//! the optimisation runs inside the engine's step for the scan whose keyframe brought the
//! closures, so its time is the delay it adds to that step and to a decision waiting on it.
//!
//! The graph is a robot's run around a 50 x 30 m corridor loop, one keyframe per 0.2 m (800
//! per lap; 2, 6 and 12 laps: 1,600, 4,800 and 9,600 keyframes, 320 m to 1.9 km of path,
//! what willow.json's 2 km missions make), with odometry that drifts 1 % in heading per metre, sequential edges as
//! `SlamParams` weighs them, and closures from every tenth keyframe of a lap after the first
//! to the same place on the first lap. The graph is optimised once; the bench then adds a
//! batch of 10 new closures at the newest keyframes (`SlamParams::optimize_batch`, what a
//! mission sees) and times the optimisation: its 10 Levenberg-Marquardt iterations, the cap
//! (`OptimizerParams::max_iterations`), since the drift is large enough that none of the
//! three converges sooner; and the first step of the same optimisation spread over scans
//! (`SlamParams::optimize_iterations_per_scan`), the most any one scan pays for it.

// A benchmark: a failed expectation in its setup is a failed run.
#![allow(clippy::expect_used)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use drivers::{relative_pose, Pose2};
use engine::slam::{
    diagonal_information, optimize, Edge, EdgeKind, Levenberg, PoseGraph, SlamParams,
};

const STEP_M: f64 = 0.2;
const LOOP_X_M: f64 = 50.0;
const LOOP_Y_M: f64 = 30.0;

/// The true pose `s` metres along the loop (counter-clockwise from the origin).
fn on_loop(s: f64) -> Pose2 {
    let lap = 2.0 * (LOOP_X_M + LOOP_Y_M);
    let s = s.rem_euclid(lap);
    let half = std::f64::consts::FRAC_PI_2;
    if s < LOOP_X_M {
        Pose2::new(s, 0.0, 0.0)
    } else if s < LOOP_X_M + LOOP_Y_M {
        Pose2::new(LOOP_X_M, s - LOOP_X_M, half)
    } else if s < 2.0 * LOOP_X_M + LOOP_Y_M {
        Pose2::new(LOOP_X_M - (s - LOOP_X_M - LOOP_Y_M), LOOP_Y_M, 2.0 * half)
    } else {
        Pose2::new(0.0, LOOP_Y_M - (s - 2.0 * LOOP_X_M - LOOP_Y_M), -half)
    }
}

fn keyframes_per_lap() -> usize {
    (2.0 * (LOOP_X_M + LOOP_Y_M) / STEP_M).round() as usize
}

/// `laps` of the loop as a graph, optimised once, and the true poses.
fn graph(laps: usize) -> (PoseGraph, Vec<Pose2>) {
    let p = SlamParams::default();
    let n = laps * keyframes_per_lap();
    let truth: Vec<Pose2> = (0..n).map(|i| on_loop(i as f64 * STEP_M)).collect();
    let mut g = PoseGraph::default();
    let mut estimate = truth[0];
    g.add_node(estimate).expect("finite");
    for i in 1..n {
        let z = relative_pose(&truth[i - 1], &truth[i]);
        // Local SLAM's relative motion with a heading drift of 1 % per metre.
        let drifted = Pose2::new(z.x, z.y, z.theta + 0.01 * STEP_M);
        estimate = estimate.compose(&drifted);
        g.add_node(estimate).expect("finite");
        let turn = drivers::wrap_angle(z.theta).abs();
        g.add_edge(Edge {
            from: i - 1,
            to: i,
            measurement: drifted,
            information: diagonal_information(
                p.sequential_sigma_xy_m + p.sequential_sigma_xy_per_m * STEP_M,
                p.sequential_sigma_theta_rad
                    + p.sequential_sigma_theta_per_rad * turn
                    + p.sequential_sigma_theta_per_m * STEP_M,
            ),
            kind: EdgeKind::Sequential,
        })
        .expect("nodes exist");
    }
    let lap = keyframes_per_lap();
    for i in (lap..n).step_by(10) {
        g.add_edge(closure(&truth, i % lap, i))
            .expect("nodes exist");
    }
    optimize(&mut g, &p.optimizer);
    (g, truth)
}

fn closure(truth: &[Pose2], from: usize, to: usize) -> Edge {
    let p = SlamParams::default();
    Edge {
        from,
        to,
        measurement: relative_pose(&truth[from], &truth[to]),
        information: diagonal_information(p.closure_sigma_xy_m, p.closure_sigma_theta_rad),
        kind: EdgeKind::LoopClosure,
    }
}

fn optimisation(c: &mut Criterion) {
    let p = SlamParams::default();
    let lap = keyframes_per_lap();
    let mut group = c.benchmark_group("slam-optimise");
    group.sample_size(10);
    for laps in [2, 6, 12] {
        let (base, truth) = graph(laps);
        let n = base.nodes().len();
        let mut with_batch = base.clone();
        // The newest 10 keyframes each close on the first lap (every other one, as a
        // search that found one closure per keyframe would).
        for i in (n - 2 * p.optimize_batch..n).step_by(2) {
            with_batch
                .add_edge(closure(&truth, i % lap, i))
                .expect("nodes exist");
        }
        group.bench_function(format!("{n}-keyframes/batch-of-10-closures"), |b| {
            b.iter_batched(
                || with_batch.clone(),
                |mut g| black_box(optimize(&mut g, &p.optimizer)),
                BatchSize::LargeInput,
            );
        });
        // What a mission's step pays with the optimisation spread over scans
        // (`optimize_iterations_per_scan`): the dearest step, the run's first, which orders
        // the poses and finds the factor's structure too.
        group.bench_function(format!("{n}-keyframes/first-step-of-a-spread-run"), |b| {
            b.iter_batched(
                || (with_batch.nodes().to_vec(), with_batch.edges().to_vec()),
                |(nodes, edges)| {
                    let mut run = Levenberg::new(nodes, edges, &p.optimizer);
                    for _ in 0..p.optimize_iterations_per_scan {
                        run.iterate();
                    }
                    black_box(run)
                },
                BatchSize::LargeInput,
            );
        });
    }
    group.finish();
}

criterion_group!(benches, optimisation);
criterion_main!(benches);
