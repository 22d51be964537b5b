//! Trajectory accuracy as the SLAM literature reports it: absolute trajectory error raw and
//! after a least-squares rigid alignment, and relative pose error over fixed lengths of
//! travelled path.
//!
//! The relative error follows Kümmerle et al. 2009, "On measuring the accuracy of SLAM
//! algorithms" (Autonomous Robots 27(4)), the benchmark behind the figures published for the
//! Intel, ACES, CSAIL and Freiburg logs (Cartographer's among them): it compares motions, not
//! positions, so an early error does not count again at every later pose the way it does in
//! the absolute error. Kümmerle et al. take their relations from hand-checked scan matches;
//! here they are the ground truth's own poses, so each relation spans a chosen length of
//! travelled path (1 m and 10 m), as distance-based benchmarks do.

use drivers::{relative_pose, wrap_angle, Pose2};
use serde::Serialize;

use super::localization_score::{Ate, AteAccumulator};

/// The short relative-error segment: local consistency (scan-to-scan, odometry drift per metre).
pub const RPE_SHORT_M: f64 = 1.0;
/// The long relative-error segment: room-scale consistency.
pub const RPE_LONG_M: f64 = 10.0;

/// A segment is reached when the travelled path is within this fraction of its length, so
/// that ten 0.1 m steps make the 1 m segment despite rounding (their sum is 0.9999999999999999).
const SEGMENT_TOLERANCE: f64 = 1e-9;

/// Relative pose error over segments of `segment_m` of the true robot's travelled path.
///
/// For every start index i, j is the first index whose true path from i is at least
/// `segment_m`; the error is `delta = (truth_i⁻¹ truth_j)⁻¹ (estimate_i⁻¹ estimate_j)`, the
/// estimate's motion from i to j seen from the true motion's end. Its translation `|delta.xy|`
/// and rotation `|wrap(delta.theta)|` are averaged over all pairs; standard deviations are the
/// population's (divided by `pairs`). Every start index is used, with no stride: the sweep is
/// O(n) (j only moves forward) and keeps no pairs, so 200,000 poses take milliseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RelativeError {
    pub segment_m: f64,
    /// Pairs (i, j) measured: 0 when the true path is shorter than one segment.
    pub pairs: u64,
    pub translation_mean_m: f64,
    pub translation_std_m: f64,
    pub rotation_mean_rad: f64,
    pub rotation_std_rad: f64,
}

/// The accuracy of an estimated trajectory against the true one, pose by pose.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct TrajectoryMetrics {
    /// Absolute trajectory error with no alignment: right when both trajectories start in one
    /// frame (the map frame starts at the true start pose), and then it also counts how far the
    /// whole estimate has turned or slid away.
    pub ate_raw: Ate,
    /// Absolute trajectory error after the rigid motion (rotation and translation, no scale)
    /// that best lays the estimated positions onto the true ones in the least-squares sense
    /// (Horn 1987; Umeyama 1991 without scale). Headings are turned by the same rotation. This
    /// is the figure SLAM papers report as ATE: the shape of the trajectory, whatever its frame.
    pub ate_aligned: Ate,
    /// Relative pose error over 1 m of true path.
    pub rpe_1m: RelativeError,
    /// Relative pose error over 10 m of true path.
    pub rpe_10m: RelativeError,
}

impl TrajectoryMetrics {
    /// The metrics of `estimate` against `truth`, paired by index.
    ///
    /// Trajectories of different lengths are compared over their common prefix (the pairs that
    /// exist); pairs where either pose is not finite are left out, and the relative error then
    /// measures across the gap. Empty input gives zeros with `samples: 0` and `pairs: 0`; a
    /// single pose gives its absolute error (`samples: 1`) and no relative pairs.
    pub fn compute(estimate: &[Pose2], truth: &[Pose2]) -> TrajectoryMetrics {
        let (estimate, truth): (Vec<Pose2>, Vec<Pose2>) = estimate
            .iter()
            .zip(truth)
            .filter(|(e, t)| e.is_finite() && t.is_finite())
            .map(|(e, t)| (*e, *t))
            .unzip();
        let mut raw = AteAccumulator::default();
        let mut aligned = AteAccumulator::default();
        let truth_from_estimate = least_squares_alignment(&estimate, &truth);
        for (e, t) in estimate.iter().zip(&truth) {
            raw.add(e, t);
            aligned.add(&truth_from_estimate.compose(e), t);
        }
        TrajectoryMetrics {
            ate_raw: raw.report(),
            ate_aligned: aligned.report(),
            rpe_1m: relative_error(&estimate, &truth, RPE_SHORT_M),
            rpe_10m: relative_error(&estimate, &truth, RPE_LONG_M),
        }
    }
}

