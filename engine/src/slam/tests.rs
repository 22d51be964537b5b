//! `Slam` on a hand-made building: a ring corridor around a block, driven twice with
//! drifting odometry, scans ray-cast from the true poses.

use drivers::{relative_pose, LaserScan, Pose2};

use super::*;
use crate::localization::LocalizationParams;
use crate::map::grid::OccupancyParams;

/// Walls of a 16 × 10 m floor with a 8 × 4 m block in the middle (a ring corridor 3-4 m
/// wide), and notches along the outer walls so that no stretch is a featureless corridor.
fn walls() -> Vec<[[f64; 2]; 2]> {
    let mut w = vec![
        [[0.0, 0.0], [16.0, 0.0]],
        [[16.0, 0.0], [16.0, 10.0]],
        [[16.0, 10.0], [0.0, 10.0]],
        [[0.0, 10.0], [0.0, 0.0]],
        [[4.0, 3.0], [12.0, 3.0]],
        [[12.0, 3.0], [12.0, 7.0]],
        [[12.0, 7.0], [4.0, 7.0]],
        [[4.0, 7.0], [4.0, 3.0]],
    ];
    // Boxes of 0.4 × 0.4 m against the walls, irregularly spaced.
    for (x, y) in [
        (2.3, 0.0),
        (6.1, 0.0),
        (9.7, 0.0),
        (13.2, 0.0),
        (2.9, 9.6),
        (7.4, 9.6),
        (11.8, 9.6),
        (0.0, 2.6),
        (0.0, 6.9),
        (15.6, 4.1),
        (15.6, 7.7),
        (6.5, 2.6),
        (9.0, 7.0),
        (4.0, 5.2),
        (11.6, 4.4),
    ] {
        let (x1, y1) = (x + 0.4, y + 0.4);
        w.extend([
            [[x, y], [x1, y]],
            [[x1, y], [x1, y1]],
            [[x1, y1], [x, y1]],
            [[x, y1], [x, y]],
        ]);
    }
    w
}

fn cast(walls: &[[[f64; 2]; 2]], o: [f64; 2], d: [f64; 2], max_m: f64) -> f64 {
    let mut best = f64::INFINITY;
    for [a, b] in walls {
        let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
        let den = d[0] * ey - d[1] * ex;
        if den.abs() < 1e-12 {
            continue;
        }
        let (wx, wy) = (a[0] - o[0], a[1] - o[1]);
        let t = (wx * ey - wy * ex) / den;
        let u = (wx * d[1] - wy * d[0]) / den;
        if t > 0.0 && (0.0..=1.0).contains(&u) {
            best = best.min(t);
        }
    }
    if best <= max_m {
        best
    } else {
        f64::INFINITY
    }
}

/// A scan from `truth` with seeded Gaussian range noise of 3 cm (the laser's, so that
/// local SLAM drifts as a real one does).
fn scan_at(
    walls: &[[[f64; 2]; 2]],
    truth: &Pose2,
    pose_in_odom: Pose2,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> LaserScan {
    use rand_distr::Distribution;
    let noise = rand_distr::Normal::new(0.0, 0.03).expect("a valid sigma");
    let n = 360;
    let inc = 2.0 * std::f64::consts::PI / n as f64;
    let ranges = (0..n)
        .map(|i| {
            let a = truth.theta - std::f64::consts::PI + i as f64 * inc;
            (cast(walls, [truth.x, truth.y], [a.cos(), a.sin()], 12.0) + noise.sample(rng)) as f32
        })
        .collect();
    LaserScan {
        stamp_s: 0.0,
        pose_in_odom,
        laser_in_robot: Pose2::default(),
        angle_min_rad: -std::f64::consts::PI,
        angle_increment_rad: inc,
        range_min_m: 0.05,
        range_max_m: 12.0,
        ranges_m: ranges,
    }
}

/// Two laps of the ring's centre line, 0.1 m a step, turning on the spot at the corners.
fn laps() -> Vec<Pose2> {
    let corners: [[f64; 2]; 4] = [[2.0, 1.5], [14.0, 1.5], [14.0, 8.5], [2.0, 8.5]];
    let mut poses = Vec::new();
    for _ in 0..2 {
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
            let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.1).round() as usize;
            for s in 0..steps {
                let f = s as f64 / steps as f64;
                poses.push(Pose2::new(
                    a[0] + f * (b[0] - a[0]),
                    a[1] + f * (b[1] - a[1]),
                    heading,
                ));
            }
        }
    }
    poses
}

/// Odometry that over-turns by 5 % and drifts 0.02 rad per metre.
fn drifting(truth: &[Pose2]) -> Vec<Pose2> {
    let mut odom = vec![truth[0]];
    for k in 1..truth.len() {
        let d = relative_pose(&truth[k - 1], &truth[k]);
        let drifted = Pose2::new(d.x, d.y, d.theta * 1.05 + 0.02 * d.x.hypot(d.y));
        let next = odom[k - 1].compose(&drifted);
        odom.push(next);
    }
    odom
}

fn rms(a: &[Pose2], b: &[Pose2]) -> f64 {
    (a.iter()
        .zip(b)
        .map(|(p, q)| p.distance_to(q).powi(2))
        .sum::<f64>()
        / a.len() as f64)
        .sqrt()
}

fn run(params: SlamParams) -> (Slam, Vec<SlamStep>, Vec<Pose2>) {
    let walls = walls();
    let truth = laps();
    let odom = drifting(&truth);
    let mut slam = Slam::new(
        params,
        LocalizationParams::default(),
        OccupancyParams::default(),
    );
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(7);
    let steps = truth
        .iter()
        .zip(&odom)
        .map(|(t, o)| slam.add_scan(&scan_at(&walls, t, *o, &mut rng)))
        .collect();
    slam.flush();
    (slam, steps, truth)
}