/// The rigid transform `truth_from_estimate` minimising the sum of squared distances between
/// the transformed estimated positions and the true ones: the centroids' offset, and the
/// rotation of the centred positions' cross-covariance (in the plane, one angle: atan2 of
/// their summed cross and dot products). With fewer than two distinct positions the rotation
/// is undetermined and is taken as zero.
fn least_squares_alignment(estimate: &[Pose2], truth: &[Pose2]) -> Pose2 {
    if estimate.is_empty() {
        return Pose2::default();
    }
    let n = estimate.len() as f64;
    let centroid = |poses: &[Pose2]| {
        let (x, y) = poses
            .iter()
            .fold((0.0, 0.0), |(x, y), p| (x + p.x, y + p.y));
        (x / n, y / n)
    };
    let (ex, ey) = centroid(estimate);
    let (tx, ty) = centroid(truth);
    let (mut dot, mut cross) = (0.0, 0.0);
    for (e, t) in estimate.iter().zip(truth) {
        let (ax, ay) = (e.x - ex, e.y - ey);
        let (bx, by) = (t.x - tx, t.y - ty);
        dot += ax * bx + ay * by;
        cross += ax * by - ay * bx;
    }
    // atan2(0, 0) is 0: identical or single positions leave the rotation at zero.
    let theta = cross.atan2(dot);
    let (sin, cos) = theta.sin_cos();
    Pose2::new(
        tx - (cos * ex - sin * ey),
        ty - (sin * ex + cos * ey),
        theta,
    )
}

/// Running mean and variance (Welford's update: no cancellation over long runs).
#[derive(Debug, Clone, Copy, Default)]
struct MeanStd {
    count: u64,
    mean: f64,
    sum_sq_dev: f64,
}

impl MeanStd {
    fn add(&mut self, value: f64) {
        self.count += 1;
        let d = value - self.mean;
        self.mean += d / self.count as f64;
        self.sum_sq_dev += d * (value - self.mean);
    }

    fn std(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            (self.sum_sq_dev / self.count as f64).max(0.0).sqrt()
        }
    }
}