/// How far apart the two laps' estimates of the same true pose are, beyond what the truth
/// has (RMS over the second lap, metres): the map's inconsistency where the loop closes.
fn lap_inconsistency(estimate: &[Pose2], truth: &[Pose2]) -> f64 {
    let lap = truth.len() / 2;
    let errors: Vec<f64> = (0..lap)
        .map(|k| {
            let (e, t) = (
                relative_pose(&estimate[k], &estimate[k + lap]),
                relative_pose(&truth[k], &truth[k + lap]),
            );
            (e.x - t.x).hypot(e.y - t.y)
        })
        .collect();
    (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt()
}

/// Submaps of 6 m, so that local SLAM cannot hold the 40 m ring in one and the laps
/// agree only through closures.
fn short_submaps() -> SlamParams {
    SlamParams {
        submap_travel_m: 6.0,
        ..SlamParams::default()
    }
}

#[test]
fn a_ring_driven_twice_closes_its_loop_to_within_a_cell() {
    let (slam, steps, truth) = run(short_submaps());
    let stats = slam.stats();
    assert!(stats.closures > 0, "{stats:?}");
    let closed: Vec<Pose2> = steps.iter().map(|s| slam.pose_in_map(s)).collect();
    let (_, open_steps, _) = run(SlamParams {
        max_searches: 0,
        ..short_submaps()
    });
    let open: Vec<Pose2> = open_steps.iter().map(|s| s.pose_in_map).collect();
    let (closed_m, open_m) = (
        lap_inconsistency(&closed, &truth),
        lap_inconsistency(&open, &truth),
    );
    // A cell is 5 cm: where the robot passes again the map agrees with itself to within one.
    assert!(
        closed_m < 0.05,
        "laps {closed_m} m apart (open loop {open_m} m), {stats:?}"
    );
    assert!(
        open_m > 2.0 * closed_m,
        "closed {closed_m} m, open loop {open_m} m"
    );
    assert!(rms(&closed, &truth) <= rms(&open, &truth) + 0.005);
}

#[test]
fn closures_tied_to_the_nearest_keyframe_close_the_ring_too() {
    let params = SlamParams {
        closure_from_nearest_keyframe: true,
        ..short_submaps()
    };
    let (slam, steps, truth) = run(params);
    let stats = slam.stats();
    assert!(stats.closures > 0, "{stats:?}");
    // Some closure starts at a keyframe that is not its submap's first.
    let anchors: Vec<usize> = slam.submaps().all().iter().map(|s| s.anchor).collect();
    assert!(
        slam.graph()
            .edges()
            .iter()
            .any(|e| e.kind == EdgeKind::LoopClosure && !anchors.contains(&e.from)),
        "every closure came from an anchor"
    );
    let closed: Vec<Pose2> = steps.iter().map(|s| slam.pose_in_map(s)).collect();
    let laps_m = lap_inconsistency(&closed, &truth);
    assert!(laps_m < 0.05, "laps {laps_m} m apart, {stats:?}");
}

/// An optimisation spread over scans, one iteration each, closes the ring as one run at
/// once does: no scan pays for more than one iteration, and the keyframes added while it ran
/// follow the corrected ones.
#[test]
fn an_optimisation_spread_over_scans_closes_the_ring_as_one_at_once_does() {
    let at_once = SlamParams {
        optimize_iterations_per_scan: 0,
        ..short_submaps()
    };
    let spread = SlamParams {
        optimize_iterations_per_scan: 1,
        ..short_submaps()
    };
    let (slam_once, steps_once, truth) = run(at_once);
    let (slam, steps, _) = run(spread);
    let once: Vec<Pose2> = steps_once
        .iter()
        .map(|s| slam_once.pose_in_map(s))
        .collect();
    let closed: Vec<Pose2> = steps.iter().map(|s| slam.pose_in_map(s)).collect();
    let (once_m, spread_m) = (
        lap_inconsistency(&once, &truth),
        lap_inconsistency(&closed, &truth),
    );
    assert!(slam.stats().closures > 0, "{:?}", slam.stats());
    assert!(
        spread_m < 0.05,
        "laps {spread_m} m apart (at once {once_m} m)"
    );
    // Some optimisation ran over several scans: a report of more iterations than a scan may
    // spend came out of a step.
    assert!(
        steps
            .iter()
            .filter_map(|s| s.optimized)
            .any(|r| r.iterations > 1),
        "every optimisation converged within one scan"
    );
    // Online, each scan's pose comes from the graph as corrected so far: never a jump of
    // more than the robot's step plus a correction (no keyframe left behind at its old pose).
    let worst_m = steps
        .windows(2)
        .map(|w| w[0].pose_in_map.distance_to(&w[1].pose_in_map))
        .fold(0.0_f64, f64::max);
    assert!(worst_m < 1.0, "an online pose jumped {worst_m} m");
}

/// A closure that puts the robot 1.5 m from where it is, twice so that the two confirm
/// each other, after the loop has closed: the optimisation check takes them out and the
/// graph is as it was, node for node.
#[test]
fn an_injected_false_closure_is_rejected_and_the_map_stays_as_it_was() {
    let (mut slam, _, _) = run(short_submaps());
    let before = slam.graph().nodes().to_vec();
    let edges_before = slam.graph().edges().len();
    let rejected_before = slam.stats().rejected_after_optimization;
    let last = before.len() - 1;
    let make = |node: usize| {
        let estimate = before[node];
        let wrong = estimate.compose(&Pose2::new(1.5, 0.0, 0.0));
        Candidate {
            node,
            submap: 0,
            edge: Edge {
                from: 0,
                to: node,
                measurement: relative_pose(&before[0], &wrong),
                information: diagonal_information(0.05, 0.01),
                kind: EdgeKind::LoopClosure,
            },
            corrected: wrong,
            estimate,
            score: 0.9,
        }
    };
    assert!(slam.offer(vec![make(last - 1), make(last)]).is_none());
    assert_eq!(slam.graph().edges().len(), edges_before);
    assert_eq!(slam.graph().nodes(), &before[..]);
    assert_eq!(
        slam.stats().rejected_after_optimization,
        rejected_before + 2
    );
    // Alone, unconfirmed, it waits and never enters.
    let mut alone = slam.clone();
    assert!(alone.offer(vec![make(last)]).is_none());
    assert_eq!(alone.graph().nodes(), &before[..]);
}

#[test]
fn the_same_scans_give_the_same_graph() {
    let (a, _, _) = run(SlamParams::default());
    let (b, _, _) = run(SlamParams::default());
    assert_eq!(a.graph().nodes(), b.graph().nodes());
    assert_eq!(a.stats(), b.stats());
}

#[test]
fn default_params_are_valid_and_bad_ones_are_named() {
    assert_eq!(SlamParams::default().validate(), Ok(()));
    let bad = SlamParams {
        window_xy_m: f64::NAN,
        ..SlamParams::default()
    };
    assert!(bad.validate().unwrap_err().contains("window_xy_m"));
}