/// The relative error of `estimate` over segments of `segment_m` of `truth`'s path (finite
/// poses, equal lengths): one two-pointer sweep over the true path's prefix lengths.
fn relative_error(estimate: &[Pose2], truth: &[Pose2], segment_m: f64) -> RelativeError {
    let mut path_m = Vec::with_capacity(truth.len());
    let mut travelled_m = 0.0;
    for (k, t) in truth.iter().enumerate() {
        if k > 0 {
            travelled_m += t.distance_to(&truth[k - 1]);
        }
        path_m.push(travelled_m);
    }
    let reach_m = segment_m * (1.0 - SEGMENT_TOLERANCE);
    let (mut translation, mut rotation) = (MeanStd::default(), MeanStd::default());
    let mut j = 0;
    for i in 0..truth.len() {
        // The path from i to a fixed j only shrinks as i grows: j never moves back.
        j = j.max(i + 1);
        while j < truth.len() && path_m[j] - path_m[i] < reach_m {
            j += 1;
        }
        if j >= truth.len() {
            break;
        }
        let true_motion = relative_pose(&truth[i], &truth[j]);
        let estimated_motion = relative_pose(&estimate[i], &estimate[j]);
        let delta = relative_pose(&true_motion, &estimated_motion);
        let (t_m, r_rad) = (delta.x.hypot(delta.y), wrap_angle(delta.theta).abs());
        // Finite poses far apart can still overflow; such a pair says nothing.
        if t_m.is_finite() && r_rad.is_finite() {
            translation.add(t_m);
            rotation.add(r_rad);
        }
    }
    RelativeError {
        segment_m,
        pairs: translation.count,
        translation_mean_m: translation.mean,
        translation_std_m: translation.std(),
        rotation_mean_rad: rotation.mean,
        rotation_std_rad: rotation.std(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path that turns both ways: straight, a left arc, straight, a right arc, in 0.05 m
    /// steps (rotation is then identifiable, and segments cross the turns).
    fn winding_truth() -> Vec<Pose2> {
        let mut pose = Pose2::new(1.0, -2.0, 0.3);
        let mut poses = vec![pose];
        for k in 0..800 {
            let turn_rad = match k / 200 {
                1 => 0.02,
                3 => -0.015,
                _ => 0.0,
            };
            pose = pose.compose(&Pose2::new(0.05, 0.0, turn_rad));
            poses.push(pose);
        }
        poses
    }

    fn straight_line(steps: usize, step_m: f64) -> Vec<Pose2> {
        (0..=steps)
            .map(|k| Pose2::new(k as f64 * step_m, 0.0, 0.0))
            .collect()
    }

    fn assert_zero(rpe: &RelativeError) {
        assert!(rpe.translation_mean_m < 1e-9, "{rpe:?}");
        assert!(rpe.translation_std_m < 1e-9, "{rpe:?}");
        assert!(rpe.rotation_mean_rad < 1e-9, "{rpe:?}");
        assert!(rpe.rotation_std_rad < 1e-9, "{rpe:?}");
    }

    #[test]
    fn a_rigidly_moved_truth_has_no_aligned_or_relative_error_but_a_raw_one() {
        let truth = winding_truth();
        let moved = Pose2::new(2.0, -1.5, 0.4);
        let estimate: Vec<Pose2> = truth.iter().map(|t| moved.compose(t)).collect();
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        assert!(m.ate_raw.rms_m > 1.0, "{:?}", m.ate_raw);
        assert!((m.ate_raw.max_rad - 0.4).abs() < 1e-9, "{:?}", m.ate_raw);
        assert!(m.ate_aligned.max_m < 1e-9, "{:?}", m.ate_aligned);
        assert!(m.ate_aligned.max_rad < 1e-9, "{:?}", m.ate_aligned);
        assert_eq!(m.ate_aligned.samples, truth.len() as u64);
        assert_zero(&m.rpe_1m);
        assert_zero(&m.rpe_10m);
        // 800 steps of 0.05 m: each start i pairs with i + 20 (1 m) or i + 200 (10 m).
        assert_eq!(m.rpe_1m.pairs, 801 - 20);
        assert_eq!(m.rpe_10m.pairs, 801 - 200);
        assert_eq!(m.rpe_10m.segment_m, 10.0);
    }

    #[test]
    fn the_alignment_recovers_the_rigid_motion() {
        let truth = winding_truth();
        let truth_from_estimate = Pose2::new(-3.0, 0.5, -1.1);
        let estimate_from_truth = relative_pose(&truth_from_estimate, &Pose2::default());
        let estimate: Vec<Pose2> = truth
            .iter()
            .map(|t| estimate_from_truth.compose(t))
            .collect();
        let found = least_squares_alignment(&estimate, &truth);
        assert!(found.distance_to(&truth_from_estimate) < 1e-9, "{found:?}");
        assert!((found.theta - truth_from_estimate.theta).abs() < 1e-9);
    }

    /// Odometry whose heading drifts by `drift_rad_m` every metre on a straight true path: over
    /// 1 m the estimate turns by exactly the drift and ends off the true end by the chord of
    /// its arc.
    #[test]
    fn a_constant_heading_drift_shows_in_the_1_m_relative_error() {
        let (steps, step_m, drift_rad_m) = (300, 0.1, 0.05);
        let truth = straight_line(steps, step_m);
        let mut pose = Pose2::default();
        let mut estimate = vec![pose];
        for _ in 0..steps {
            pose = pose.compose(&Pose2::new(step_m, 0.0, drift_rad_m * step_m));
            estimate.push(pose);
        }
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        // Ten steps make a metre (the tolerance): every start but the last ten.
        assert_eq!(m.rpe_1m.pairs, (steps + 1 - 10) as u64);
        assert!(
            (m.rpe_1m.rotation_mean_rad - drift_rad_m).abs() < 1e-9,
            "{:?}",
            m.rpe_1m
        );
        assert!(m.rpe_1m.rotation_std_rad < 1e-9, "{:?}", m.rpe_1m);
        // Ten steps of 0.1 m, the k-th at heading k * 0.005 rad, against (1, 0).
        let (mut x, mut y) = (0.0, 0.0);
        for k in 0..10 {
            let heading_rad = k as f64 * drift_rad_m * step_m;
            x += step_m * heading_rad.cos();
            y += step_m * heading_rad.sin();
        }
        let expected_m = (x - 1.0).hypot(y);
        // The end swings sideways by about drift x (1 m)^2 / 2 (a little less: the first step
        // is straight).
        assert!((expected_m - 0.0225).abs() < 0.001, "{expected_m}");
        assert!(
            (m.rpe_1m.translation_mean_m - expected_m).abs() < 1e-9,
            "{:?} vs {expected_m}",
            m.rpe_1m
        );
        // Over 10 m the heading is off by ten times as much.
        assert!((m.rpe_10m.rotation_mean_rad - 10.0 * drift_rad_m).abs() < 1e-9);
        // The drift also spoils the raw ATE, growing along the line.
        assert!(m.ate_raw.max_m > 10.0, "{:?}", m.ate_raw);
    }

    #[test]
    fn a_constant_offset_is_only_a_raw_error() {
        let truth = straight_line(200, 0.25);
        let estimate: Vec<Pose2> = truth
            .iter()
            .map(|t| Pose2::new(t.x + 0.3, t.y - 0.4, t.theta))
            .collect();
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        assert!((m.ate_raw.rms_m - 0.5).abs() < 1e-12, "{:?}", m.ate_raw);
        assert!((m.ate_raw.max_m - 0.5).abs() < 1e-12, "{:?}", m.ate_raw);
        assert_eq!(m.ate_raw.max_rad, 0.0);
        assert!(m.ate_aligned.max_m < 1e-9, "{:?}", m.ate_aligned);
        assert_zero(&m.rpe_1m);
        assert_zero(&m.rpe_10m);
        assert_eq!(m.rpe_1m.pairs, 201 - 4);
    }

    /// The segments are measured on the truth's path: an estimate that moves twice as far is
    /// a metre off over every true metre (on its own path it would be half a metre off).
    #[test]
    fn segments_follow_the_true_path_not_the_estimate() {
        let truth = straight_line(100, 0.25);
        let estimate: Vec<Pose2> = truth
            .iter()
            .map(|t| Pose2::new(2.0 * t.x, 0.0, 0.0))
            .collect();
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        assert!(
            (m.rpe_1m.translation_mean_m - 1.0).abs() < 1e-9,
            "{:?}",
            m.rpe_1m
        );
        assert!(m.rpe_1m.translation_std_m < 1e-9, "{:?}", m.rpe_1m);
        assert_eq!(m.rpe_1m.pairs, 101 - 4);
    }

    #[test]
    fn the_spread_is_the_population_standard_deviation() {
        // Steps of 1 m: each pair is one step; the estimate's steps alternate 1.1 and 0.9 m, so
        // every translation error is 0.1 m, and alternate steps turn by 0.2 rad.
        let truth = straight_line(100, 1.0);
        let mut pose = Pose2::default();
        let mut estimate = vec![pose];
        for k in 0..100 {
            let (len_m, turn_rad) = if k % 2 == 0 { (1.1, 0.2) } else { (0.9, 0.0) };
            pose = pose.compose(&Pose2::new(len_m, 0.0, turn_rad));
            estimate.push(pose);
        }
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        assert_eq!(m.rpe_1m.pairs, 100);
        assert!(
            (m.rpe_1m.translation_mean_m - 0.1).abs() < 1e-9,
            "{:?}",
            m.rpe_1m
        );
        assert!(m.rpe_1m.translation_std_m < 1e-9, "{:?}", m.rpe_1m);
        // Rotations 0.2, 0, 0.2, ...: mean 0.1, population deviation 0.1.
        assert!(
            (m.rpe_1m.rotation_mean_rad - 0.1).abs() < 1e-9,
            "{:?}",
            m.rpe_1m
        );
        assert!(
            (m.rpe_1m.rotation_std_rad - 0.1).abs() < 1e-9,
            "{:?}",
            m.rpe_1m
        );
    }

    #[test]
    fn empty_and_single_poses_give_zeros_without_panicking() {
        let empty = TrajectoryMetrics::compute(&[], &[]);
        assert_eq!(empty.ate_raw, Ate::default());
        assert_eq!(empty.ate_aligned, Ate::default());
        assert_eq!(empty.rpe_1m.pairs, 0);
        assert_eq!(empty.rpe_1m.translation_mean_m, 0.0);
        assert_eq!(empty.rpe_10m.pairs, 0);
        assert_eq!(empty.rpe_1m.segment_m, 1.0);

        let truth = [Pose2::new(1.0, 2.0, 0.0)];
        let one = TrajectoryMetrics::compute(&[Pose2::new(1.3, 2.4, 0.1)], &truth);
        assert_eq!(one.ate_raw.samples, 1);
        assert!((one.ate_raw.rms_m - 0.5).abs() < 1e-12);
        // One position aligns onto the other exactly; the rotation stays undetermined (zero).
        assert!(one.ate_aligned.max_m < 1e-12, "{:?}", one.ate_aligned);
        assert!((one.ate_aligned.max_rad - 0.1).abs() < 1e-12);
        assert_eq!(
            one.rpe_1m,
            RelativeError {
                segment_m: 1.0,
                ..RelativeError::default()
            }
        );
        assert_eq!(one.rpe_10m.pairs, 0);
    }

    #[test]
    fn a_path_shorter_than_a_segment_has_no_pairs() {
        let truth = straight_line(9, 0.1);
        let m = TrajectoryMetrics::compute(&truth, &truth);
        assert_eq!(m.rpe_1m.pairs, 0);
        assert_eq!(m.ate_raw.samples, 10);
    }

    #[test]
    fn mismatched_lengths_use_the_common_prefix() {
        let truth = straight_line(40, 0.25);
        let estimate: Vec<Pose2> = truth[..21]
            .iter()
            .map(|t| Pose2::new(t.x, t.y + 0.2, t.theta))
            .collect();
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        assert_eq!(m.ate_raw.samples, 21);
        assert_eq!(m.rpe_1m.pairs, 21 - 4);
        let swapped = TrajectoryMetrics::compute(&truth, &estimate);
        assert_eq!(swapped.ate_raw.samples, 21);
    }

    #[test]
    fn non_finite_pairs_are_left_out() {
        let truth = straight_line(20, 0.25);
        let mut estimate = truth.clone();
        estimate[5].x = f64::NAN;
        let mut truth_with_gap = truth.clone();
        truth_with_gap[9].theta = f64::INFINITY;
        let m = TrajectoryMetrics::compute(&estimate, &truth_with_gap);
        assert_eq!(m.ate_raw.samples, 19);
        assert_eq!(m.ate_aligned.samples, 19);
        assert!(m.ate_aligned.rms_m.is_finite() && m.ate_aligned.rms_m < 1e-9);
        // Across the two gaps the pairs still span a metre of the (exact) remaining path.
        assert!(m.rpe_1m.pairs > 0 && m.rpe_1m.translation_mean_m < 1e-9);
    }

    /// 200,000 poses in one O(n) sweep: every start index but the last segment's is a pair.
    #[test]
    fn a_long_trajectory_uses_every_start_index() {
        let n = 200_000;
        let truth: Vec<Pose2> = (0..n)
            .map(|k| {
                let a = k as f64 * 1e-4;
                Pose2::new(
                    50.0 * a.cos(),
                    50.0 * a.sin(),
                    a + std::f64::consts::FRAC_PI_2,
                )
            })
            .collect();
        let estimate: Vec<Pose2> = truth
            .iter()
            .map(|t| Pose2::new(t.x + 0.01, t.y, t.theta))
            .collect();
        let m = TrajectoryMetrics::compute(&estimate, &truth);
        // Steps are 5 mm of chord: 200 (1 m) and 2,000 (10 m) of them, or one more where the
        // chords fall short of the arc.
        let short = m.rpe_1m.pairs;
        assert!((n - 201..=n - 200).contains(&(short as usize)), "{short}");
        let long = m.rpe_10m.pairs;
        assert!((n - 2001..=n - 2000).contains(&(long as usize)), "{long}");
        assert!(m.rpe_10m.translation_mean_m < 1e-9, "{:?}", m.rpe_10m);
        assert!((m.ate_raw.rms_m - 0.01).abs() < 1e-9);
        assert!(m.ate_aligned.rms_m < 1e-9, "{:?}", m.ate_aligned);
    }
}
